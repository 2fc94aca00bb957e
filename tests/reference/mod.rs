//! The plain reference implementation the engine is checked against (see
//! `tests/reference_kernels.rs` for what it promises): one scalar loop per layer and part,
//! each grain split by its rule's documented formulas, in the engine's documented order.

#![allow(clippy::needless_range_loop)]

use super::common::*;
use forcelattice::engine::{propagate_on, Isa, Outcome};
use serde_json::{json, Value};

pub type F2 = [f64; 2];

/// Tolerance (in spacings) for a position on a site or a boundary (the engine's `SITE_EPS`).
pub const EPS: f64 = 1e-9;

/// A rule's per-grain split, written from its documentation (operation order as documented).
#[derive(Clone, Copy, Debug)]
pub enum Rule {
    /// Two-neighbour rule: `fL = lz Fz − lx Fx` along `el`, the right bond takes `F − fL el`.
    Two { lz: f64, lx: f64, el: F2 },
    /// Three-neighbour rule: `f1` along `(−sin, cos)`, `α (f1 + f3)` straight down, the right
    /// diagonal takes the remainder.
    Three {
        alpha: f64,
        inv_sum: f64,
        inv_sin: f64,
        sin: f64,
        cos: f64,
    },
    /// Trollope's rule: the inward diagonal `q' = q + w k/[c(1+k)]`, the outward one takes the
    /// remainder of `(Fx + w β, Fz + w)`; row push `w β − wx`, `β = (1−k) t/(1+k)`.
    Trollope {
        sin: f64,
        cos: f64,
        inv_sin: f64,
        inv_cos: f64,
        q_share: f64,
        r_share: f64,
    },
    /// Rectified Trollope rule: both diagonals from the vector sum (no remainder); row force
    /// `β Fz − (β/t) Fx` folded into the sum by a sweep from the row's outer end.
    Rectified {
        sin: f64,
        cos: f64,
        inv_sin: f64,
        inv_cos: f64,
        beta: f64,
        beta_over_t: f64,
    },
    /// Two-neighbour q-model: `q0 Fz` to the left, the remainder to the right.
    Q2 { q0: f64 },
    /// Three-neighbour q-model: `q0 Fz` and `q2 Fz` to the sides, the remainder straight down.
    Q3 { q0: f64, q2: f64 },
}

/// Lattice of a rule in a part's own space: site `a` of layer `n` at `n drift + a spacing`.
#[derive(Clone, Copy, Debug)]
pub struct Shape {
    spacing: f64,
    drift: f64,
    offsets: &'static [i64],
}

impl Shape {
    /// The mirror image (a sieved wedge's left half): bonds `dx → −dx`, re-sorted.
    fn mirrored(self) -> Shape {
        let drift = if self.offsets.len() == 2 {
            self.spacing - self.drift
        } else {
            -self.drift
        };
        Shape { drift, ..self }
    }
}

/// What carries a row force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RowKind {
    None,
    Trollope,
    Rectified,
}

pub fn two(tl: f64, tr: f64) -> Rule {
    let s = (tl + tr).sin();
    Rule::Two {
        lz: tr.sin() / s,
        lx: tr.cos() / s,
        el: [-tl.sin(), tl.cos()],
    }
}

pub fn three(t: f64, alpha: f64) -> Rule {
    Rule::Three {
        alpha,
        inv_sum: 1.0 / (t.cos() + alpha),
        inv_sin: 1.0 / t.sin(),
        sin: t.sin(),
        cos: t.cos(),
    }
}

pub fn trollope(t: f64, k: f64) -> Rule {
    let (s, c) = (t.sin(), t.cos());
    Rule::Trollope {
        sin: s,
        cos: c,
        inv_sin: 1.0 / s,
        inv_cos: 1.0 / c,
        q_share: k / (c * (1.0 + k)),
        r_share: (1.0 - k) * t.tan() / (1.0 + k),
    }
}

pub fn rectified(t: f64, k: f64) -> Rule {
    let (s, c) = (t.sin(), t.cos());
    Rule::Rectified {
        sin: s,
        cos: c,
        inv_sin: 1.0 / s,
        inv_cos: 1.0 / c,
        beta: (1.0 - k) * t.tan() / (1.0 + k),
        beta_over_t: (1.0 - k) / (1.0 + k),
    }
}

pub const TWO: &[i64] = &[-1, 0];
pub const THREE: &[i64] = &[-1, 0, 1];

/// A deterministic rule from its JSON: the rule, its mirror image (the rule a sieved wedge's left
/// half runs in its own space), its lattice and its row force.
pub fn rule_of(v: &Value) -> (Rule, Rule, Shape, RowKind) {
    let rad = |k: &str| v[k].as_f64().unwrap().to_radians();
    let num = |k: &str| v[k].as_f64().unwrap();
    match v["kind"].as_str().unwrap() {
        "symmetric" | "asymmetric" => {
            let (tl, tr) = if v["kind"] == "symmetric" {
                (rad("theta_deg"), rad("theta_deg"))
            } else {
                (rad("theta_left_deg"), rad("theta_right_deg"))
            };
            let shape = Shape {
                spacing: tl.tan() + tr.tan(),
                drift: tr.tan(),
                offsets: TWO,
            };
            (two(tl, tr), two(tr, tl), shape, RowKind::None)
        }
        "three_neighbour" => {
            let t = rad("theta_deg");
            let r = three(t, num("alpha"));
            let shape = Shape {
                spacing: t.tan(),
                drift: 0.0,
                offsets: THREE,
            };
            (r, r, shape, RowKind::None)
        }
        "trollope" | "trollope_rectified" => {
            let (t, k) = (rad("theta_deg"), num("k"));
            let shape = Shape {
                spacing: 2.0 * t.tan(),
                drift: t.tan(),
                offsets: TWO,
            };
            if v["kind"] == "trollope" {
                (trollope(t, k), trollope(t, k), shape, RowKind::Trollope)
            } else {
                (rectified(t, k), rectified(t, k), shape, RowKind::Rectified)
            }
        }
        "q_model" => {
            if v["neighbours"].as_u64().unwrap() == 2 {
                let q0 = num("q");
                let shape = Shape {
                    spacing: 1.0,
                    drift: 0.5,
                    offsets: TWO,
                };
                (
                    Rule::Q2 { q0 },
                    Rule::Q2 { q0: 1.0 - q0 },
                    shape,
                    RowKind::None,
                )
            } else {
                let q: Vec<f64> = v["q"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                let shape = Shape {
                    spacing: 1.0,
                    drift: 0.0,
                    offsets: THREE,
                };
                let (r, m) = (
                    Rule::Q3 { q0: q[0], q2: q[2] },
                    Rule::Q3 { q0: q[2], q2: q[0] },
                );
                (r, m, shape, RowKind::None)
            }
        }
        k => panic!("unknown rule {k}"),
    }
}

impl Rule {
    /// Outgoing bond forces of a grain with incident force `inc` and own load `own`.
    fn split(&self, inc: F2, own: F2) -> [F2; 3] {
        match *self {
            Rule::Two { lz, lx, el } => {
                let f = [inc[0] + own[0], inc[1] + own[1]];
                let fl = lz * f[1] - lx * f[0];
                let l = [fl * el[0], fl * el[1]];
                [l, [f[0] - l[0], f[1] - l[1]], [0.0; 2]]
            }
            Rule::Three {
                alpha,
                inv_sum,
                inv_sin,
                sin,
                cos,
            } => {
                let fx = inc[0] + own[0];
                let fz = inc[1] + own[1];
                let sum = fz * inv_sum;
                let diff = fx * inv_sin;
                let f1 = 0.5 * (sum - diff);
                let l = [-f1 * sin, f1 * cos];
                let down = alpha * sum;
                [l, [0.0, down], [fx - l[0], (fz - down) - l[1]]]
            }
            Rule::Trollope {
                sin,
                cos,
                inv_sin,
                inv_cos,
                q_share,
                r_share,
            } => {
                let a = inc[1] * inv_cos;
                let b = inc[0] * inv_sin;
                let q = 0.5 * (a - b);
                let q2 = q + own[1] * q_share;
                let l = [-q2 * sin, q2 * cos];
                [
                    l,
                    [(inc[0] + own[1] * r_share) - l[0], (inc[1] + own[1]) - l[1]],
                    [0.0; 2],
                ]
            }
            Rule::Rectified {
                sin,
                cos,
                inv_sin,
                inv_cos,
                ..
            } => {
                let fx = inc[0] + own[0];
                let fz = inc[1] + own[1];
                let a = fz * inv_cos;
                let b = fx * inv_sin;
                let (p, q) = (0.5 * (a + b), 0.5 * (a - b));
                [[-q * sin, q * cos], [p * sin, p * cos], [0.0; 2]]
            }
            Rule::Q2 { q0 } => {
                let fz = inc[1] + own[1];
                let a = q0 * fz;
                [[0.0, a], [0.0, fz - a], [0.0; 2]]
            }
            Rule::Q3 { q0, q2 } => {
                let fz = inc[1] + own[1];
                let (a, c) = (q0 * fz, q2 * fz);
                [[0.0, a], [0.0, (fz - a) - c], [0.0, c]]
            }
        }
    }

    /// Trollope's row push of a grain with own load `own`.
    fn row_push(&self, own: F2) -> f64 {
        match *self {
            Rule::Trollope { r_share, .. } => own[1] * r_share - own[0],
            _ => 0.0,
        }
    }

    /// Rectified rule: row force passed on by a grain whose force sum is `f`.
    fn row_out(&self, f: F2) -> f64 {
        match *self {
            Rule::Rectified {
                beta, beta_over_t, ..
            } => beta * f[1] - beta_over_t * f[0],
            _ => 0.0,
        }
    }

    /// The pair of diagonal forces giving a grain a net horizontal force `hx`.
    fn horizontal_correction(&self, hx: f64) -> [F2; 3] {
        match *self {
            Rule::Trollope {
                sin, cos, inv_sin, ..
            }
            | Rule::Rectified {
                sin, cos, inv_sin, ..
            } => {
                let dp = 0.5 * hx * inv_sin;
                [[dp * sin, -dp * cos], [dp * sin, dp * cos], [0.0; 2]]
            }
            _ => [[0.0; 2]; 3],
        }
    }
}

/// Neumaier-compensated sum (the engine's row and wall totals).
#[derive(Clone, Copy, Default)]
pub struct Neumaier {
    sum: f64,
    comp: f64,
}

impl Neumaier {
    fn add(&mut self, v: f64) {
        let t = self.sum + v;
        if self.sum.abs() >= v.abs() {
            self.comp += (self.sum - t) + v;
        } else {
            self.comp += (v - t) + self.sum;
        }
        self.sum = t;
    }
    fn value(&self) -> f64 {
        self.sum + self.comp
    }
}

#[derive(Clone, Copy, Debug)]
pub enum Ext {
    Periodic(usize),
    /// Sites strictly between two walls.
    Walls(f64, f64),
    /// Sites with `0 ≤ x ≤ chi n` (a wedge half; the centreline at the low end).
    Wedge(f64),
}

/// One part of the reference domain.
#[derive(Clone, Copy, Debug)]
pub struct Part {
    shape: Shape,
    x_off: f64,
    mirrored: bool,
    ext: Ext,
}

#[derive(Clone, Copy, Debug)]
pub struct Row {
    lo: i64,
    hi: i64,
    centre: bool,
}

impl Row {
    fn len(&self) -> usize {
        (self.hi - self.lo).max(0) as usize
    }
}

impl Part {
    fn x_own(&self, n: usize, a: i64) -> f64 {
        self.x_off + n as f64 * self.shape.drift + a as f64 * self.shape.spacing
    }
    fn x_real(&self, n: usize, a: i64) -> f64 {
        let mut x = self.x_own(n, a);
        if let Ext::Periodic(w) = self.ext {
            let l = w as f64 * self.shape.spacing;
            x = (x + 0.5 * l).rem_euclid(l) - 0.5 * l;
        }
        if self.mirrored {
            -x
        } else {
            x
        }
    }
    fn row(&self, n: usize) -> Row {
        let s = self.shape.spacing;
        let base = self.x_off + n as f64 * self.shape.drift;
        // lattice coordinate of a position
        let u = |x: f64| (x - base) / s;
        match self.ext {
            Ext::Periodic(w) => Row {
                lo: 0,
                hi: w as i64,
                centre: false,
            },
            Ext::Walls(xmin, xmax) => Row {
                // first site right of the left wall, last one left of the right wall
                lo: (u(xmin) + EPS).floor() as i64 + 1,
                hi: (u(xmax) - EPS).ceil() as i64,
                centre: false,
            },
            Ext::Wedge(chi) => {
                let lo = (u(0.0) - EPS).ceil() as i64;
                Row {
                    lo,
                    hi: (u(chi * n as f64) + EPS).floor() as i64 + 1,
                    centre: self.x_own(n, lo).abs() <= EPS * s,
                }
            }
        }
    }
    fn to_real(self, f: F2) -> F2 {
        if self.mirrored {
            [-f[0], f[1]]
        } else {
            f
        }
    }
}

/// A point load of `fz` (as extra weight) on local grain `i` of part `part`'s row in `layer`.
#[derive(Clone, Copy, Debug)]
pub struct Load {
    layer: usize,
    part: usize,
    i: usize,
    fz: f64,
}

/// The domain of a reference run.
pub struct Domain {
    parts: Vec<Part>,
    row: RowKind,
    layers: usize,
    weight: f64,
    loads: Vec<Load>,
}

/// What the reference finds: the base (positions and forces as the engine lists them) and the
/// total force on the left and right walls (real space).
pub struct Result {
    x: Vec<f64>,
    f: Vec<F2>,
    walls: [F2; 2],
}

/// Where the forces of one layer end up.
pub struct Sink<'a> {
    parts: &'a [Part],
    rows: &'a [Row],
    n: usize,
    next: &'a mut [Vec<F2>],
    walls: &'a mut [[Neumaier; 2]; 2],
}

impl Sink<'_> {
    fn add(&mut self, p: usize, i: usize, v: F2) {
        let s = &mut self.next[p][i];
        s[0] += v[0];
        s[1] += v[1];
    }

    fn wall(&mut self, side: usize, v: F2) {
        self.walls[side][0].add(v[0]);
        self.walls[side][1].add(v[1]);
    }

    /// Force `v` (own space of part `p`) onto lattice site `t` of the next layer.
    fn deposit(&mut self, p: usize, t: i64, v: F2) {
        let part = self.parts[p];
        let row = self.rows[p];
        if let Ext::Periodic(w) = part.ext {
            self.add(p, t.rem_euclid(w as i64) as usize, v);
        } else if t >= row.lo && t < row.hi {
            self.add(p, (t - row.lo) as usize, v);
        } else if t >= row.hi {
            assert!(matches!(part.ext, Ext::Walls(..)), "force left the pile");
            self.wall(1, part.to_real(v));
        } else if let Ext::Walls(..) = part.ext {
            self.wall(0, part.to_real(v));
        } else {
            self.cross(p, t, v);
        }
    }

    /// A bond of part `p` ending beyond the centreline (own x < 0): onto the partner's grain at
    /// that point, or shared linearly between the two grains on either side of it (the second
    /// share the remainder).
    fn cross(&mut self, p: usize, t: i64, v: F2) {
        let n = self.n;
        let q = 1 - p;
        let (part, qpart) = (self.parts[p], self.parts[q]);
        let qrow = self.rows[q];
        let y = -part.x_own(n, t);
        let vq = [-v[0], v[1]];
        let sq = qpart.shape.spacing;
        let yq0 = qpart.x_own(n, qrow.lo);
        if y >= yq0 - EPS * sq {
            let u = (y - yq0) / sq;
            let j = (u + EPS).floor();
            let frac = u - j;
            let j = j as i64 + qrow.lo;
            if frac <= EPS || j + 1 >= qrow.hi {
                return self.deposit(q, j, vq);
            }
            let a = [(1.0 - frac) * vq[0], (1.0 - frac) * vq[1]];
            self.deposit(q, j, a);
            return self.deposit(q, j + 1, [vq[0] - a[0], vq[1] - a[1]]);
        }
        // between our own first grain and the partner's first grain
        let row = self.rows[p];
        let y_own = -part.x_own(n, row.lo);
        let frac = (y - y_own) / (yq0 - y_own);
        let a = [(1.0 - frac) * v[0], (1.0 - frac) * v[1]];
        self.deposit(p, row.lo, a);
        let b = [v[0] - a[0], v[1] - a[1]];
        self.deposit(q, qrow.lo, [-b[0], b[1]]);
    }
}

/// The reference loop, with the rules of the grains of part `p`'s row in layer `n` given by
/// `rules_of(n, p, len)` (called once per layer and part, in that order).
pub fn simulate(d: &Domain, mut rules_of: impl FnMut(usize, usize, usize) -> Vec<Rule>) -> Result {
    let np = d.parts.len();
    let offs = d.parts[0].shape.offsets;
    let mut cur: Vec<Vec<F2>> = d
        .parts
        .iter()
        .map(|p| vec![[0.0; 2]; p.row(0).len()])
        .collect();
    let mut walls = [[Neumaier::default(); 2]; 2];
    for n in 0..d.layers {
        let rows: Vec<Row> = d.parts.iter().map(|p| p.row(n)).collect();
        let rows_next: Vec<Row> = d.parts.iter().map(|p| p.row(n + 1)).collect();
        let mut next: Vec<Vec<F2>> = rows_next.iter().map(|r| vec![[0.0; 2]; r.len()]).collect();
        let mut push = vec![Neumaier::default(); np];
        let mut rules = Vec::new();
        let mut sink = Sink {
            parts: &d.parts,
            rows: &rows_next,
            n: n + 1,
            next: &mut next,
            walls: &mut walls,
        };
        for p in 0..np {
            let (part, row, rn) = (d.parts[p], rows[p], rows_next[p]);
            let len = row.len();
            let rs = rules_of(n, p, len);
            let loads: Vec<Load> = d
                .loads
                .iter()
                .filter(|l| l.layer == n && l.part == p)
                .copied()
                .collect();
            let own = |i: usize| {
                if row.centre && i == 0 {
                    [0.0, 0.5 * d.weight]
                } else {
                    [0.0, d.weight]
                }
            };
            let c = &mut cur[p];
            if d.row == RowKind::Rectified {
                // loads join the incident force, then the row sweep from the outer end
                for l in &loads {
                    c[l.i][1] += l.fz;
                }
                let mut r_in = 0.0;
                for i in (0..len).rev() {
                    let o = own(i);
                    let f = [c[i][0] - r_in + o[0], c[i][1] + o[1]];
                    let r_out = rs[i].row_out(f);
                    c[i][0] += r_out - r_in;
                    r_in = r_out;
                }
                push[p].add(r_in);
            }
            let periodic = matches!(part.ext, Ext::Periodic(_));
            let bulk = |i: usize| {
                let a = row.lo + i as i64;
                !(row.centre && i == 0)
                    && offs.iter().all(|o| {
                        let t = a + o;
                        if periodic {
                            t >= 0 && t < row.hi
                        } else {
                            t >= rn.lo && t < rn.hi
                        }
                    })
            };
            let order = (0..len)
                .filter(|&i| bulk(i))
                .chain((0..len).filter(|&i| !bulk(i)));
            for i in order {
                let out = rs[i].split(c[i], own(i));
                for (b, o) in offs.iter().enumerate() {
                    sink.deposit(p, row.lo + i as i64 + o, out[b]);
                }
                if d.row == RowKind::Trollope {
                    push[p].add(rs[i].row_push(own(i)));
                }
            }
            if d.row != RowKind::Rectified {
                for l in &loads {
                    let out = rs[l.i].split([0.0; 2], [0.0, l.fz]);
                    for (b, o) in offs.iter().enumerate() {
                        sink.deposit(p, row.lo + l.i as i64 + o, out[b]);
                    }
                    if d.row == RowKind::Trollope {
                        push[p].add(rs[l.i].row_push([0.0, l.fz]));
                    }
                }
            }
            rules.push(rs);
        }
        if d.row != RowKind::None {
            // the row forces end on the left wall, or meet the partner's at the centreline
            let r: Vec<f64> = push.iter().map(|a| a.value()).collect();
            for p in 0..np {
                let part = d.parts[p];
                if rows[p].len() == 0 || matches!(part.ext, Ext::Periodic(_)) {
                    continue;
                }
                if let Ext::Walls(..) = part.ext {
                    sink.wall(0, part.to_real([-r[p], 0.0]));
                } else {
                    let hx = 0.5 * (r[p] + r[1 - p]) - r[p];
                    if hx != 0.0 {
                        let out = rules[p][0].horizontal_correction(hx);
                        for (b, o) in offs.iter().enumerate() {
                            sink.deposit(p, rows[p].lo + o, out[b]);
                        }
                    }
                }
            }
        }
        if np == 2 && rows_next[0].centre {
            // each half of the centre grain holds half its total force
            let (a, b) = (next[0][0], next[1][0]);
            let half = [0.5 * (a[0] - b[0]), 0.5 * (a[1] + b[1])];
            next[0][0] = half;
            next[1][0] = [-half[0], half[1]];
        }
        cur = next;
    }
    // the base as the engine lists it
    let n = d.layers;
    let (mut x, mut f) = (Vec::new(), Vec::new());
    if np == 2 {
        let (r0, r1) = (d.parts[0].row(n), d.parts[1].row(n));
        for i in (usize::from(r1.centre)..r1.len()).rev() {
            x.push(-d.parts[1].x_own(n, r1.lo + i as i64));
            f.push([-cur[1][i][0], cur[1][i][1]]);
        }
        for i in 0..r0.len() {
            x.push(d.parts[0].x_own(n, r0.lo + i as i64));
            let mut v = cur[0][i];
            if i == 0 && r0.centre {
                v = [v[0] + -cur[1][0][0], v[1] + cur[1][0][1]];
            }
            f.push(v);
        }
    } else {
        let part = d.parts[0];
        let row = part.row(n);
        let mut v: Vec<(f64, F2)> = (0..row.len())
            .map(|i| (part.x_real(n, row.lo + i as i64), cur[0][i]))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        x = v.iter().map(|p| p.0).collect();
        f = v.iter().map(|p| p.1).collect();
    }
    let w = |s: usize| [walls[s][0].value(), walls[s][1].value()];
    Result {
        x,
        f,
        walls: [w(0), w(1)],
    }
}

/// Where a run happens.
#[derive(Clone, Copy, Debug)]
pub enum Geometry {
    Periodic(usize),
    Walls(usize),
    /// Surface slope, poured (the left half runs the rule itself in mirrored space) or sieved.
    Wedge(f64, bool),
}

pub fn domain(shape: Shape, g: Geometry, layers: usize, weight: f64, row: RowKind) -> Domain {
    let slab = |w: usize, ext: Ext| Part {
        shape,
        x_off: -0.5 * (w as f64 - 1.0) * shape.spacing,
        mirrored: false,
        ext,
    };
    let parts = match g {
        Geometry::Periodic(w) => vec![slab(w, Ext::Periodic(w))],
        Geometry::Walls(w) => {
            let l = w as f64 * shape.spacing;
            vec![slab(w, Ext::Walls(-0.5 * l, 0.5 * l))]
        }
        Geometry::Wedge(chi, poured) => {
            let right = Part {
                shape,
                x_off: 0.0,
                mirrored: false,
                ext: Ext::Wedge(chi),
            };
            let left = Part {
                shape: if poured { shape } else { shape.mirrored() },
                mirrored: true,
                ..right
            };
            vec![right, left]
        }
    };
    Domain {
        parts,
        row,
        layers,
        weight,
        loads: Vec::new(),
    }
}

pub fn lattice_json(g: Geometry, layers: usize) -> Value {
    match g {
        Geometry::Periodic(w) => {
            json!({"kind": "slab", "width": w, "layers": layers, "sides": "periodic"})
        }
        Geometry::Walls(w) => {
            json!({"kind": "slab", "width": w, "layers": layers, "sides": "walls"})
        }
        Geometry::Wedge(chi, poured) => json!({"kind": "wedge", "layers": layers,
            "surface_slope": chi, "construction": if poured { "poured" } else { "sieved" }}),
    }
}

/// Two point loads: near the left third of an early layer and on the right (slab) or left (wedge)
/// half further down, each on a grain that is neither a centre grain nor on the wrap.
pub fn place_loads(d: &mut Domain) {
    let layers = d.layers;
    let np = d.parts.len();
    let mut loads = Vec::new();
    // the first layer (from 1) whose rows hold four grains
    let first = (1..layers)
        .find(|&n| d.parts.iter().all(|p| p.row(n).len() >= 4))
        .expect("rows of four grains");
    for (layer, part, frac, fz) in [(first, 0, 0.33, 2.5), (layers / 2, np - 1, 0.9, -0.75)] {
        let row = d.parts[part].row(layer);
        let len = row.len();
        assert!(len >= 4, "row {layer} too short for a load");
        let i = ((frac * len as f64) as usize).clamp(1, len - 2);
        loads.push(Load { layer, part, i, fz });
    }
    d.loads = loads;
}

pub fn engine_run(rule: &Value, g: Geometry, d: &Domain, isa: Isa) -> Outcome {
    let pl: Vec<Value> = d
        .loads
        .iter()
        .map(|l| {
            let part = d.parts[l.part];
            let a = part.row(l.layer).lo + l.i as i64;
            json!({"layer": l.layer, "x": part.x_real(l.layer, a), "fz": l.fz})
        })
        .collect();
    let sc = valid(
        lattice_json(g, d.layers),
        rule.clone(),
        json!({"grain_weight": d.weight, "point_loads": pl}),
    );
    propagate_on(&sc, isa).expect("propagates")
}

/// The base of an outcome against the reference, on the bits.
pub fn assert_base(o: &Outcome, r: &Result, what: &str) {
    assert_eq!(o.base.x.len(), r.x.len(), "{what}: base sites");
    for (j, x) in r.x.iter().enumerate() {
        assert!((o.base.x[j] - x).abs() < 1e-9, "{what}: site {j} position");
    }
    for j in 0..r.x.len() {
        assert_eq!(
            (o.base.force_x[j].to_bits(), o.base.force_z[j].to_bits()),
            (r.f[j][0].to_bits(), r.f[j][1].to_bits()),
            "{what}: site {j} (x = {}): engine ({:e}, {:e}) reference ({:e}, {:e})",
            r.x[j],
            o.base.force_x[j],
            o.base.force_z[j],
            r.f[j][0],
            r.f[j][1]
        );
    }
}

pub fn check(rule: &Value, g: Geometry, layers: usize, weight: f64) {
    let (r, m, shape, row) = rule_of(rule);
    let mut d = domain(shape, g, layers, weight, row);
    place_loads(&mut d);
    let res = simulate(&d, |_, p, len| {
        vec![
            if p == 1 && matches!(g, Geometry::Wedge(_, false)) {
                m
            } else {
                r
            };
            len
        ]
    });
    for isa in Isa::available() {
        let o = engine_run(rule, g, &d, isa);
        let what = format!("{rule} {g:?} layers {layers} weight {weight} {isa:?}");
        assert_base(&o, &res, &what);
        if let Some(w) = o.walls {
            let tol = 1e-12 * o.total_load.fz.abs().max(1.0);
            for (got, want) in [
                (w.left.fx, res.walls[0][0]),
                (w.left.fz, res.walls[0][1]),
                (w.right.fx, res.walls[1][0]),
                (w.right.fz, res.walls[1][1]),
            ] {
                assert!((got - want).abs() <= tol, "{what}: wall {got} vs {want}");
            }
        }
    }
}
