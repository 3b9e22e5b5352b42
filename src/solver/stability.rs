//! Linear stability of an equilibrium under the overdamped dynamics ∂θ/∂t = R(θ), with
//! the boundary rows as constraints: the boundary values are eliminated (Schur
//! complement) and the eigenvalues of the reduced interior operator are counted.

use faer::Mat;
use serde::Serialize;

/// Spectrum summary of one equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stability {
    /// Eigenvalues with positive real part (0 = stable).
    pub unstable: usize,
    /// The largest real part of the spectrum (the leading growth rate).
    pub leading: f64,
}

/// Stability from the full Jacobian whose first and last rows are the boundary conditions.
/// Returns `None` when the eigen solver fails or the constraints are degenerate.
pub fn stability_of(j: &Mat<f64>) -> Option<Stability> {
    let eig = spectrum_of(j)?;
    let radius = eig.iter().map(|z| z.0.hypot(z.1)).fold(0.0, f64::max);
    let tol = 64.0 * f64::EPSILON * radius;
    let unstable = eig.iter().filter(|z| z.0 > tol).count();
    let leading = eig.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max);
    Some(Stability { unstable, leading })
}

/// The eigenvalues (re, im) of the constrained linearisation — the interior operator
/// with the boundary values eliminated — sorted by decreasing real part.
pub fn spectrum_of(j: &Mat<f64>) -> Option<Vec<(f64, f64)>> {
    let n = j.nrows();
    if n < 4 {
        return None;
    }
    let b = [0, n - 1];
    let m = n - 2;
    // J_BB (2×2) inverse
    let (a11, a12, a21, a22) = (
        j[(b[0], b[0])],
        j[(b[0], b[1])],
        j[(b[1], b[0])],
        j[(b[1], b[1])],
    );
    let det = a11 * a22 - a12 * a21;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = [[a22 / det, -a12 / det], [-a21 / det, a11 / det]];
    // X = J_BB⁻¹ J_BI (2×m): boundary values driven by the interior
    let x = Mat::from_fn(2, m, |r, c| {
        inv[r][0] * j[(b[0], c + 1)] + inv[r][1] * j[(b[1], c + 1)]
    });
    let s = Mat::from_fn(m, m, |r, c| {
        j[(r + 1, c + 1)] - j[(r + 1, b[0])] * x[(0, c)] - j[(r + 1, b[1])] * x[(1, c)]
    });
    let eig = s.eigenvalues().ok()?;
    let mut out: Vec<(f64, f64)> = eig.iter().map(|z| (z.re, z.im)).collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)));
    Some(out)
}
