//! Self-contact of a rod of thickness h: a quadratic penalty on pairs of centreline points
//! that are far apart along the rod but closer than h in the plane (and, with the wall
//! option, on points behind the clamp's wall x = 0), entering the moment balance through
//! the internal force exactly as the weight does.
//!
//! The centreline is sampled at M points σ_a = a/(M − 1), both ends included (the tip
//! and the clamp can touch; trapezoid weights w_a), r(σ_a) = Q_a·(cos θ, sin θ) with Q
//! the interpolated spectral integral. The penalty energy is
//! E_c = k Σ_{pairs} w_a w_b ψ(h − |r_a − r_b|) + k h Σ_{wall} w_a ψ(h/2 − x_a), over pairs
//! with |σ_a − σ_b| ≥ SEPARATION·h, with k = k̂ / h² and ψ(g) ≈ ½ g₊² (its onset
//! smoothed over ONSET·h). Its forces f_a = −∂E_c/∂r_a act along
//! the line between the touching points, equal and opposite. The internal force carried
//! across s is the sum of the external forces beyond it, F(s) = F_weight + Σ_{σ_a > s} f_a,
//! and the moment balance M′ + r′ × F = 0 with M = θ′ + m_a gains t⊥(s)·F_c(s), where
//! t⊥ = (−sin θ, cos θ): the same way the weight gives −G(1 − s) cos θ. That term is a
//! step function of s (each sample's force is a point force), so it is collocated in
//! integrated form: t⊥·F_c = −m_c′ with m_c(s) = Σ_{σ_a > s} (r_a − r(s)) × f_a, the
//! moment about r(s) of the contact forces beyond s, which is continuous (kinks only);
//! the residual gains −(D m_c)(s_i). With the tip condition this makes κ0 exact for a
//! given force distribution, where collocating the step itself would err by O(1/N).

use crate::spectral::Grid;
use faer::Mat;
use std::sync::Arc;

/// Points closer than this many thicknesses along the rod never repel (a bent rod of
/// curvature radius above 1.3 h keeps such neighbours more than h apart).
pub const SEPARATION: f64 = 4.0;
/// Samples per thickness along the rod.
pub const SAMPLES_PER_H: f64 = 16.0;
const MIN_SAMPLES: usize = 256;
const MAX_SAMPLES: usize = 8192;
/// The grid degree from which the contact Jacobian takes D·G by the Chebyshev transform
/// rather than as a matrix product: at N = 64 the product was the faster (a touching
/// solve 0.39 ms against 0.50 ms by transforms), at N = 1024 the transforms (67 against
/// 122 ms for a whole Jacobian).
const TRANSFORM_FROM: usize = 256;

/// A contact equilibrium is accepted when its deepest penetration is at most this
/// fraction of h; the solver raises the stiffness by √10 a step (at most 10⁴ times) until
/// it is, and labels the state penetrating where Newton fails first.
pub const PENETRATION_TOL: f64 = 0.01;
/// The penalty's onset is smoothed over this fraction of h: ψ(g) = k g³/(6δ) for
/// 0 < g < δ, then k(g²/2 − δg/2 + δ²/6), so that the force ψ′ and the stiffness ψ″ are
/// continuous and Newton does not chatter as pairs enter and leave.
pub const ONSET: f64 = 1e-3;
/// Samples per chunk of the broad phase.
const CHUNK: usize = 16;

/// ψ(g)/k, ψ′(g)/k and ψ″(g)/k of the smoothed quadratic penalty with onset `delta`.
fn penalty(g: f64, delta: f64) -> (f64, f64, f64) {
    if g <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if g < delta {
        (g * g * g / (6.0 * delta), g * g / (2.0 * delta), g / delta)
    } else {
        (
            0.5 * g * g - 0.5 * delta * g + delta * delta / 6.0,
            g - 0.5 * delta,
            1.0,
        )
    }
}

/// The number of centreline samples for thickness `h`.
pub fn samples_for(h: f64) -> usize {
    ((SAMPLES_PER_H / h).ceil() as usize).clamp(MIN_SAMPLES, MAX_SAMPLES)
}

/// The contact model of one parameter point: thickness, wall, stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    pub h: f64,
    pub wall: bool,
    /// k̂; the penalty stiffness is k̂ / h².
    pub stiffness: f64,
}

impl ContactModel {
    /// The model of `p`, or `None` when h = 0 (contact off).
    pub fn of(p: &crate::model::Params) -> Option<Self> {
        (p.h > 0.0).then_some(Self {
            h: p.h,
            wall: p.wall,
            stiffness: p.stiffness,
        })
    }

    fn k(&self) -> f64 {
        self.stiffness / (self.h * self.h)
    }

    /// Whether any penalty can act on the shape with nodal angles `theta`. A curve whose
    /// tangent angle spans less than 2·acos(1/SEPARATION) keeps points SEPARATION·h apart
    /// along it at least h apart in the plane; one with |θ| < acos(1/(2·SEPARATION)) moves
    /// away from the wall. Both bounds keep a margin of 0.1 rad for the interpolant's
    /// overshoot between nodes.
    pub fn may_touch(&self, theta: &[f64]) -> bool {
        let (lo, hi) = super::geometry::theta_span(theta);
        if !(lo.is_finite() && hi.is_finite()) {
            return true;
        }
        let pairs = hi - lo >= 2.0 * (1.0 / SEPARATION).acos() - 0.1;
        let wall = self.wall && lo.abs().max(hi.abs()) >= (0.5 / SEPARATION).acos() - 0.1;
        pairs || wall
    }
}

/// The samples of one grid and the maps from nodal θ to them.
#[derive(Debug)]
pub struct ContactBasis {
    grid: Arc<Grid>,
    pub m: usize,
    /// Sample positions σ_a = a/(M − 1), both ends included.
    pub sigma: Vec<f64>,
    /// Their trapezoid weights (1/(M − 1), halved at the ends).
    weight: Vec<f64>,
    /// r(σ_a) = Q_a · (cos θ, sin θ): interpolated cumulative integral, M × (N + 1).
    q: Mat<f64>,
    /// The same Q by rows (sample-major, row a at a·(N + 1)), for the Jacobian's loops
    /// over one sample's row.
    q_rows: Vec<f64>,
    /// For each node i, the first sample beyond it (σ_a > s_i).
    first: Vec<usize>,
}

impl ContactBasis {
    pub fn new(grid: Arc<Grid>, m: usize) -> Self {
        let n = grid.degree();
        let nodes = grid.nodes();
        // the ends are samples: a contact at the tip or at the clamp acts there
        let step = 1.0 / (m - 1) as f64;
        let sigma: Vec<f64> = (0..m).map(|a| a as f64 * step).collect();
        let weight: Vec<f64> = (0..m)
            .map(|a| {
                if a == 0 || a == m - 1 {
                    0.5 * step
                } else {
                    step
                }
            })
            .collect();
        let mut p = Mat::<f64>::zeros(m, n + 1);
        for (a, &t) in sigma.iter().enumerate() {
            if let Some(j) = nodes.iter().position(|&s| s == t) {
                p[(a, j)] = 1.0;
                continue;
            }
            let c: Vec<f64> = (0..=n)
                .map(|j| crate::spectral::lobatto_weight(j, n) / (t - nodes[j]))
                .collect();
            let den: f64 = c.iter().sum();
            for (j, cj) in c.iter().enumerate() {
                p[(a, j)] = cj / den;
            }
        }
        let q = &p * grid.cumulative_matrix();
        let q_rows = (0..m)
            .flat_map(|a| (0..=n).map(move |j| (a, j)))
            .map(|(a, j)| q[(a, j)])
            .collect();
        let first = nodes
            .iter()
            // σ_a > s ⇔ a > s·(M − 1)
            .map(|&s| (((s * (m - 1) as f64).floor() as usize) + 1).min(m))
            .collect();
        Self {
            grid,
            m,
            sigma,
            weight,
            q,
            q_rows,
            first,
        }
    }
}

/// One penetrating pair of samples a < b: Δ = r_a − r_b, d = |Δ| < h; w = k w_a w_b.
#[derive(Debug, Clone, Copy)]
struct Pair {
    a: usize,
    b: usize,
    w: f64,
    dx: f64,
    dy: f64,
    d: f64,
}

/// What the penalty finds at one shape.
#[derive(Debug, Clone)]
pub struct Touch {
    h: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// The centreline at the nodes.
    node_x: Vec<f64>,
    node_y: Vec<f64>,
    pairs: Vec<Pair>,
    /// Samples behind the wall, their depth h/2 − x and their stiffness k h w_a.
    wall: Vec<(usize, f64, f64)>,
    /// Force on each sample (zero where none acts).
    pub force: Vec<[f64; 2]>,
    /// Deepest penetration (h − d, or h/2 − x at the wall); 0 when nothing touches.
    pub penetration: f64,
    /// Penalty energy E_c.
    pub energy: f64,
}

impl Touch {
    /// Finds the penetrating pairs and wall samples of the shape `theta` and their forces.
    pub fn find(model: &ContactModel, basis: &ContactBasis, theta: &[f64]) -> Self {
        let m = basis.m;
        let (cos, sin) = crate::spectral::trig::cos_sin(theta);
        let x = crate::spectral::mat_vec(&basis.q, &cos);
        let y = crate::spectral::mat_vec(&basis.q, &sin);
        let node_x = basis.grid.cumulative(&cos);
        let node_y = basis.grid.cumulative(&sin);
        let h = model.h;
        let k = model.k();
        let gap = (SEPARATION * h * (m - 1) as f64).ceil() as usize;
        let mut pairs = if model.may_touch(theta) {
            close_pairs(&x, &y, h, gap)
        } else {
            Vec::new()
        };
        let w = &basis.weight;
        for p in &mut pairs {
            p.w = k * w[p.a] * w[p.b];
        }
        let wall: Vec<(usize, f64, f64)> = if model.wall {
            (gap.min(m)..m)
                .filter_map(|a| {
                    let depth = 0.5 * h - x[a];
                    (depth > 0.0).then_some((a, depth, k * h * w[a]))
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut force = vec![[0.0; 2]; m];
        let mut penetration = 0.0f64;
        let mut energy = 0.0;
        let delta = ONSET * h;
        for p in &pairs {
            let g = h - p.d;
            penetration = penetration.max(g);
            let (e, f, _) = penalty(g, delta);
            energy += p.w * e;
            let (ux, uy) = (p.dx / p.d, p.dy / p.d);
            let f = [p.w * f * ux, p.w * f * uy];
            force[p.a][0] += f[0];
            force[p.a][1] += f[1];
            force[p.b][0] -= f[0];
            force[p.b][1] -= f[1];
        }
        for &(a, depth, wall_k) in &wall {
            penetration = penetration.max(depth);
            let (e, f, _) = penalty(depth, delta);
            energy += wall_k * e;
            force[a][0] += wall_k * f;
        }
        Self {
            h,
            x,
            y,
            node_x,
            node_y,
            pairs,
            wall,
            force,
            penetration,
            energy,
        }
    }

    /// Whether any penalty acts.
    pub fn active(&self) -> bool {
        !self.pairs.is_empty() || !self.wall.is_empty()
    }

    /// Penetrating pairs and wall samples.
    pub fn pair_count(&self) -> usize {
        self.pairs.len() + self.wall.len()
    }

    /// Samples with a force on them, in order.
    pub fn active_samples(&self) -> Vec<usize> {
        let mut forced = vec![false; self.x.len()];
        for p in &self.pairs {
            forced[p.a] = true;
            forced[p.b] = true;
        }
        for w in &self.wall {
            forced[w.0] = true;
        }
        (0..forced.len()).filter(|&a| forced[a]).collect()
    }

    /// m_c(s_i) = Σ_{σ_a > s_i} (r_a − r_i) × f_a at every node.
    fn moment(&self, basis: &ContactBasis) -> Vec<f64> {
        let m = basis.m;
        // suffix sums of the forces and of their torques about the origin
        let mut force = [0.0; 2];
        let mut torque = 0.0;
        let mut sums = vec![([0.0; 2], 0.0); m + 1];
        for a in (0..m).rev() {
            let [fx, fy] = self.force[a];
            force[0] += fx;
            force[1] += fy;
            torque += self.x[a] * fy - self.y[a] * fx;
            sums[a] = (force, torque);
        }
        basis
            .first
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let ([fx, fy], t) = sums[a];
                t - (self.node_x[i] * fy - self.node_y[i] * fx)
            })
            .collect()
    }

    /// Adds −(D m_c)(s_i), the contact part t⊥·F_c of the moment balance in integrated
    /// form, to the interior rows of `r`.
    pub fn add_residual(&self, basis: &ContactBasis, theta: &[f64], r: &mut [f64]) {
        if !self.active() {
            return;
        }
        let n = theta.len() - 1;
        let dm = basis.grid.derivative(&self.moment(basis));
        for i in 1..n {
            r[i] -= dm[i];
        }
    }

    /// Adds the exact derivative of the contact rows to the interior rows of `j`:
    /// −D·G with G_ij = ∂m_c(s_i)/∂θ_j, where ∂r_a/∂θ_j = Q_aj t⊥_j, ∂r_i/∂θ_j =
    /// C_ij t⊥_j (C the cumulative integral) and ∂f_a/∂θ_j comes from the 2 × 2
    /// stiffness of each pair: G_ij = t⊥_j × Σ_a Q_aj f_a + Σ_a r_a × ∂f_a/∂θ_j
    /// − C_ij t⊥_j × F_i − r_i × Σ_a ∂f_a/∂θ_j, the sums over σ_a > s_i.
    pub fn add_jacobian(&self, basis: &ContactBasis, theta: &[f64], jac: &mut Mat<f64>) {
        if !self.active() {
            return;
        }
        let n = theta.len() - 1;
        let cols = n + 1;
        debug_assert_eq!(basis.q.ncols(), cols, "the basis of another grid");
        let samples = self.active_samples();
        // each forced sample's place in `samples`
        let mut index = vec![usize::MAX; basis.m];
        for (c, &a) in samples.iter().enumerate() {
            index[a] = c;
        }
        let q_row = |a: usize| &basis.q_rows[a * cols..(a + 1) * cols];
        // v[c] holds ∂f_c/∂θ_j for j = 0..=N: x components, then y components
        let mut v = vec![0.0; samples.len() * 2 * cols];
        let (tperp_x, tperp_y): (Vec<f64>, Vec<f64>) =
            theta.iter().map(|&t| (-libm::sin(t), libm::cos(t))).unzip();
        pair_rows(
            &self.pairs,
            self.h,
            &basis.q_rows,
            &index,
            [&tperp_x, &tperp_y],
            &mut v,
        );
        for &(a, depth, wall_k) in &self.wall {
            // f = k h w_a ψ′(h/2 − x_a) x̂: ∂f_x/∂θ_j = −k h w_a ψ″ Q_aj t⊥_j,x
            let (_, _, stiff) = penalty(depth, ONSET * self.h);
            let base = index[a] * 2 * cols;
            for (j, (&q, &t)) in q_row(a).iter().zip(&tperp_x).enumerate() {
                v[base + j] -= wall_k * stiff * q * t;
            }
        }
        // Sweep the nodes from the tip, adding each sample once it lies beyond the node:
        // qf = Σ Q_aj f_a, rv = Σ r_a × ∂f_a/∂θ_j, dv = Σ ∂f_a/∂θ_j, force = Σ f_a.
        let mut qf = vec![0.0; 2 * cols];
        let mut rv = vec![0.0; cols];
        let mut dv = vec![0.0; 2 * cols];
        let mut force = [0.0; 2];
        let mut next = samples.len();
        let cum = basis.grid.cumulative_matrix();
        // G by columns (column j at j·cols), each differentiated on its own below
        let mut g = vec![0.0; cols * cols];
        for i in (0..=n).rev() {
            while next > 0 && samples[next - 1] >= basis.first[i] {
                next -= 1;
                let a = samples[next];
                let [fx, fy] = self.force[a];
                force[0] += fx;
                force[1] += fy;
                let (xa, ya) = (self.x[a], self.y[a]);
                let base = next * 2 * cols;
                for (j, &q) in q_row(a).iter().enumerate() {
                    qf[j] += q * fx;
                    qf[cols + j] += q * fy;
                    let (vx, vy) = (v[base + j], v[base + cols + j]);
                    rv[j] += xa * vy - ya * vx;
                    dv[j] += vx;
                    dv[cols + j] += vy;
                }
            }
            let (xi, yi) = (self.node_x[i], self.node_y[i]);
            for j in 0..cols {
                let (tx, ty) = (tperp_x[j], tperp_y[j]);
                let first = tx * qf[cols + j] - ty * qf[j];
                let own = cum[(i, j)] * (tx * force[1] - ty * force[0]);
                let arm = xi * dv[cols + j] - yi * dv[j];
                g[j * cols + i] = first + rv[j] - own - arm;
            }
        }
        if n < TRANSFORM_FROM {
            // small grids: the matrix product beats N + 1 transforms
            let g = faer::MatRef::from_column_major_slice(&g, cols, cols);
            let dg = basis.grid.d1() * g;
            for j in 0..cols {
                for i in 1..n {
                    jac[(i, j)] -= dg[(i, j)];
                }
            }
            return;
        }
        // D·G a column at a time by the Chebyshev transform: O(N² log N) where the
        // matrix product is (N + 1)³ (60 of 122 ms of this Jacobian at N = 1024)
        let mut dg = vec![0.0; cols];
        for (j, column) in g.chunks_exact(cols).enumerate() {
            basis.grid.derivative_into(column, &mut dg);
            for i in 1..n {
                jac[(i, j)] -= dg[i];
            }
        }
    }

    /// The touching stretches: runs of forced samples, with their resultant force and
    /// the force-weighted point it acts at.
    pub fn zones(&self, sigma: &[f64]) -> Vec<Zone> {
        let samples = self.active_samples();
        let mut zones: Vec<Zone> = Vec::new();
        let mut start = 0;
        while start < samples.len() {
            let mut end = start;
            while end + 1 < samples.len() && samples[end + 1] <= samples[end] + 2 {
                end += 1;
            }
            let run = &samples[start..=end];
            let (mut fx, mut fy, mut wsum, mut px, mut py) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for &a in run {
                let [x, y] = self.force[a];
                let w = x.hypot(y);
                fx += x;
                fy += y;
                wsum += w;
                px += w * self.x[a];
                py += w * self.y[a];
            }
            let (cx, cy) = if wsum > 0.0 {
                (px / wsum, py / wsum)
            } else {
                (self.x[run[0]], self.y[run[0]])
            };
            zones.push(Zone {
                s_from: sigma[run[0]],
                s_to: sigma[*run.last().expect("non-empty run")],
                x: cx,
                y: cy,
                fx,
                fy,
                wall: run.iter().any(|a| self.wall.iter().any(|w| w.0 == *a)),
            });
            start = end + 1;
        }
        zones
    }
}

/// One touching stretch of the rod and the resultant contact force on it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Zone {
    pub s_from: f64,
    pub s_to: f64,
    pub x: f64,
    pub y: f64,
    pub fx: f64,
    pub fy: f64,
    /// Pressed against the clamp's wall (rather than the rod itself).
    pub wall: bool,
}

/// Every pair's part of ∂f/∂θ_j at its two samples, into `v` (each forced sample's x
/// row, then its y row, in the order `index` gives): with Δq_j = Q_aj − Q_bj and the
/// pair's 2 × 2 stiffness K = k w_a w_b [ −ψ″ u uᵀ + (ψ′/d)(I − u uᵀ) ], g_j =
/// K (Δq_j t⊥_j) is added to a's rows and subtracted from b's. `q_rows` is Q by rows and
/// `tperp` t⊥'s x and y components at the nodes. The Jacobian's hot loop (pairs × (N + 1)
/// of it): compiled with AVX2 and FMA where the CPU has them, as the spectral kernels are.
fn pair_rows(
    pairs: &[Pair],
    h: f64,
    q_rows: &[f64],
    index: &[usize],
    tperp: [&[f64]; 2],
    v: &mut [f64],
) {
    crate::spectral::kernels::wide_or_portable!(
        wide::pair_rows,
        pair_rows_impl::<false>,
        pairs,
        h,
        q_rows,
        index,
        tperp,
        v
    )
}

#[inline(always)]
fn pair_rows_impl<const FMA: bool>(
    pairs: &[Pair],
    h: f64,
    q_rows: &[f64],
    index: &[usize],
    tperp: [&[f64]; 2],
    v: &mut [f64],
) {
    use crate::spectral::kernels::madd;
    let cols = tperp[0].len();
    let [tx, ty] = tperp.map(|t| &t[..cols]);
    for p in pairs {
        debug_assert!(p.a < p.b, "pairs are ordered");
        let (ux, uy) = (p.dx / p.d, p.dy / p.d);
        let (_, f, stiff) = penalty(h - p.d, ONSET * h);
        let c = f / p.d;
        let kxx = p.w * (-stiff * ux * ux + c * (1.0 - ux * ux));
        let kyy = p.w * (-stiff * uy * uy + c * (1.0 - uy * uy));
        let kxy = p.w * (-stiff * ux * uy - c * ux * uy);
        let qa = &q_rows[p.a * cols..][..cols];
        let qb = &q_rows[p.b * cols..][..cols];
        // a < b, so the block of a comes first
        let (low, high) = v.split_at_mut(index[p.b] * 2 * cols);
        let (ax, ay) = low[index[p.a] * 2 * cols..][..2 * cols].split_at_mut(cols);
        let (bx, by) = high[..2 * cols].split_at_mut(cols);
        let (ay, by) = (&mut ay[..cols], &mut by[..cols]);
        for j in 0..cols {
            let dq = qa[j] - qb[j];
            let (wx, wy) = (dq * tx[j], dq * ty[j]);
            let (gx, gy) = (
                madd::<FMA>(kxx, wx, kxy * wy),
                madd::<FMA>(kxy, wx, kyy * wy),
            );
            ax[j] += gx;
            ay[j] += gy;
            bx[j] -= gx;
            by[j] -= gy;
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod wide {
    use super::Pair;

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn pair_rows(
        pairs: &[Pair],
        h: f64,
        q_rows: &[f64],
        index: &[usize],
        tperp: [&[f64]; 2],
        v: &mut [f64],
    ) {
        super::pair_rows_impl::<true>(pairs, h, q_rows, index, tperp, v)
    }
}

/// Pairs a < b, at least `gap` samples apart, closer than `h`: chunks of CHUNK samples
/// whose bounding boxes (grown by h) overlap are compared sample by sample.
fn close_pairs(x: &[f64], y: &[f64], h: f64, gap: usize) -> Vec<Pair> {
    let m = x.len();
    let chunks: Vec<(usize, usize, [f64; 4])> = (0..m)
        .step_by(CHUNK)
        .map(|start| {
            let end = (start + CHUNK).min(m);
            let mut b = [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ];
            for a in start..end {
                b[0] = b[0].min(x[a]);
                b[1] = b[1].max(x[a]);
                b[2] = b[2].min(y[a]);
                b[3] = b[3].max(y[a]);
            }
            (start, end, b)
        })
        .collect();
    let mut pairs = Vec::new();
    let h2 = h * h;
    for (ci, &(s1, e1, b1)) in chunks.iter().enumerate() {
        for &(s2, e2, b2) in &chunks[ci..] {
            if e2 - 1 < s1 + gap {
                // even the farthest pair of the two chunks is within the separation
                continue;
            }
            if b1[0] - h > b2[1] || b2[0] - h > b1[1] || b1[2] - h > b2[3] || b2[2] - h > b1[3] {
                continue;
            }
            for a in s1..e1 {
                for b in s2.max(a + gap)..e2 {
                    let (dx, dy) = (x[a] - x[b], y[a] - y[b]);
                    let d2 = dx * dx + dy * dy;
                    if d2 < h2 && d2 > 0.0 {
                        pairs.push(Pair {
                            a,
                            b,
                            w: 0.0,
                            dx,
                            dy,
                            d: d2.sqrt(),
                        });
                    }
                }
            }
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pair kernel against the loop it replaced, written here with faer's indexing of
    /// Q (column-major) and a binary search for each sample's place: the portable copy
    /// bit for bit, the fused one to rounding. At a 1.25-turn loop (thousands of pairs).
    #[test]
    fn the_pair_kernel_matches_a_direct_loop() {
        let grid = Arc::new(Grid::new(48));
        let basis = ContactBasis::new(grid.clone(), samples_for(0.02));
        let model = ContactModel {
            h: 0.02,
            wall: false,
            stiffness: 1e6,
        };
        let theta: Vec<f64> = grid
            .nodes()
            .iter()
            .map(|&s| -2.5 * std::f64::consts::PI * s)
            .collect();
        let touch = Touch::find(&model, &basis, &theta);
        assert!(touch.pairs.len() > 1000, "{} pairs", touch.pairs.len());
        let cols = theta.len();
        let samples = touch.active_samples();
        let tx: Vec<f64> = theta.iter().map(|&t| -libm::sin(t)).collect();
        let ty: Vec<f64> = theta.iter().map(|&t| libm::cos(t)).collect();
        let mut reference = vec![0.0; samples.len() * 2 * cols];
        for p in &touch.pairs {
            let (ux, uy) = (p.dx / p.d, p.dy / p.d);
            let (_, f, stiff) = penalty(touch.h - p.d, ONSET * touch.h);
            let c = f / p.d;
            let kxx = p.w * (-stiff * ux * ux + c * (1.0 - ux * ux));
            let kyy = p.w * (-stiff * uy * uy + c * (1.0 - uy * uy));
            let kxy = p.w * (-stiff * ux * uy - c * ux * uy);
            for j in 0..cols {
                let dq = basis.q[(p.a, j)] - basis.q[(p.b, j)];
                let (wx, wy) = (dq * tx[j], dq * ty[j]);
                let g = [kxx * wx + kxy * wy, kxy * wx + kyy * wy];
                for (sample, sign) in [(p.a, 1.0), (p.b, -1.0)] {
                    let base = samples.binary_search(&sample).unwrap() * 2 * cols;
                    reference[base + j] += sign * g[0];
                    reference[base + cols + j] += sign * g[1];
                }
            }
        }
        let mut index = vec![usize::MAX; basis.m];
        for (c, &a) in samples.iter().enumerate() {
            index[a] = c;
        }
        let run = |fused: bool| {
            let mut v = vec![0.0; samples.len() * 2 * cols];
            let (pairs, q) = (&touch.pairs, &basis.q_rows);
            match fused {
                true => pair_rows_impl::<true>(pairs, touch.h, q, &index, [&tx, &ty], &mut v),
                false => pair_rows_impl::<false>(pairs, touch.h, q, &index, [&tx, &ty], &mut v),
            }
            v
        };
        assert!(
            run(false) == reference,
            "the portable copy changed the bits"
        );
        let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = run(true)
            .iter()
            .zip(&reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            scale > 0.0 && worst <= 1e-12 * scale,
            "{worst} against {scale}"
        );
    }
}
