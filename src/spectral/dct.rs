//! Chebyshev coefficients from nodal values by a real FFT of the even extension (a
//! DCT-I): O(N log N) and no (N + 1)² matrix to stream through the cache at every point.

use realfft::RealToComplex;
use realfft::num_complex::Complex;
use std::cell::RefCell;
use std::sync::Arc;

/// The values → coefficients transform of one Lobatto grid of degree N.
#[derive(Clone)]
pub struct CoefficientTransform {
    n: usize,
    fft: Arc<dyn RealToComplex<f64>>,
}

impl std::fmt::Debug for CoefficientTransform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CoefficientTransform(N = {})", self.n)
    }
}

impl CoefficientTransform {
    /// The transform for degree `n` ≥ 1 (a real FFT of length 2N).
    pub fn new(n: usize) -> Self {
        assert!(n >= 1, "a Chebyshev grid needs degree ≥ 1");
        let fft = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(2 * n);
        Self { n, fft }
    }

    /// a_0..a_N of Σ a_k T_k(2s − 1) through the values f_j at s_j = sin²(πj / 2N).
    ///
    /// With x_j = 2 s_j − 1 = −cos(πj/N), T_k(x_j) = (−1)^k cos(πjk/N), and the FFT of the
    /// even extension g = (f_0, …, f_N, f_{N−1}, …, f_1) is
    /// G_k = f_0 + (−1)^k f_N + 2 Σ_{0<j<N} f_j cos(πjk/N); so a_k = (−1)^k G_k / N, halved
    /// for k = 0 and k = N.
    pub fn apply(&self, f: &[f64]) -> Vec<f64> {
        let n = self.n;
        assert_eq!(f.len(), n + 1, "nodal values of the wrong length");
        let nf = n as f64;
        self.even_spectrum(
            f.iter().copied().chain(f[1..n].iter().rev().copied()),
            |spectrum| {
                spectrum
                    .iter()
                    .enumerate()
                    .map(|(k, z)| {
                        let scale = if k == 0 || k == n { 0.5 / nf } else { 1.0 / nf };
                        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                        sign * scale * z.re
                    })
                    .collect()
            },
        )
    }

    /// d/ds of the interpolant through `f` at the nodes, into `out`: the coefficients,
    /// their derivative by the recurrence b_{k−1} = b_{k+1} + 2k a_k (times 2 for
    /// x = 2s − 1), and the values of that series by the same FFT read backwards (a
    /// DCT-I is its own inverse up to scale). O(N log N) where D·f is (N + 1)²; the
    /// contact Jacobian differentiates N + 1 columns, a cubic product as a matrix.
    pub fn derivative_into(&self, f: &[f64], out: &mut [f64]) {
        let n = self.n;
        assert_eq!(out.len(), n + 1, "nodal values of the wrong length");
        let a = self.apply(f);
        // b_k of the x-derivative, b_N = 0
        let mut b = vec![0.0; n + 2];
        for k in (1..=n).rev() {
            b[k - 1] = b[k + 1] + 2.0 * k as f64 * a[k];
        }
        b[0] *= 0.5;
        // values Σ β_k cos(πjk/N), β_k = 2 (−1)^k b_k (the 2 of d/ds): the FFT of the even
        // extension gives H_j = β_0 + (−1)^j β_N + 2 Σ_{0<k<N} β_k cos(πjk/N), and
        // β_N = 0 (the derivative has degree N − 1), so the value is (H_j + β_0) / 2
        let beta = |k: usize| {
            if k.is_multiple_of(2) {
                2.0 * b[k]
            } else {
                -2.0 * b[k]
            }
        };
        let b0 = beta(0);
        self.even_spectrum((0..=n).chain((1..n).rev()).map(beta), |spectrum| {
            for (o, z) in out.iter_mut().zip(spectrum) {
                *o = 0.5 * (z.re + b0);
            }
        });
    }

    /// The real FFT of length 2N of `even` (a sequence's even extension, 2N values),
    /// its first N + 1 terms handed to `read`, in the thread's kept buffers.
    fn even_spectrum<R>(
        &self,
        even: impl Iterator<Item = f64>,
        read: impl FnOnce(&[Complex<f64>]) -> R,
    ) -> R {
        BUFFERS.with_borrow_mut(|b| {
            b.input.clear();
            b.input.extend(even);
            b.spectrum.resize(self.n + 1, Complex::new(0.0, 0.0));
            b.scratch
                .resize(self.fft.get_scratch_len(), Complex::new(0.0, 0.0));
            self.fft
                .process_with_scratch(&mut b.input, &mut b.spectrum, &mut b.scratch)
                .expect("buffers of the planned lengths");
            read(&b.spectrum)
        })
    }
}

/// The FFT's input, output and scratch, kept per thread between transforms (a solve asks
/// for two or three, and sweeps run on several threads at once).
#[derive(Default)]
struct Buffers {
    input: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

thread_local! {
    static BUFFERS: RefCell<Buffers> = RefCell::new(Buffers::default());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::chebyshev::coefficient_matrix;

    #[test]
    fn the_fft_gives_the_coefficient_matrix_product() {
        for n in [1, 2, 3, 8, 17, 64, 100, 128, 257, 1024] {
            let t = CoefficientTransform::new(n);
            let c = coefficient_matrix(n);
            let f: Vec<f64> = (0..=n)
                .map(|j| libm::sin(0.3 + 1.7 * j as f64) + 1e-3 * (j as f64).powi(2))
                .collect();
            let fast = t.apply(&f);
            let scale = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for k in 0..=n {
                let direct: f64 = (0..=n).map(|j| c[(k, j)] * f[j]).sum();
                assert!(
                    (fast[k] - direct).abs() <= 1e-14 * scale * (n as f64).sqrt().max(1.0),
                    "N = {n}, k = {k}: {} vs {direct}",
                    fast[k]
                );
            }
        }
    }

    #[test]
    fn the_transform_derivative_is_the_differentiation_matrix_and_exact_on_polynomials() {
        use crate::spectral::Grid;
        // against D (the collocation matrix, built independently from the nodes) on a
        // rough vector, and against the exact derivative of a smooth function
        for n in [2, 3, 5, 16, 64, 257, 1024] {
            let grid = Grid::new(n);
            let t = CoefficientTransform::new(n);
            let f: Vec<f64> = (0..=n)
                .map(|j| libm::sin(0.3 + 1.7 * j as f64) + 1e-3 * (j as f64).powi(2))
                .collect();
            let mut fast = vec![0.0; n + 1];
            t.derivative_into(&f, &mut fast);
            let direct = grid.derivative(&f);
            let scale = direct.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            // rounding of either grows like ε N (1.6e-13 of the largest value at N = 1024)
            let tol = (1e-15 * n as f64).max(1e-14) * scale;
            for j in 0..=n {
                assert!(
                    (fast[j] - direct[j]).abs() <= tol,
                    "N = {n}, j = {j}: {} vs {}",
                    fast[j],
                    direct[j]
                );
            }
            if n >= 16 {
                // e^{2s} sin(3s): resolved at N = 16, its derivative to 1e-12 at the nodes
                let g: Vec<f64> = grid
                    .nodes()
                    .iter()
                    .map(|&s| libm::exp(2.0 * s) * libm::sin(3.0 * s))
                    .collect();
                t.derivative_into(&g, &mut fast);
                for (j, &s) in grid.nodes().iter().enumerate() {
                    let exact =
                        libm::exp(2.0 * s) * (2.0 * libm::sin(3.0 * s) + 3.0 * libm::cos(3.0 * s));
                    // rounding of the differentiation grows like ε N² (the derivative's
                    // largest value is about 20)
                    let tol = 1e-15 * (n * n) as f64 * 20.0;
                    assert!(
                        (fast[j] - exact).abs() <= tol,
                        "N = {n}, s = {s}: {} vs {exact}",
                        fast[j]
                    );
                }
            }
        }
    }

    #[test]
    fn a_polynomial_gives_its_own_coefficients() {
        // 3 T_0 − 2 T_1 + 0.5 T_5 on the grid of degree 12: exactly those coefficients
        let n = 12;
        let f: Vec<f64> = (0..=n)
            .map(|j| {
                let h = libm::sin(std::f64::consts::PI * j as f64 / (2.0 * n as f64));
                let x = 2.0 * h * h - 1.0;
                3.0 - 2.0 * x + 0.5 * (16.0 * x.powi(5) - 20.0 * x.powi(3) + 5.0 * x)
            })
            .collect();
        let a = CoefficientTransform::new(n).apply(&f);
        for (k, &ak) in a.iter().enumerate() {
            let want = match k {
                0 => 3.0,
                1 => -2.0,
                5 => 0.5,
                _ => 0.0,
            };
            assert!((ak - want).abs() < 1e-14, "a_{k} = {ak}");
        }
    }
}
