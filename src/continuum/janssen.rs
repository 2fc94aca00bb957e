//! Silos: the mean vertical stress under walls of friction coefficient `μw = tan φw`, by
//! Janssen's law and by the OSL model itself (its characteristics reflected off the walls).
//!
//! **Janssen** (1895): a horizontal slice of the fill, width `W`, carries its weight less the
//! friction of the two walls, `τ = μw σxx = μw K σ̄`:
//! `dσ̄/dz = ρg − 2 K μw σ̄ / W`, so `σ̄ = σ∞ (1 − e^{−z/ℓ})`, `ℓ = W/(2Kμw)`, `σ∞ = ρg ℓ`.
//! For an OSL closure `σxx = η σzz + μ σxz`, `K = η`: deep in the silo the state no longer
//! changes with depth, so `∂x σxx = 0` (σxx = P), `∂x σxz = ρg` (`σxz = ρg x`, fully mobilised
//! at the walls: `ρg W/2 = μw P`) and `σzz = (P − μ ρg x)/η`, whose mean is `P/η = ρgW/(2ημw)`.
//! In a poured fill (`μ → μ sign x`) the same state gives `σzz = (P − μ ρg |x|)/η`: centre `P/η`,
//! edge `(P − μρgW/2)/η`, mean `(P − μρgW/4)/η` ([`Silo::deep_state`]).
//!
//! **The hyperbolic model.** Along the characteristics `dx/dz = λ±` the Riemann
//! variables `R± = η σzz + λ± σxz` grow by `ηρg` per unit depth (module docs of
//! [`crate::continuum`]); a fully mobilised wall `σxz = ±μw σxx` turns an arriving `R+` into a
//! leaving `R− = r_R R+` at the right wall and an arriving `R−` into `R+ = r_L R−` at the left,
//!
//! `r_R = (1 − μw λ+)/(1 + μw |λ−|)`, `r_L = (1 − μw |λ−|)/(1 + μw λ+)`:
//!
//! rays are reflected, not smeared. The mean approaches `σ∞` in steps of one crossing
//! (`W/λ+ + W/|λ−|` deep per round trip), by the factor `r_R r_L` per round trip, not as
//! Janssen's exponential; for `μw λ = 1` a wall absorbs every ray (`r = 0`), beyond it the
//! reflected ray is tensile. Free surfaces (the flat top, or a heap's cap `z = |x|/χ`) start every
//! characteristic at `R = 0`.
//!
//! **Poured fills** (`poured`): the closure's μ is mirrored at the axis (`μ sign x`), so the fill
//! is mirror-symmetric, σzz even and σxz odd in x: `σxz = 0` on the axis. The right half is then
//! a silo of its own between the axis and the wall, with the closure `(η, μ)` throughout and a
//! frictionless "wall" on the axis: there `R+ = R− = η σzz`, an arriving `R−` leaves as `R+`
//! whole (reflection 1). The left half is its mirror image. This is the poured fill's profile at
//! every depth, whose deep limit is [`Silo::deep_state`]`(true)`.

use serde::Serialize;

/// A silo of width `W` filled with an OSL material, walls of friction coefficient `μw`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Silo {
    /// η of the closure.
    pub eta: f64,
    /// μ of the closure.
    pub mu: f64,
    /// Wall friction coefficient `tan φw`.
    pub mu_w: f64,
    /// Width between the walls.
    pub width: f64,
    /// Body force per unit area.
    pub rho_g: f64,
    /// χ of a heap on top (`z = |x|/χ` is its surface; the fill is flat below `W/(2χ)`).
    pub heap_chi: Option<f64>,
    /// Filled from a point on the axis: the closure's μ mirrored at `x = 0` (module docs).
    pub poured: bool,
}

/// The deep (depth-independent) OSL state of a silo.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DeepState {
    /// σzz at the centre.
    pub centre: f64,
    /// σzz at the walls (mean of the two).
    pub edge: f64,
    /// Mean σzz across the width.
    pub mean: f64,
    /// σxx (uniform), `ρgW/(2μw)`.
    pub sigma_xx: f64,
}

impl Silo {
    /// The characteristic slopes `(λ+, λ−)`, roots of `λ² − μλ − η = 0`.
    pub fn slopes(&self) -> (f64, f64) {
        let d = (self.mu * self.mu + 4.0 * self.eta).sqrt();
        (0.5 * (self.mu + d), 0.5 * (self.mu - d))
    }

    /// Janssen's length `ℓ = W/(2Kμw)` with `K = η` (infinite for smooth walls).
    pub fn janssen_length(&self) -> f64 {
        self.width / (2.0 * self.eta * self.mu_w)
    }

    /// Janssen's saturation `σ∞ = ρgW/(2Kμw)`, `K = η`.
    pub fn saturation(&self) -> f64 {
        self.rho_g * self.janssen_length()
    }

    /// Depth at which a heap's surface meets the walls (0 without a heap).
    pub fn fill_level(&self) -> f64 {
        self.heap_chi.map_or(0.0, |c| 0.5 * self.width / c)
    }

    /// Janssen's mean vertical stress at depth `z` (below the apex of a heap; the heap's weight
    /// `ρg z_c/2` is a surcharge at the fill level `z_c`, above which no wall is touched).
    pub fn janssen_mean(&self, z: f64) -> f64 {
        let zc = self.fill_level();
        if z <= zc {
            return self.heap_weight(z);
        }
        let q = self.heap_weight(zc);
        let l = self.janssen_length();
        if !l.is_finite() {
            return q + self.rho_g * (z - zc);
        }
        let s = self.saturation();
        s + (q - s) * (-(z - zc) / l).exp()
    }

    /// Weight per unit width above depth `z` with no wall friction.
    fn heap_weight(&self, z: f64) -> f64 {
        match self.heap_chi {
            None => self.rho_g * z,
            Some(c) => {
                let zc = 0.5 * self.width / c;
                if z <= zc {
                    // triangle of half-width c z over W
                    self.rho_g * c * z * z / self.width
                } else {
                    self.rho_g * (z - 0.5 * zc)
                }
            }
        }
    }

    /// The deep OSL state (see the module docs); `poured` mirrors μ at the centreline.
    pub fn deep_state(&self, poured: bool) -> DeepState {
        let p = self.rho_g * self.width / (2.0 * self.mu_w);
        let half = 0.5 * self.width;
        let (edge, mean) = if poured {
            (
                (p - self.mu * self.rho_g * half) / self.eta,
                (p - 0.5 * self.mu * self.rho_g * half) / self.eta,
            )
        } else {
            (p / self.eta, p / self.eta)
        };
        DeepState {
            centre: p / self.eta,
            edge,
            mean,
            sigma_xx: p,
        }
    }

    /// σzz of the deep OSL state at `x`: `(P − μ ρg x)/η`, `|x|` when `poured`.
    pub fn deep_szz(&self, x: f64, poured: bool) -> f64 {
        let p = self.rho_g * self.width / (2.0 * self.mu_w);
        let x = if poured { x.abs() } else { x };
        (p - self.mu * self.rho_g * x) / self.eta
    }

    /// Reflection coefficients `(r_R, r_L)` of the Riemann variables at the right wall and at the
    /// left boundary of the domain the characteristics are traced in: the left wall, or for a
    /// poured fill the axis (`r_L = 1`: `σxz = 0` there).
    pub fn reflection(&self) -> (f64, f64) {
        let (lp, lm) = self.slopes();
        let r_right = (1.0 - self.mu_w * lp) / (1.0 + self.mu_w * lm.abs());
        if self.poured {
            return (r_right, 1.0);
        }
        (
            r_right,
            (1.0 - self.mu_w * lm.abs()) / (1.0 + self.mu_w * lp),
        )
    }

    /// Depth of one round trip of a characteristic across the domain it is traced in (the width,
    /// or for a poured fill the half-width): `D/λ+ + D/|λ−|`.
    pub fn round_trip_depth(&self) -> f64 {
        let (lp, lm) = self.slopes();
        let d = if self.poured {
            0.5 * self.width
        } else {
            self.width
        };
        d / lp + d / lm.abs()
    }

    /// The left boundary of the domain the characteristics are traced in: the left wall `−W/2`,
    /// or the axis for a poured fill.
    fn left(&self) -> f64 {
        if self.poured {
            0.0
        } else {
            -0.5 * self.width
        }
    }

    /// σxx from the closure at `x` (μ mirrored at the axis in a poured fill).
    pub fn sigma_xx(&self, x: f64, szz: f64, sxz: f64) -> f64 {
        let mu = if self.poured && x < 0.0 {
            -self.mu
        } else {
            self.mu
        };
        self.eta * szz + mu * sxz
    }

    /// Depth of the free surface above `x` (0 on a flat top).
    fn surface(&self, x: f64) -> f64 {
        self.heap_chi.map_or(0.0, |c| x.abs() / c)
    }

    /// Where the characteristic of slope `s` through `(x, z)`, traced upward, leaves through the
    /// free surface (the largest such depth ≤ z), or `−∞` if it does not before `z_min`.
    fn entry(&self, x: f64, z: f64, s: f64) -> f64 {
        let Some(c) = self.heap_chi else {
            return 0.0;
        };
        if z <= self.surface(x) {
            return z;
        }
        // x(z') = x − s (z − z'); surface z' = |x(z')|/c, on either side of x = 0 (a poured
        // fill's characteristics are traced in the right half only: they reflect on the axis)
        let mut best = f64::NEG_INFINITY;
        let signs: &[f64] = if self.poured { &[1.0] } else { &[1.0, -1.0] };
        for &sign in signs {
            let den = c - sign * s;
            if den.abs() < 1e-300 {
                continue;
            }
            let zz = sign * (x - s * z) / den;
            let xx = x - s * (z - zz);
            if zz <= z + 1e-12 && sign * xx >= -1e-12 && zz >= 0.0 {
                best = best.max(zz);
            }
        }
        best
    }

    /// `R+` at `(x, z)`.
    fn r_plus(&self, x: f64, z: f64) -> f64 {
        let (lp, _) = self.slopes();
        let l = self.left();
        let k = self.eta * self.rho_g;
        if x - l <= 1e-12 * self.width {
            // on the left wall (or the axis): the reflection of the arriving R−
            return self.reflection().1 * self.r_minus(l, z);
        }
        let zw = z - (x - l) / lp; // meets the left wall (or the axis)
        let ze = self.entry(x, z, lp);
        if ze >= zw {
            k * (z - ze)
        } else {
            self.reflection().1 * self.r_minus(l, zw) + k * (z - zw)
        }
    }

    /// `R−` at `(x, z)`.
    fn r_minus(&self, x: f64, z: f64) -> f64 {
        let (_, lm) = self.slopes();
        let h = 0.5 * self.width;
        let k = self.eta * self.rho_g;
        if h - x <= 1e-12 * self.width {
            return self.reflection().0 * self.r_plus(h, z);
        }
        let zw = z - (h - x) / lm.abs(); // meets the right wall
        let ze = self.entry(x, z, lm);
        if ze >= zw {
            k * (z - ze)
        } else {
            self.reflection().0 * self.r_plus(h, zw) + k * (z - zw)
        }
    }

    /// `(σzz, σxz)` at `(x, z)`, from the reflected characteristics (a poured fill's left half
    /// is the mirror image of its right half: σzz even, σxz odd).
    pub fn stress(&self, x: f64, z: f64) -> (f64, f64) {
        if self.poured && x < 0.0 {
            let (szz, sxz) = self.stress(-x, z);
            return (szz, -sxz);
        }
        if z <= self.surface(x) {
            return (0.0, 0.0);
        }
        let (lp, lm) = self.slopes();
        let (rp, rm) = (self.r_plus(x, z), self.r_minus(x, z));
        let d = lp - lm;
        ((lp * rm - lm * rp) / (self.eta * d), (rp - rm) / d)
    }

    /// Mean σzz across the width at depth `z`, from [`Silo::stress`] (midpoint rule over 2000
    /// cells).
    pub fn hyperbolic_mean(&self, z: f64) -> f64 {
        let n = 2000;
        let w = self.width / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            let x = -0.5 * self.width + (i as f64 + 0.5) * w;
            s += self.stress(x, z).0;
        }
        s / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn silo(mu: f64, mu_w: f64, heap: Option<f64>) -> Silo {
        Silo {
            eta: 1.0 / 3.0,
            mu,
            mu_w,
            width: 40.0,
            rho_g: 1.0,
            heap_chi: heap,
            poured: false,
        }
    }

    /// Deep in the silo the reflected characteristics settle on Janssen's saturation (the
    /// deep state), and the mean obeys the slice balance: its depth derivative is the weight
    /// less what the two walls take, `μw σxx` each.
    #[test]
    fn hyperbolic_model_saturates_at_janssen_and_balances_slices() {
        for (mu, mu_w, heap) in [(0.0, 0.36, None), (0.3, 0.5, None), (0.0, 0.36, Some(1.8))] {
            let s = silo(mu, mu_w, heap);
            let deep = 40.0 * s.janssen_length();
            let m = s.hyperbolic_mean(deep);
            assert!((m / s.saturation() - 1.0).abs() < 1e-3, "{mu} {mu_w}: {m}");
            // slice balance at a mid depth
            let z = 0.7 * s.janssen_length() + s.fill_level();
            let dz = 1e-3;
            let d = (s.hyperbolic_mean(z + dz) - s.hyperbolic_mean(z - dz)) / (2.0 * dz);
            let h = 0.5 * s.width;
            let wall = s.stress(h - 1e-9, z).1 - s.stress(-h + 1e-9, z).1;
            assert!((d - (s.rho_g - wall / s.width)).abs() < 2e-3, "{d}");
        }
    }

    /// The wall condition: σxz = μw σxx at the right wall, −μw σxx at the left.
    #[test]
    fn walls_are_fully_mobilised() {
        let s = silo(0.3, 0.5, None);
        let h = 0.5 * s.width;
        for z in [30.0, 100.0, 333.0] {
            for (x, sign) in [(h - 1e-9, 1.0), (-h + 1e-9, -1.0)] {
                let (zz, xz) = s.stress(x, z);
                let xx = s.eta * zz + s.mu * xz;
                assert!((xz - sign * s.mu_w * xx).abs() < 1e-6 * xx.abs(), "{z} {x}");
            }
        }
    }

    /// A poured fill (μ mirrored at the axis): σxz vanishes on the axis and σzz is continuous
    /// there, both walls are fully mobilised, slices balance, the mean settles on the poured deep
    /// state (not Janssen's saturation when μ ≠ 0), and with μ = 0 it is the sieved fill.
    #[test]
    fn poured_fill_is_mirror_symmetric_and_settles_on_its_deep_state() {
        for (mu, mu_w, heap) in [
            (-1.1547, 0.364, None),
            (-0.8, 0.5, Some(1.7)),
            (0.4, 0.3, None),
        ] {
            let s = Silo {
                eta: 1.0,
                poured: true,
                ..silo(mu, mu_w, heap)
            };
            let h = 0.5 * s.width;
            for z in [25.0, 90.0, 260.0] {
                let (a, b) = (s.stress(1e-9, z), s.stress(-1e-9, z));
                assert!(a.1.abs() < 1e-6 * a.0, "{z}: σxz on the axis {}", a.1);
                assert!((a.0 - b.0).abs() < 1e-9 * a.0);
                for (x, sign) in [(h - 1e-9, 1.0), (-h + 1e-9, -1.0)] {
                    let (zz, xz) = s.stress(x, z);
                    let xx = s.sigma_xx(x, zz, xz);
                    assert!((xz - sign * s.mu_w * xx).abs() < 1e-6 * xx.abs(), "{z} {x}");
                }
            }
            let z = 0.8 * s.janssen_length() + s.fill_level();
            let dz = 1e-3;
            let d = (s.hyperbolic_mean(z + dz) - s.hyperbolic_mean(z - dz)) / (2.0 * dz);
            let wall = s.stress(h - 1e-9, z).1 - s.stress(-h + 1e-9, z).1;
            assert!((d - (s.rho_g - wall / s.width)).abs() < 2e-3, "{d}");
            let deep = 40.0 * s.janssen_length();
            let m = s.hyperbolic_mean(deep);
            let want = s.deep_state(true).mean;
            assert!((m / want - 1.0).abs() < 1e-3, "{mu}: {m} against {want}");
            let c = s.stress(0.0, deep).0 / s.deep_szz(0.0, true);
            assert!((c - 1.0).abs() < 2e-3, "{mu}: centre {c}");
        }
        let sieved = silo(0.0, 0.36, Some(1.8));
        let poured = Silo {
            poured: true,
            ..sieved
        };
        for (x, z) in [(-13.0, 40.0), (0.0, 77.0), (19.5, 150.0), (4.0, 12.0)] {
            let (a, b) = (sieved.stress(x, z), poured.stress(x, z));
            assert!((a.0 - b.0).abs() < 1e-9 * a.0.abs().max(1.0), "{x} {z}");
            assert!((a.1 - b.1).abs() < 1e-9 * a.0.abs().max(1.0), "{x} {z}");
        }
    }

    #[test]
    fn janssen_limits() {
        let s = silo(0.0, 0.36, None);
        assert!((s.janssen_mean(1e-6) / 1e-6 - 1.0).abs() < 1e-5);
        assert!((s.janssen_mean(1e6) - s.saturation()).abs() < 1e-9);
        let d = s.deep_state(true);
        assert_eq!(d.centre, d.edge);
    }
}
