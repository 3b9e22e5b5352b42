//! One Chebyshev grid of N + 1 Lobatto nodes on s ∈ [0, 1], ordered from the clamp (s = 0)
//! to the tip (s = 1), with its differentiation matrices and Clenshaw–Curtis weights.

use super::chebyshev::{coefficient_matrix, cumulative_matrix};
use super::dct::CoefficientTransform;
use faer::Mat;
use std::f64::consts::PI;

/// Nodes s_j = sin²(πj / 2N), j = 0..=N, and the operators that live on them.
#[derive(Debug, Clone)]
pub struct Grid {
    n: usize,
    s: Vec<f64>,
    cc: Vec<f64>,
    d1: Mat<f64>,
    d2: Mat<f64>,
    coef: CoefficientTransform,
    cumint: Mat<f64>,
    /// Row 0 of D and row N of the cumulative integral, contiguous (κ(0) and the tip).
    d1_first: Vec<f64>,
    cumint_last: Vec<f64>,
}

impl Grid {
    /// Builds the grid of degree `n` (n + 1 nodes). `n` must be at least 2.
    pub fn new(n: usize) -> Self {
        assert!(n >= 2, "a Chebyshev grid needs degree ≥ 2");
        let nf = n as f64;
        let s: Vec<f64> = (0..=n)
            .map(|j| {
                let h = libm::sin(PI * j as f64 / (2.0 * nf));
                h * h
            })
            .collect();
        let bary: Vec<f64> = (0..=n)
            .map(|j| {
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                if j == 0 || j == n { 0.5 * sign } else { sign }
            })
            .collect();
        let d1 = differentiation_matrix(n, &bary);
        let d2 = &d1 * &d1;
        let cc = clenshaw_curtis_weights(n);
        let cumint = cumulative_matrix(n, &coefficient_matrix(n));
        let coef = CoefficientTransform::new(n);
        let d1_first = (0..=n).map(|j| d1[(0, j)]).collect();
        let cumint_last = (0..=n).map(|j| cumint[(n, j)]).collect();
        Self {
            d1_first,
            cumint_last,
            n,
            s,
            cc,
            d1,
            d2,
            coef,
            cumint,
        }
    }

    /// C with a = C f: nodal values to Chebyshev coefficients of T_k(2s − 1), built on
    /// each call (`coefficients` applies it by FFT without forming it).
    pub fn coefficient_matrix(&self) -> Mat<f64> {
        coefficient_matrix(self.n)
    }

    /// Polynomial degree N (the grid has N + 1 nodes).
    pub fn degree(&self) -> usize {
        self.n
    }

    /// Number of nodes, N + 1.
    pub fn len(&self) -> usize {
        self.n + 1
    }

    /// A grid is never empty; provided for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The nodes, s_0 = 0 (clamp) … s_N = 1 (tip).
    pub fn nodes(&self) -> &[f64] {
        &self.s
    }

    /// Clenshaw–Curtis weights on [0, 1] (they sum to 1).
    pub fn weights(&self) -> &[f64] {
        &self.cc
    }

    /// First-derivative matrix d/ds.
    pub fn d1(&self) -> &Mat<f64> {
        &self.d1
    }

    /// Second-derivative matrix d²/ds² (= D·D).
    pub fn d2(&self) -> &Mat<f64> {
        &self.d2
    }

    /// Row 0 of D: f′(0) = Σ_j D_0j f_j.
    pub fn d1_first_row(&self) -> &[f64] {
        &self.d1_first
    }

    /// Row N of the cumulative-integral matrix: ∫₀¹ f ds as `cumulative` gives it at the tip.
    pub fn cumulative_last_row(&self) -> &[f64] {
        &self.cumint_last
    }

    /// ∫₀¹ f ds by Clenshaw–Curtis.
    pub fn integrate(&self, f: &[f64]) -> f64 {
        self.cc.iter().zip(f).map(|(w, v)| w * v).sum()
    }

    /// Chebyshev coefficients a_0..a_N of the interpolant through nodal values.
    pub fn coefficients(&self, f: &[f64]) -> Vec<f64> {
        self.coef.apply(f)
    }

    /// Nodal values of ∫₀ˢ f ds' (exact for the interpolant of f).
    pub fn cumulative(&self, f: &[f64]) -> Vec<f64> {
        mat_vec(&self.cumint, f)
    }

    /// The matrix of `cumulative`: (Q f)_j = ∫₀^{s_j} f ds.
    pub fn cumulative_matrix(&self) -> &Mat<f64> {
        &self.cumint
    }

    /// Applies D to nodal values.
    pub fn derivative(&self, f: &[f64]) -> Vec<f64> {
        mat_vec(&self.d1, f)
    }

    /// D·f by the Chebyshev transform, into `out`: O(N log N), equal to `derivative` up
    /// to rounding (for many columns at once, where the matrix product is cubic).
    pub fn derivative_into(&self, f: &[f64], out: &mut [f64]) {
        self.coef.derivative_into(f, out)
    }

    /// Barycentric interpolation of nodal values `f` at an arbitrary point `t` ∈ [0, 1].
    pub fn interpolate(&self, f: &[f64], t: f64) -> f64 {
        lobatto_interpolate(&self.s, f, t)
    }
}

/// Barycentric interpolation through values on Chebyshev–Lobatto nodes (any N), whose
/// weights are (−1)^j, halved at both ends.
pub fn lobatto_interpolate(nodes: &[f64], f: &[f64], t: f64) -> f64 {
    let n = nodes.len() - 1;
    let mut num = 0.0;
    let mut den = 0.0;
    for (j, (&sj, &fj)) in nodes.iter().zip(f).enumerate() {
        let d = t - sj;
        if d == 0.0 {
            return fj;
        }
        let c = lobatto_weight(j, n) / d;
        num += c * fj;
        den += c;
    }
    num / den
}

/// The barycentric weight of node j of N + 1 Lobatto nodes: (−1)^j, halved at both ends.
pub(crate) fn lobatto_weight(j: usize, n: usize) -> f64 {
    let w = if j.is_multiple_of(2) { 1.0 } else { -1.0 };
    if j == 0 || j == n { 0.5 * w } else { w }
}

/// y = M x for a dense matrix and a slice (`kernels::mat_vec_into`, sequential).
pub(crate) fn mat_vec(m: &Mat<f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; m.nrows()];
    super::kernels::mat_vec_into(m, x, &mut y);
    y
}

/// Differentiation matrix on the nodes s_j = sin²(πj/2N) from the barycentric formula,
/// with node differences computed by a product of sines (no cancellation) and the
/// diagonal from the negative-sum trick, so D·1 = 0 to rounding.
fn differentiation_matrix(n: usize, bary: &[f64]) -> Mat<f64> {
    let nf = n as f64;
    let mut d = Mat::<f64>::zeros(n + 1, n + 1);
    for i in 0..=n {
        let mut diag = 0.0;
        for j in 0..=n {
            if i == j {
                continue;
            }
            // s_i − s_j = −sin(π(i+j)/2N) · sin(π(j−i)/2N)
            let a = PI * (i + j) as f64 / (2.0 * nf);
            let b = PI * (j as f64 - i as f64) / (2.0 * nf);
            let diff = -libm::sin(a) * libm::sin(b);
            let v = bary[j] / bary[i] / diff;
            d[(i, j)] = v;
            diag -= v;
        }
        d[(i, i)] = diag;
    }
    d
}

/// Clenshaw–Curtis weights for the Lobatto nodes, mapped to [0, 1].
pub(crate) fn clenshaw_curtis_weights(n: usize) -> Vec<f64> {
    let nf = n as f64;
    let mut w = vec![0.0; n + 1];
    if n.is_multiple_of(2) {
        w[0] = 1.0 / (nf * nf - 1.0);
        w[n] = w[0];
    } else {
        w[0] = 1.0 / (nf * nf);
        w[n] = w[0];
    }
    // cos(2kθ_j) with θ_j = πj/n is cos(2π·(kj mod n)/n): a table of n values, exact to
    // rounding, replaces n²/2 calls of cos. The weights are symmetric, w_j = w_{n−j}.
    let table: Vec<f64> = (0..n)
        .map(|t| libm::cos(2.0 * PI * t as f64 / nf))
        .collect();
    let half = n / 2;
    let even = n.is_multiple_of(2);
    for j in 1..=half.min(n - 1) {
        let mut v = 1.0;
        let mut idx = 0usize;
        let last = if even { half - 1 } else { half };
        for k in 1..=last {
            idx += j;
            if idx >= n {
                idx -= n;
            }
            v -= 2.0 * table[idx] / (4.0 * (k * k) as f64 - 1.0);
        }
        if even {
            let t = (half * j) % n;
            v -= table[t] / (4.0 * (half * half) as f64 - 1.0);
        }
        w[j] = 2.0 * v / nf;
        w[n - j] = w[j];
    }
    // Map from [−1, 1] (weights sum to 2) to [0, 1].
    w.iter_mut().for_each(|v| *v *= 0.5);
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_agree_with_the_direct_cosine_sums() {
        // the table/symmetry version against the textbook double sum with cos calls
        let direct = |n: usize| -> Vec<f64> {
            let nf = n as f64;
            let mut w = vec![0.0; n + 1];
            let ends = if n.is_multiple_of(2) {
                1.0 / (nf * nf - 1.0)
            } else {
                1.0 / (nf * nf)
            };
            w[0] = ends;
            w[n] = ends;
            for (j, wj) in w.iter_mut().enumerate().take(n).skip(1) {
                let th = PI * j as f64 / nf;
                let mut v = 1.0;
                if n.is_multiple_of(2) {
                    v -= (nf * th).cos() / (nf * nf - 1.0);
                    for k in 1..n / 2 {
                        v -= 2.0 * (2.0 * k as f64 * th).cos() / (4.0 * (k * k) as f64 - 1.0);
                    }
                } else {
                    for k in 1..=n / 2 {
                        v -= 2.0 * (2.0 * k as f64 * th).cos() / (4.0 * (k * k) as f64 - 1.0);
                    }
                }
                *wj = 2.0 * v / nf;
            }
            w.iter().map(|v| 0.5 * v).collect()
        };
        for n in [2, 3, 4, 7, 64, 99, 300, 1023, 1024] {
            let (a, b) = (clenshaw_curtis_weights(n), direct(n));
            let worst = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-15, "n = {n}: {worst:e}");
            assert!((a.iter().sum::<f64>() - 1.0).abs() < 1e-13, "n = {n}");
        }
    }

    #[test]
    fn weights_integrate_polynomials_exactly() {
        for n in [8, 9, 32, 33] {
            let g = Grid::new(n);
            for p in 0..n {
                let f: Vec<f64> = g.nodes().iter().map(|s| s.powi(p as i32)).collect();
                let exact = 1.0 / (p as f64 + 1.0);
                assert!((g.integrate(&f) - exact).abs() < 1e-14, "n={n} p={p}");
            }
        }
    }

    #[test]
    fn derivatives_of_a_smooth_function() {
        let g = Grid::new(40);
        let f: Vec<f64> = g.nodes().iter().map(|s| (3.0 * s).sin()).collect();
        let df = g.derivative(&f);
        let d2f = mat_vec(g.d2(), &f);
        for (k, &s) in g.nodes().iter().enumerate() {
            assert!((df[k] - 3.0 * (3.0 * s).cos()).abs() < 1e-11);
            assert!((d2f[k] + 9.0 * (3.0 * s).sin()).abs() < 1e-8);
        }
    }

    #[test]
    fn interpolation_reproduces_the_function() {
        let g = Grid::new(30);
        let f: Vec<f64> = g.nodes().iter().map(|s| (2.0 * s).exp()).collect();
        for t in [0.0, 0.013, 0.5, 0.77, 1.0] {
            assert!((g.interpolate(&f, t) - (2.0 * t).exp()).abs() < 1e-13);
        }
    }
}
