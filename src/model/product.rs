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

use super::kernel::{
    exact_mass, gaussian, gaussian_convolution, gaussian_convolution_dw, gaussian_dw,
    kernel_quadrature_error,
};
use crate::spectral::Grid;
use faer::Mat;
use std::f64::consts::PI;

/// Half-width of the integration window in units of w: exp(−8.6²/2) ≈ 9 × 10⁻¹⁷.
const WINDOW: f64 = 8.6;
/// Clenshaw–Curtis is kept when its error on constants is below this.
const CC_ACCEPT: f64 = 1e-14;

/// True when Clenshaw–Curtis is accurate for width `w > 0` on this grid.
fn clenshaw_curtis_suffices(grid: &Grid, w: f64) -> Option<f64> {
    let err = kernel_quadrature_error(grid, w);
    (err <= CC_ACCEPT).then_some(err)
}

/// The kernel K_w (w > 0) on the grid and its worst error on constants: Clenshaw–Curtis
/// when it is accurate, product integration otherwise.
pub fn kernel_matrix(grid: &Grid, w: f64) -> (Mat<f64>, f64) {
    assert!(w > 0.0, "a kernel of width 0 is the identity");
    if let Some(err) = clenshaw_curtis_suffices(grid, w) {
        return (gaussian_convolution(grid, w), err);
    }
    let (mu, err) = moments(grid, w, grid.degree(), gaussian);
    (mu * grid.coefficient_matrix(), err)
}

/// ∂K_w/∂w of the matrix `kernel_matrix` builds (the same rule, differentiated exactly).
pub fn kernel_matrix_dw(grid: &Grid, w: f64) -> Mat<f64> {
    if clenshaw_curtis_suffices(grid, w).is_some() {
        return gaussian_convolution_dw(grid, w);
    }
    moments(grid, w, grid.degree(), gaussian_dw).0 * grid.coefficient_matrix()
}

/// Refinements of the grid [`convolve`] tries, and the finest degree it accepts.
const MULTIPLIERS: [usize; 14] = [1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128];
const MAX_FINE: usize = 1 << 14;

/// K_w applied to a few vectors without forming the matrix, by Clenshaw–Curtis on a
/// finer Chebyshev grid of degree M = m·N (m = 1, 2, 3, …: its nodes contain this grid's,
/// so the outputs are fine nodes). The vectors' interpolants are evaluated at the fine
/// nodes the Gaussian windows |s_i − t| ≤ 8.6 w reach, and the node differences come
/// from a product of sines, exact to relative rounding. The first m whose error on
/// constants is below 10⁻¹⁴ is kept, so this is the same quadrature as
/// [`kernel_matrix`] up to that error; where no M ≤ 2¹⁴ reaches it, [`kernel_matrix`]
/// itself is used. Returns the images and the worst error on constants. Width 0: copies.
pub fn convolve(grid: &Grid, w: f64, fs: &[&[f64]]) -> (Vec<Vec<f64>>, f64) {
    if w == 0.0 {
        return (fs.iter().map(|f| f.to_vec()).collect(), 0.0);
    }
    let n = grid.degree();
    for m in MULTIPLIERS {
        // Below ≈ 2 fine intervals per w in the middle Clenshaw–Curtis cannot pass.
        if (m * n) as f64 * w < 1.5 && m != 1 {
            continue;
        }
        if m * n > MAX_FINE {
            break;
        }
        if let Some(done) = fine_clenshaw_curtis(grid, m, w, fs) {
            return done;
        }
    }
    let (k, err) = kernel_matrix(grid, w);
    (
        fs.iter().map(|f| crate::spectral::mat_vec(&k, f)).collect(),
        err,
    )
}

/// Clenshaw–Curtis weights of degree `m` (on [0, 1]), cached: the fine grids recur.
fn fine_weights(m: usize) -> std::sync::Arc<Vec<f64>> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<usize, Arc<Vec<f64>>>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Mutex::default);
    if let Some(w) = cache.lock().unwrap_or_else(|e| e.into_inner()).get(&m) {
        return w.clone();
    }
    let w = Arc::new(crate::spectral::clenshaw_curtis_weights(m));
    let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
    if c.len() > 64 {
        c.clear();
    }
    c.insert(m, w.clone());
    w
}

/// One try of [`convolve`] at multiplier `m`; None when its error on constants fails.
fn fine_clenshaw_curtis(
    grid: &Grid,
    m: usize,
    w: f64,
    fs: &[&[f64]],
) -> Option<(Vec<Vec<f64>>, f64)> {
    let n = grid.degree();
    let big = m * n;
    let cc = if m == 1 {
        std::sync::Arc::new(grid.weights().to_vec())
    } else {
        fine_weights(big)
    };
    let half = PI / (2 * big) as f64;
    let phi_of = |u: f64| 2.0 * libm::asin(u.clamp(0.0, 1.0).sqrt());
    let mut memo = vec![vec![f64::NAN; big + 1]; fs.len()];
    let mut out = vec![vec![0.0; n + 1]; fs.len()];
    let mut err = 0.0f64;
    for (i, &si) in grid.nodes().iter().enumerate() {
        let centre = m * i;
        // fine indices J whose node t_J = sin²(πJ/2M) may lie in the window
        let index = |u: f64| phi_of(u) / (2.0 * half);
        let lo = (index(si - WINDOW * w).floor() as usize).saturating_sub(1);
        let hi = ((index(si + WINDOW * w).ceil() as usize) + 1).min(big);
        let mut mass = 0.0;
        for j in lo..=hi {
            // s_i − t_j = sin²a − sin²b = sin(a − b) sin(a + b)
            let d = libm::sin(half * (centre as f64 - j as f64))
                * libm::sin(half * (centre + j) as f64);
            let g = gaussian(d, w);
            if g == 0.0 {
                continue;
            }
            let k = cc[j] * g;
            mass += k;
            for ((o, memo), f) in out.iter_mut().zip(memo.iter_mut()).zip(fs) {
                if memo[j].is_nan() {
                    memo[j] = if j % m == 0 {
                        f[j / m]
                    } else {
                        let t = libm::sin(half * j as f64);
                        crate::spectral::lobatto_interpolate(grid.nodes(), f, t * t)
                    };
                }
                o[i] += k * memo[j];
            }
        }
        // the exact mass from the node's angle: 1 − s_i = cos²(πi/2N) keeps its relative
        // precision near the tip, as the sine-product differences do
        let a = half * centre as f64;
        let (lo_end, hi_end) = (libm::sin(a).powi(2), libm::cos(a).powi(2));
        let r = std::f64::consts::SQRT_2 * w;
        let exact = 0.5 * (libm::erf(hi_end / r) + libm::erf(lo_end / r));
        err = err.max((mass - exact).abs());
        if err > CC_ACCEPT {
            return None;
        }
    }
    Some((out, err))
}

/// The error `kernel_matrix` would report, without building the matrix.
pub fn kernel_error(grid: &Grid, w: f64) -> f64 {
    if w == 0.0 {
        return 0.0;
    }
    clenshaw_curtis_suffices(grid, w).unwrap_or_else(|| moments(grid, w, 0, gaussian).1)
}

/// μ_k(s_i) = ∫ f(s_i − u, w) T_k(2u − 1) du, k = 0..=kmax, as an (N+1) × (kmax+1)
/// matrix, for f the Gaussian (or its width derivative, which has the same support and
/// smoothness), and the worst error of μ_0 against the exact mass (meaningful for the
/// Gaussian only).
fn moments(grid: &Grid, w: f64, kmax: usize, f: fn(f64, f64) -> f64) -> (Mat<f64>, f64) {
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
                let weight = 0.5 * h * wq * f(d, w) * 0.5 * libm::sin(phi);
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
        assert!(kernel_quadrature_error(&g, 1e-3) > 1e-2);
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
    fn fine_grid_convolution_agrees_with_the_product_rule() {
        // W below the node spacing: the matrix comes from product integration, the
        // convolution from Clenshaw–Curtis on a finer grid: two independent quadratures.
        for (n, w) in [(32, 0.01), (64, 0.004), (48, 0.03), (33, 0.012)] {
            let g = Grid::new(n);
            assert!(kernel_quadrature_error(&g, w) > 1e-10, "N = {n}, W = {w}");
            let f: Vec<f64> = g
                .nodes()
                .iter()
                .map(|&s| libm::exp(s) * libm::cos(3.0 * s))
                .collect();
            let ones = vec![1.0; g.len()];
            let m = MULTIPLIERS
                .into_iter()
                .filter(|&m| m > 1 && (m * n) as f64 * w >= 1.5)
                .find(|&m| fine_clenshaw_curtis(&g, m, w, &[&f]).is_some())
                .unwrap();
            let (fine, err) = fine_clenshaw_curtis(&g, m, w, &[&f, &ones]).unwrap();
            assert!(err <= CC_ACCEPT);
            let (k, _) = kernel_matrix(&g, w);
            let kf = crate::spectral::mat_vec(&k, &f);
            for i in 0..g.len() {
                assert!(
                    (fine[0][i] - kf[i]).abs() < 1e-13,
                    "N = {n}, W = {w}, i = {i}"
                );
                assert!((fine[1][i] - exact_mass(g.nodes()[i], w)).abs() < 1e-14);
            }
            // and `convolve` takes this path (no silent fallback to the matrix)
            assert_eq!(convolve(&g, w, &[&f]).0[0], fine[0]);
        }
    }

    #[test]
    fn product_rule_agrees_with_clenshaw_curtis_where_both_are_accurate() {
        // Entries differ (CC aliases the degree > N part of g·ℓ_j); on a smooth f they agree.
        let g = Grid::new(96);
        let (mu, _) = moments(&g, 0.15, g.degree(), gaussian);
        let product = mu * g.coefficient_matrix();
        let clenshaw = gaussian_convolution(&g, 0.15);
        let s = g.nodes();
        let f: Vec<f64> = s.iter().map(|&x| libm::sin(3.0 * x) + x * x).collect();
        let (a, b) = (
            crate::spectral::mat_vec(&product, &f),
            crate::spectral::mat_vec(&clenshaw, &f),
        );
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-13, "{x} vs {y}");
        }
    }

    #[test]
    fn the_width_derivative_of_the_product_rule_is_exact() {
        // Narrow width: product rule. Richardson-extrapolated central differences of K f.
        let g = Grid::new(64);
        let w = 2e-3;
        assert!(clenshaw_curtis_suffices(&g, w).is_none());
        let f: Vec<f64> = g.nodes().iter().map(|&x| libm::cos(2.0 * x) + x).collect();
        let kf = |v: f64| crate::spectral::mat_vec(&kernel_matrix(&g, v).0, &f);
        let diff = |h: f64| -> Vec<f64> {
            kf(w + h)
                .iter()
                .zip(kf(w - h))
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect()
        };
        let (d1, d2) = (diff(2e-5), diff(1e-5));
        let exact = crate::spectral::mat_vec(&kernel_matrix_dw(&g, w), &f);
        let scale = exact.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 1.0, "the ends feel the width: {scale}");
        for i in 0..exact.len() {
            let rich = (4.0 * d2[i] - d1[i]) / 3.0;
            assert!(
                (exact[i] - rich).abs() < 1e-6 * scale,
                "{i}: {} vs {rich}",
                exact[i]
            );
        }
    }
}
