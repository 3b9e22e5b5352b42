//! Small-angle references: the closed-form local solution and the sine-series (Galerkin)
//! solution of the linearised mixed equation θ'' + A d/ds[K_w θ'] − G(1 − s) = 0
//! (arXiv:2509.17572, SI "Series solution: nonlocal sensing and local actuation").

use faer::Mat;
use faer::linalg::solvers::Solve;
use std::f64::consts::PI;

/// κ0 of the linear local solution θ = G/(1+A)·(s²/2 − s³/6 − s/2).
pub fn local_kappa0(g: f64, a: f64) -> f64 {
    -g / (2.0 * (1.0 + a))
}

/// ỹ(1) of the linear local solution.
pub fn local_tip_y(g: f64, a: f64) -> f64 {
    -g / (8.0 * (1.0 + a))
}

/// θ(s) of the linear local solution.
pub fn local_theta(g: f64, a: f64, s: f64) -> f64 {
    g / (1.0 + a) * (s * s / 2.0 - s * s * s / 6.0 - s / 2.0)
}

/// θ(s) = Σ_{n<M} a_n sin(k_n s), k_n = (2n + 1)π/2: each term has θ(0) = 0, θ'(1) = 0.
#[derive(Debug, Clone)]
pub struct SineSeries {
    pub coeffs: Vec<f64>,
}

impl SineSeries {
    fn k(n: usize) -> f64 {
        (2 * n + 1) as f64 * PI / 2.0
    }

    /// Solves the Galerkin system for M terms with kernel width `w` (0: local).
    pub fn solve(g: f64, a: f64, w: f64, terms: usize) -> Self {
        Self::solve_gains(g, w, &[a], terms)
            .pop()
            .expect("one gain")
    }

    /// The series for several gains at one width (the feedback projection, which costs
    /// most, is built once).
    pub fn solve_gains(g: f64, w: f64, gains: &[f64], terms: usize) -> Vec<Self> {
        let m = terms.max(1);
        let b = (w > 0.0).then(|| feedback_projection(w, m));
        gains
            .iter()
            .map(|&a| Self::galerkin(g, a, b.as_ref(), m))
            .collect()
    }

    fn galerkin(g: f64, a: f64, b: Option<&Mat<f64>>, m: usize) -> Self {
        let mut lhs = Mat::<f64>::zeros(m, m);
        let mut rhs = Mat::<f64>::zeros(m, 1);
        for i in 0..m {
            let ki = Self::k(i);
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            // 2∫(1 − s) sin(k s) ds = 2(1/k − sin k / k²)
            rhs[(i, 0)] = g * 2.0 * (1.0 / ki - sign / (ki * ki));
            lhs[(i, i)] = -ki * ki;
            for j in 0..m {
                lhs[(i, j)] += match b {
                    Some(b) => a * b[(i, j)],
                    None if i == j => -a * ki * ki,
                    None => 0.0,
                };
            }
        }
        let lu = lhs.partial_piv_lu();
        lu.solve_in_place(rhs.as_mut());
        Self {
            coeffs: (0..m).map(|i| rhs[(i, 0)]).collect(),
        }
    }

    pub fn theta(&self, s: f64) -> f64 {
        self.coeffs
            .iter()
            .enumerate()
            .map(|(n, c)| c * libm::sin(Self::k(n) * s))
            .sum()
    }

    /// θ'(0) = Σ a_n k_n.
    pub fn kappa0(&self) -> f64 {
        self.coeffs
            .iter()
            .enumerate()
            .map(|(n, c)| c * Self::k(n))
            .sum()
    }

    /// ỹ(1) ≈ ∫₀¹ θ ds = Σ a_n / k_n (small angles: sin θ ≈ θ).
    pub fn tip_y(&self) -> f64 {
        self.coeffs
            .iter()
            .enumerate()
            .map(|(n, c)| c / Self::k(n))
            .sum()
    }
}

/// B_mn = 2∫₀¹ sin(k_m s) · d/ds[K_w ψ_n](s) ds with ψ_n = k_n cos(k_n s), by composite
/// Gauss–Legendre quadrature (independent of the Chebyshev machinery).
fn feedback_projection(w: f64, m: usize) -> Mat<f64> {
    let (s, q) = composite_gauss_legendre(((4.0 / w).ceil() as usize).max(16), 20);
    let p = s.len();
    let norm = 1.0 / ((2.0 * PI).sqrt() * w);
    // dK[n][i] = ∫ g'(s_i − s') ψ_n(s') ds',  g'(d) = −d/w² g(d)
    let mut dk = vec![vec![0.0; p]; m];
    let psi: Vec<Vec<f64>> = (0..m)
        .map(|n| {
            let k = SineSeries::k(n);
            s.iter().map(|&t| k * libm::cos(k * t)).collect()
        })
        .collect();
    for i in 0..p {
        let kern: Vec<f64> = (0..p)
            .map(|j| {
                let d = s[i] - s[j];
                q[j] * (-d / (w * w)) * norm * libm::exp(-(d * d) / (2.0 * w * w))
            })
            .collect();
        for n in 0..m {
            dk[n][i] = kern.iter().zip(&psi[n]).map(|(a, b)| a * b).sum();
        }
    }
    Mat::from_fn(m, m, |mi, n| {
        let k = SineSeries::k(mi);
        2.0 * (0..p)
            .map(|i| q[i] * libm::sin(k * s[i]) * dk[n][i])
            .sum::<f64>()
    })
}

/// Nodes and weights of `panels` equal Gauss–Legendre panels of `q` points on [0, 1].
fn composite_gauss_legendre(panels: usize, q: usize) -> (Vec<f64>, Vec<f64>) {
    let (x, w) = gauss_legendre(q);
    let h = 1.0 / panels as f64;
    let mut nodes = Vec::with_capacity(panels * q);
    let mut weights = Vec::with_capacity(panels * q);
    for p in 0..panels {
        let a = p as f64 * h;
        for (xi, wi) in x.iter().zip(&w) {
            nodes.push(a + 0.5 * h * (xi + 1.0));
            weights.push(0.5 * h * wi);
        }
    }
    (nodes, weights)
}

/// Gauss–Legendre nodes and weights on [−1, 1] by Newton's method on P_q.
pub(crate) fn gauss_legendre(q: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; q];
    let mut w = vec![0.0; q];
    for i in 0..q {
        let mut z = libm::cos(PI * (i as f64 + 0.75) / (q as f64 + 0.5));
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=q {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = q as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_for_high_degree() {
        let (x, w) = gauss_legendre(20);
        let integral: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(38)).sum();
        assert!((integral - 2.0 / 39.0).abs() < 1e-14);
    }

    #[test]
    fn local_series_matches_closed_form() {
        let series = SineSeries::solve(1.0, 0.5, 0.0, 400);
        assert!((series.tip_y() - local_tip_y(1.0, 0.5)).abs() < 1e-9);
        for s in [0.2, 0.5, 0.9] {
            assert!((series.theta(s) - local_theta(1.0, 0.5, s)).abs() < 1e-7);
        }
    }
}
