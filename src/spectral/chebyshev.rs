//! Chebyshev coefficients of nodal values on the Lobatto grid as matrices: the
//! values→coefficients transform, the cumulative integral ∫₀ˢ, and the resolution test.

use faer::Mat;
use std::f64::consts::PI;

/// T_k(x_j) for the ascending nodes x_j = −cos(πj/N), k = 0..kmax, from a cosine table.
fn chebyshev_values(n: usize, kmax: usize) -> Mat<f64> {
    let table: Vec<f64> = (0..2 * n)
        .map(|m| libm::cos(PI * m as f64 / n as f64))
        .collect();
    Mat::from_fn(n + 1, kmax + 1, |j, k| {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        sign * table[(j * k) % (2 * n)]
    })
}

/// C with a = C f: Chebyshev coefficients (k = 0..=N) of the interpolant through nodal values.
pub fn coefficient_matrix(n: usize) -> Mat<f64> {
    let t = chebyshev_values(n, n);
    let nf = n as f64;
    Mat::from_fn(n + 1, n + 1, |k, j| {
        let wj = if j == 0 || j == n { 0.5 } else { 1.0 };
        let scale = if k == 0 || k == n { 1.0 / nf } else { 2.0 / nf };
        scale * wj * t[(j, k)]
    })
}

/// Q with (Q f)_j = ∫₀^{s_j} f ds for the interpolant of f, built from C by integrating
/// the series term by term (the result has degree N + 1).
pub fn cumulative_matrix(n: usize, coef: &Mat<f64>) -> Mat<f64> {
    // b = B a: ∫T_0 = T_1, ∫T_1 = (T_2 + T_0)/4, ∫T_k = T_{k+1}/(2(k+1)) − T_{k−1}/(2(k−1)),
    // halved for ds = dx/2.
    let mut b = Mat::<f64>::zeros(n + 2, n + 1);
    for k in 0..=n {
        for j in 0..=n {
            let ak = 0.5 * coef[(k, j)];
            match k {
                0 => b[(1, j)] += ak,
                1 => {
                    b[(2, j)] += ak / 4.0;
                    b[(0, j)] += ak / 4.0;
                }
                _ => {
                    b[(k + 1, j)] += ak / (2.0 * (k + 1) as f64);
                    b[(k - 1, j)] -= ak / (2.0 * (k - 1) as f64);
                }
            }
        }
    }
    // F(0) = 0: subtract Σ b_k T_k(−1) = Σ (−1)^k b_k from b_0.
    for j in 0..=n {
        let at_zero: f64 = (0..n + 2)
            .map(|k| if k % 2 == 0 { b[(k, j)] } else { -b[(k, j)] })
            .sum();
        b[(0, j)] -= at_zero;
    }
    chebyshev_values(n, n + 1) * b
}

/// Evaluates Σ a_k T_k(2t − 1) by Clenshaw's recurrence.
pub fn evaluate_series(a: &[f64], t: f64) -> f64 {
    let x = 2.0 * t - 1.0;
    let (mut b1, mut b2) = (0.0, 0.0);
    for &ak in a.iter().skip(1).rev() {
        let b0 = ak + 2.0 * x * b1 - b2;
        b2 = b1;
        b1 = b0;
    }
    a.first().copied().unwrap_or(0.0) + x * b1 - b2
}

/// Resolution estimate from coefficients: the largest of the last tenth (at least 3) of
/// them relative to the largest one; zero for the zero function.
pub fn tail_size(a: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let tail_len = (a.len() / 10).max(3).min(a.len());
    let tail = a[a.len() - tail_len..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if scale > 0.0 { tail / scale } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use crate::spectral::Grid;

    use super::*;

    #[test]
    fn coefficients_round_trip() {
        let g = Grid::new(20);
        let f: Vec<f64> = g.nodes().iter().map(|s| (1.0 + s).ln()).collect();
        let a = g.coefficients(&f);
        for (k, &s) in g.nodes().iter().enumerate() {
            assert!((evaluate_series(&a, s) - f[k]).abs() < 1e-14);
        }
        // a polynomial of degree 3 has exactly four nonzero coefficients: T_3(2s − 1)
        let t3: Vec<f64> = g
            .nodes()
            .iter()
            .map(|s| {
                let x = 2.0 * s - 1.0;
                4.0 * x * x * x - 3.0 * x
            })
            .collect();
        let a3 = g.coefficients(&t3);
        assert!((a3[3] - 1.0).abs() < 1e-14);
        assert!(
            a3.iter()
                .enumerate()
                .all(|(k, v)| k == 3 || v.abs() < 1e-14)
        );
    }

    #[test]
    fn cumulative_integral_of_cosine() {
        let g = Grid::new(32);
        let f: Vec<f64> = g.nodes().iter().map(|s| (2.0 * s).cos()).collect();
        let big_f = g.cumulative(&f);
        for (k, &s) in g.nodes().iter().enumerate() {
            assert!((big_f[k] - (2.0 * s).sin() / 2.0).abs() < 1e-14, "{k}");
        }
    }

    #[test]
    fn tail_detects_resolution() {
        let g = Grid::new(32);
        let f: Vec<f64> = g.nodes().iter().map(|s| (3.0 * s).sin()).collect();
        assert!(tail_size(&g.coefficients(&f)) < 1e-14);
        let rough: Vec<f64> = g.nodes().iter().map(|s| (s - 0.5).abs()).collect();
        assert!(tail_size(&g.coefficients(&rough)) > 1e-4);
    }
}
