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
    Some(summarize(&eig, radius))
}

/// The eigenvalues (re, im) of the constrained linearisation — the interior operator
/// with the boundary values eliminated — sorted by decreasing real part.
pub fn spectrum_of(j: &Mat<f64>) -> Option<Vec<(f64, f64)>> {
    let s = constrained(j)?;
    let eig = s.eigenvalues().ok()?;
    let mut out: Vec<(f64, f64)> = eig.iter().map(|z| (z.re, z.im)).collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)));
    Some(out)
}

/// The count and the leading real part of a spectrum, with the count's tolerance
/// (64 ε times the spectral radius) — shared by the full and the tracked classification.
pub(crate) fn summarize(eig: &[(f64, f64)], radius: f64) -> Stability {
    let tol = count_tol(radius);
    Stability {
        unstable: eig.iter().filter(|z| z.0 > tol).count(),
        leading: eig.iter().map(|z| z.0).fold(f64::NEG_INFINITY, f64::max),
    }
}

/// Real parts above 64 ε times the spectral radius count as unstable.
pub(crate) fn count_tol(radius: f64) -> f64 {
    64.0 * f64::EPSILON * radius
}

/// The interior operator S = J_II − J_IB J_BB⁻¹ J_BI ((n−2)×(n−2)) of a Jacobian whose
/// first and last rows are the boundary conditions; `None` when J_BB is singular, a
/// value is not finite, or the system is too small.
pub(crate) fn constrained(j: &Mat<f64>) -> Option<Mat<f64>> {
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
    // column c of S: J_I,c − J_I,0 X_0c − J_I,N X_1c, where X = J_BB⁻¹ J_BI are the
    // boundary values driven by interior value c
    let col = |c: usize| &j.col_as_slice(c)[1..n - 1];
    let (first, last) = (col(b[0]), col(b[1]));
    let mut s = Mat::<f64>::zeros(m, m);
    // v · 0 is NaN exactly when v is not finite: one product per entry checks them all
    let mut check = 0.0;
    for c in 0..m {
        let x0 = inv[0][0] * j[(b[0], c + 1)] + inv[0][1] * j[(b[1], c + 1)];
        let x1 = inv[1][0] * j[(b[0], c + 1)] + inv[1][1] * j[(b[1], c + 1)];
        let out = s.col_as_slice_mut(c);
        for (((o, &v), &f), &l) in out.iter_mut().zip(col(c + 1)).zip(first).zip(last) {
            *o = v - f * x0 - l * x1;
        }
        check += out.iter().map(|v| v * 0.0).sum::<f64>();
    }
    (check == 0.0).then_some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interior_operator_is_the_schur_complement_and_refuses_non_finite_entries() {
        let n = 6;
        let j = Mat::from_fn(n, n, |r, c| {
            1.0 / (1.0 + r as f64 + 2.0 * c as f64) + if r == c { 3.0 } else { 0.0 }
        });
        let s = constrained(&j).unwrap();
        // J_II − J_IB J_BB⁻¹ J_BI written out with the 2 × 2 inverse
        let b = [0, n - 1];
        let det = j[(b[0], b[0])] * j[(b[1], b[1])] - j[(b[0], b[1])] * j[(b[1], b[0])];
        let inv = [
            [j[(b[1], b[1])] / det, -j[(b[0], b[1])] / det],
            [-j[(b[1], b[0])] / det, j[(b[0], b[0])] / det],
        ];
        for r in 1..n - 1 {
            for c in 1..n - 1 {
                let mut v = j[(r, c)];
                for (p, &bp) in b.iter().enumerate() {
                    for (q, &bq) in b.iter().enumerate() {
                        v -= j[(r, bp)] * inv[p][q] * j[(bq, c)];
                    }
                }
                assert!((s[(r - 1, c - 1)] - v).abs() < 1e-14, "({r}, {c})");
            }
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut k = j.clone();
            k[(2, 3)] = bad;
            assert!(constrained(&k).is_none(), "{bad} accepted");
        }
    }
}
