//! A general linear rule, used for the exact ensemble-mean recursion.
//!
//! Every rule of this crate is linear in the forces: for fixed per-grain coefficients the bond
//! forces are `out_b = A_b · inc + B_b · own`, the row push is `ρ · own`, and a horizontal correction
//! `hx` sends `C_b hx` down bond `b`. A noisy rule's coefficients are drawn independently for each
//! grain and each layer, independent of the forces arriving from above, so the ensemble-mean response
//! obeys the same recursion with every coefficient replaced by its mean (docs/physics.md, "Noise: the mean recursion and diffusive rays").

use super::{Force, Kernel};

/// Coefficients of a linear rule: `a[b]`, `b[b]` are row-major 2×2 matrices acting on `[fx, fz]`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LinearCoefs {
    /// Incident force → bond force.
    pub a: [[f64; 4]; 3],
    /// Own load → bond force.
    pub b: [[f64; 4]; 3],
    /// Own load → row push (Trollope).
    pub row: [f64; 2],
    /// Horizontal correction → bond force.
    pub corr: [[f64; 2]; 3],
}

impl LinearCoefs {
    /// Read the coefficients of any kernel off its responses to unit forces.
    pub fn of<K: Kernel>(k: &K) -> Self {
        let mut c = LinearCoefs::default();
        for (j, unit) in [[1.0, 0.0], [0.0, 1.0]].into_iter().enumerate() {
            let oa = k.split(0, unit, [0.0, 0.0]);
            let ob = k.split(0, [0.0, 0.0], unit);
            for bond in 0..3 {
                c.a[bond][j] = oa[bond][0];
                c.a[bond][2 + j] = oa[bond][1];
                c.b[bond][j] = ob[bond][0];
                c.b[bond][2 + j] = ob[bond][1];
            }
            c.row[j] = k.row_push(0, unit);
        }
        let h = k.horizontal_correction(0, 1.0);
        c.corr.copy_from_slice(&h);
        c
    }

    /// Flatten to a vector (for entry-wise averaging).
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(32);
        for m in self.a.iter().chain(&self.b) {
            v.extend_from_slice(m);
        }
        v.extend_from_slice(&self.row);
        for c in &self.corr {
            v.extend_from_slice(c);
        }
        v
    }

    /// Inverse of [`LinearCoefs::to_vec`] (missing entries are zero).
    pub fn from_slice(v: &[f64]) -> Self {
        let mut c = LinearCoefs::default();
        let mut it = v.iter().copied();
        let mut next = || it.next().unwrap_or(0.0);
        for m in c.a.iter_mut().chain(c.b.iter_mut()) {
            for e in m.iter_mut() {
                *e = next();
            }
        }
        for e in c.row.iter_mut() {
            *e = next();
        }
        for m in c.corr.iter_mut() {
            for e in m.iter_mut() {
                *e = next();
            }
        }
        c
    }
}

/// A linear kernel with `N` bonds (offsets as the two- or three-neighbour lattices) and, if `ROW`,
/// a row force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearKernel<const N: usize, const ROW: bool>(pub LinearCoefs);

#[inline(always)]
fn mat(m: &[f64; 4], f: Force) -> Force {
    [m[0] * f[0] + m[1] * f[1], m[2] * f[0] + m[3] * f[1]]
}

impl<const N: usize, const ROW: bool> Kernel for LinearKernel<N, ROW> {
    const BONDS: usize = N;
    const OFFSETS: [i64; 3] = if N == 2 { [-1, 0, 0] } else { [-1, 0, 1] };
    const ROW: bool = ROW;

    #[inline(always)]
    fn split(&self, _i: usize, inc: Force, own: Force) -> [Force; 3] {
        let c = &self.0;
        let mut out = [[0.0; 2]; 3];
        for (b, o) in out.iter_mut().enumerate().take(N) {
            let x = mat(&c.a[b], inc);
            let y = mat(&c.b[b], own);
            *o = [x[0] + y[0], x[1] + y[1]];
        }
        out
    }

    #[inline(always)]
    fn row_push(&self, _i: usize, own: Force) -> f64 {
        self.0.row[0] * own[0] + self.0.row[1] * own[1]
    }

    #[inline(always)]
    fn horizontal_correction(&self, _i: usize, hx: f64) -> [Force; 3] {
        let c = &self.0.corr;
        [
            [c[0][0] * hx, c[0][1] * hx],
            [c[1][0] * hx, c[1][1] * hx],
            [c[2][0] * hx, c[2][1] * hx],
        ]
    }
}

/// Entry-wise expectation of `f(params)` over independent draws of two samplers: the exact mean
/// coefficients of a noisy rule (see `mean_response`).
pub fn expect2(
    a: &crate::noise::Sampler,
    b: &crate::noise::Sampler,
    f: &dyn Fn(f64, f64) -> LinearCoefs,
) -> Result<LinearCoefs, super::RuleError> {
    let n = LinearCoefs::default().to_vec().len();
    let mut out = vec![0.0; n];
    // Entries that vanish for the nominal values vanish for all values (they are structural zeros).
    let probe = f(a.mean(), b.mean()).to_vec();
    for (e, o) in out.iter_mut().enumerate() {
        if probe[e] == 0.0 && f(a.support().0, b.support().1).to_vec()[e] == 0.0 {
            continue;
        }
        // the inner quadrature's failure shows as NaN, which the outer one refuses
        *o = a
            .try_expect(|x| b.expect(|y| f(x, y).to_vec()[e]))
            .map_err(|err| {
                super::rule::invalid(
                    "rule",
                    format!("{} and {}", a.param(), b.param()),
                    format!("{err} (the ensemble-mean coefficients)"),
                )
            })?;
    }
    Ok(LinearCoefs::from_slice(&out))
}
