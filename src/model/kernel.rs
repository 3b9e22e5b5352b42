//! The truncated Gaussian convolution (K_w f)(s) = ∫₀¹ g_w(s − s') f(s') ds' as a matrix
//! on the grid, with Clenshaw–Curtis weights, and a check of how well it is resolved.

use crate::spectral::Grid;
use faer::Mat;
use std::f64::consts::PI;

/// Full-line-normalised Gaussian of width w.
pub(crate) fn gaussian(d: f64, w: f64) -> f64 {
    libm::exp(-(d * d) / (2.0 * w * w)) / ((2.0 * PI).sqrt() * w)
}

/// Matrix K with (K f)_i = Σ_j w_j g_w(s_i − s_j) f_j. Width 0 gives the identity.
pub fn gaussian_convolution(grid: &Grid, w: f64) -> Mat<f64> {
    let n = grid.len();
    if w == 0.0 {
        return Mat::identity(n, n);
    }
    let s = grid.nodes();
    let cc = grid.weights();
    Mat::from_fn(n, n, |i, j| cc[j] * gaussian(s[i] - s[j], w))
}

/// ∂K/∂w: the entrywise derivative of [`gaussian_convolution`] with respect to the width,
/// ∂/∂w [w_j g_w(s_i − s_j)] = w_j g_w(d) (d²/w³ − 1/w), d = s_i − s_j. Only defined for
/// w > 0: at w = 0 the truncated kernel jumps from the identity (panics there).
pub fn gaussian_convolution_dw(grid: &Grid, w: f64) -> Mat<f64> {
    assert!(
        w > 0.0,
        "the width derivative of the kernel needs w > 0, got {w}"
    );
    let n = grid.len();
    let s = grid.nodes();
    let cc = grid.weights();
    Mat::from_fn(n, n, |i, j| cc[j] * gaussian_dw(s[i] - s[j], w))
}

/// ∂g_w(d)/∂w = g_w(d) (d²/w³ − 1/w).
pub(crate) fn gaussian_dw(d: f64, w: f64) -> f64 {
    gaussian(d, w) * (d * d / (w * w * w) - 1.0 / w)
}

/// Exact ∫₀¹ g_w(s − u) du: the kernel applied to the constant 1.
pub(crate) fn exact_mass(s: f64, w: f64) -> f64 {
    let r = std::f64::consts::SQRT_2 * w;
    0.5 * (libm::erf((1.0 - s) / r) + libm::erf(s / r))
}

/// Largest error of the quadrature on the constant function: Σ_j w_j g(s_i − s_j) against
/// the exact ½[erf((1 − s_i)/(√2 w)) + erf(s_i/(√2 w))]. Zero for w = 0.
pub fn kernel_quadrature_error(grid: &Grid, w: f64) -> f64 {
    if w == 0.0 {
        return 0.0;
    }
    let s = grid.nodes();
    let cc = grid.weights();
    s.iter()
        .map(|&si| {
            let quad: f64 = s
                .iter()
                .zip(cc)
                .map(|(&sj, &wj)| wj * gaussian(si - sj, w))
                .sum();
            (quad - exact_mass(si, w)).abs()
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolved_kernel_integrates_constants() {
        assert!(kernel_quadrature_error(&Grid::new(64), 0.2) < 1e-14);
        assert!(kernel_quadrature_error(&Grid::new(32), 0.01) > 1e-3);
        assert!(kernel_quadrature_error(&Grid::new(400), 0.01) < 1e-13);
    }

    #[test]
    fn width_derivative_matches_richardson_extrapolated_differences() {
        // Central differences at h and h/2 combined by Richardson (error O(h⁴)); compared
        // entrywise with the exact ∂K/∂w, relative to the largest entry.
        let g = Grid::new(48);
        for w in [0.05, 0.1, 0.3, 1.0] {
            let exact = gaussian_convolution_dw(&g, w);
            let central =
                |h: f64| gaussian_convolution(&g, w + h) - gaussian_convolution(&g, w - h);
            let h = 1e-3 * w;
            let (d1, d2) = (central(h), central(h / 2.0));
            let scale = (0..g.len())
                .flat_map(|i| (0..g.len()).map(move |j| (i, j)))
                .map(|(i, j)| exact[(i, j)].abs())
                .fold(0.0, f64::max);
            let mut worst = 0.0f64;
            for i in 0..g.len() {
                for j in 0..g.len() {
                    let fd1 = d1[(i, j)] / (2.0 * h);
                    let fd2 = d2[(i, j)] / h;
                    let rich = (4.0 * fd2 - fd1) / 3.0;
                    worst = worst.max((rich - exact[(i, j)]).abs());
                }
            }
            eprintln!("w = {w}: worst {worst:.1e} of max |∂K/∂w| = {scale:.3e}");
            assert!(worst < 1e-8 * scale, "w = {w}: {worst:e} of {scale:e}");
            // the entries are not all tiny: the check has something to compare
            assert!(scale > 1e-3, "w = {w}: {scale}");
        }
    }

    #[test]
    fn convolution_of_a_linear_function_in_the_interior() {
        // Far from the ends the truncation is invisible: K s = s.
        let g = Grid::new(128);
        let k = gaussian_convolution(&g, 0.05);
        let f: Vec<f64> = g.nodes().to_vec();
        let kf = crate::spectral::mat_vec(&k, &f);
        for (i, &s) in g.nodes().iter().enumerate() {
            if (0.4..0.6).contains(&s) {
                assert!((kf[i] - s).abs() < 1e-12, "s={s}: {}", kf[i]);
            }
        }
    }
}
