//! Kernels that stay accurate when the Gaussian is narrower than the node spacing:
//! product integration of the Gaussian against the Chebyshev interpolant.
//!
//! Clenshaw–Curtis weights integrate g_w(s_i − s′) f(s′) well only while the nodes
//! resolve the Gaussian: in the middle of the rod the spacing is ≈ π/(2N), so W = 10⁻⁴
//! would need N ≈ 10⁴. Instead, write f as its interpolant Σ a_k T_k(2s′ − 1) (a = C f)
//! and integrate each T_k against the Gaussian exactly enough:
//! (K f)(s_i) = Σ_k μ_k(s_i) a_k with μ_k(s_i) = ∫₀¹ g_w(s_i − u) T_k(2u − 1) du, by
//! composite Gauss–Legendre in φ (u = sin²(φ/2), T_k = (−1)^k cos kφ) over the window
//! |u − s_i| ≤ 8.6 w where the Gaussian exceeds 10⁻¹⁶ of its peak. Panels are short
//! enough for both the Gaussian and cos Nφ. The matrix is then exact for every
//! polynomial of degree N, whatever w; what remains is whether θ and m_a are resolved,
//! which the coefficient tail measures.

use crate::spectral::Grid;
use faer::Mat;
use std::f64::consts::PI;

/// Half-width of the integration window in units of w: exp(−8.6²/2) ≈ 9 × 10⁻¹⁷.
const WINDOW: f64 = 8.6;
/// Clenshaw–Curtis is kept when its error on constants is below this.
const CC_ACCEPT: f64 = 1e-14;

fn gaussian(d: f64, w: f64) -> f64 {
    libm::exp(-(d * d) / (2.0 * w * w)) / ((2.0 * PI).sqrt() * w)
}

/// Exact ∫₀¹ g_w(s − u) du (the kernel applied to the constant 1).
fn exact_mass(s: f64, w: f64) -> f64 {
    let r = std::f64::consts::SQRT_2 * w;
    0.5 * (libm::erf((1.0 - s) / r) + libm::erf(s / r))
}

/// Worst error of the Clenshaw–Curtis kernel on the constant function.
fn cc_error(grid: &Grid, w: f64) -> f64 {
    let s = grid.nodes();
    let cc = grid.weights();
    s.iter()
        .map(|&si| {
            let quad: f64 = s
                .iter()
                .zip(cc)
                .map(|(&sj, &c)| c * gaussian(si - sj, w))
                .sum();
            (quad - exact_mass(si, w)).abs()
        })
        .fold(0.0, f64::max)
}

/// The kernel K_w on the grid (identity for w = 0) and its worst error on constants.
/// Clenshaw–Curtis when it is accurate, product integration otherwise.
pub fn kernel_matrix(grid: &Grid, w: f64) -> (Mat<f64>, f64) {
    let n = grid.len();
    if w == 0.0 {
        return (Mat::identity(n, n), 0.0);
    }
    let err = cc_error(grid, w);
    if err <= CC_ACCEPT {
        let (s, cc) = (grid.nodes(), grid.weights());
        return (
            Mat::from_fn(n, n, |i, j| cc[j] * gaussian(s[i] - s[j], w)),
            err,
        );
    }
    let (mu, err) = moments(grid, w, grid.degree());
    (mu * grid_coefficients(grid), err)
}

/// The error `kernel_matrix` would report, without building the matrix.
pub fn kernel_error(grid: &Grid, w: f64) -> f64 {
    if w == 0.0 {
        return 0.0;
    }
    let err = cc_error(grid, w);
    if err <= CC_ACCEPT {
        return err;
    }
    moments(grid, w, 0).1
}

fn grid_coefficients(grid: &Grid) -> &Mat<f64> {
    grid.coefficient_matrix()
}

/// μ_k(s_i), k = 0..=kmax, as an (N+1) × (kmax+1) matrix, and the worst error of μ_0
/// against the exact mass.
fn moments(grid: &Grid, w: f64, kmax: usize) -> (Mat<f64>, f64) {
    const GL: usize = 20;
    let (gx, gw) = super::linear::gauss_legendre(GL);
    let n = grid.degree();
    let phi_of = |u: f64| 2.0 * libm::asin(u.clamp(0.0, 1.0).sqrt());
    // A panel spans at most half a period of cos Nφ and, since du/dφ ≤ ½, at most one
    // standard deviation of the Gaussian.
    let h_cos = PI / n as f64;
    let h_max = h_cos.min(2.0 * w);
    let mut mu = Mat::<f64>::zeros(grid.len(), kmax + 1);
    let mut err = 0.0f64;
    let mut t = vec![0.0; kmax + 1];
    for (i, &node) in grid.nodes().iter().enumerate() {
        // Work from the nearer end: past s = ½ mirror to 1 − s (exact in floating point),
        // where T_k(2u − 1) becomes (−1)^k T_k(2v − 1), so that the distance to the end the
        // Gaussian may touch keeps its relative precision.
        let mirrored = node > 0.5;
        let si = if mirrored { 1.0 - node } else { node };
        // Panels in ψ = φ − φ_i, and u − s_i = sin(ψ/2)·sin(φ_i + ψ/2) (+ the rounding of
        // s_i against sin²(φ_i/2)): the difference keeps its relative precision, where
        // sin²(φ/2) − s_i would lose ~10⁻¹⁶/w of the Gaussian's relative accuracy.
        let phi_i = phi_of(si);
        let offset = {
            let r = libm::sin(0.5 * phi_i);
            r * r - si
        };
        let (a, b) = (
            phi_of(si - WINDOW * w) - phi_i,
            phi_of(si + WINDOW * w) - phi_i,
        );
        // March panels from a to b; a panel spans at most one standard deviation of the
        // Gaussian in φ (2w / sin φ, wider near the ends where du/dφ = ½ sin φ is small).
        let mut lo = a;
        while lo < b {
            let probe = (phi_i + lo + h_max).min(PI - 1e-300);
            let slope = libm::sin(phi_i + lo).max(libm::sin(probe)).max(1e-300);
            let h = h_cos.min(h_max.max(2.0 * w / slope)).min(b - lo);
            for (&x, &wq) in gx.iter().zip(&gw) {
                let psi = lo + 0.5 * h * (x + 1.0);
                let phi = phi_i + psi;
                let d = offset + libm::sin(0.5 * psi) * libm::sin(phi_i + 0.5 * psi);
                let u = si + d;
                let weight = 0.5 * h * wq * gaussian(d, w) * 0.5 * libm::sin(phi);
                if weight == 0.0 {
                    continue;
                }
                // T_k(2u − 1) by the three-term recurrence (stable on [−1, 1]).
                let xk = 2.0 * u - 1.0;
                t[0] = 1.0;
                if kmax >= 1 {
                    t[1] = xk;
                }
                for k in 2..=kmax {
                    t[k] = 2.0 * xk * t[k - 1] - t[k - 2];
                }
                for (k, &tk) in t.iter().enumerate() {
                    mu[(i, k)] += weight * tk;
                }
            }
            lo += h;
        }
        if mirrored {
            for k in (1..=kmax).step_by(2) {
                mu[(i, k)] = -mu[(i, k)];
            }
        }
        err = err.max((mu[(i, 0)] - exact_mass(si, w)).abs());
    }
    (mu, err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrow_kernels_integrate_constants_and_polynomials() {
        // W far below the node spacing: Clenshaw–Curtis is useless, the product rule is not.
        let g = Grid::new(64);
        assert!(cc_error(&g, 1e-3) > 1e-2);
        let (k, err) = kernel_matrix(&g, 1e-3);
        assert!(err < 1e-14, "{err}");
        // K applied to f(s) = s² against the closed form of ∫ g(s − u) u² du.
        let f: Vec<f64> = g.nodes().iter().map(|s| s * s).collect();
        let kf = crate::spectral::mat_vec(&k, &f);
        let w: f64 = 1e-3;
        for (i, &s) in g.nodes().iter().enumerate() {
            let r = std::f64::consts::SQRT_2 * w;
            let (za, zb) = ((0.0 - s) / r, (1.0 - s) / r);
            let phi = |z: f64| libm::exp(-z * z) / PI.sqrt();
            // ∫ (s + r z)² e^{−z²}/√π dz over [za, zb]
            let m0 = 0.5 * (libm::erf(zb) - libm::erf(za));
            let m1 = 0.5 * (phi(za) - phi(zb));
            let m2 = 0.5 * m0 + 0.5 * (za * phi(za) - zb * phi(zb));
            let exact = s * s * m0 + 2.0 * s * r * m1 + r * r * m2;
            assert!((kf[i] - exact).abs() < 1e-13, "s={s}: {} vs {exact}", kf[i]);
        }
    }

    #[test]
    fn product_rule_agrees_with_clenshaw_curtis_where_both_are_accurate() {
        // Entries differ (CC aliases the degree > N part of g·ℓ_j); on a smooth f they agree.
        let g = Grid::new(96);
        let (mu, _) = moments(&g, 0.15, g.degree());
        let product = mu * grid_coefficients(&g);
        let (s, cc) = (g.nodes(), g.weights());
        let n = g.len();
        let clenshaw = Mat::from_fn(n, n, |i, j| cc[j] * gaussian(s[i] - s[j], 0.15));
        let f: Vec<f64> = s.iter().map(|&x| libm::sin(3.0 * x) + x * x).collect();
        let (a, b) = (
            crate::spectral::mat_vec(&product, &f),
            crate::spectral::mat_vec(&clenshaw, &f),
        );
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-13, "{x} vs {y}");
        }
    }
}
