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
        BUFFERS.with_borrow_mut(|b| {
            b.input.clear();
            b.input.extend_from_slice(f);
            b.input.extend(f[1..n].iter().rev());
            b.spectrum.resize(n + 1, Complex::new(0.0, 0.0));
            b.scratch
                .resize(self.fft.get_scratch_len(), Complex::new(0.0, 0.0));
            self.fft
                .process_with_scratch(&mut b.input, &mut b.spectrum, &mut b.scratch)
                .expect("buffers of the planned lengths");
            b.spectrum
                .iter()
                .enumerate()
                .map(|(k, z)| {
                    let scale = if k == 0 || k == n { 0.5 / nf } else { 1.0 / nf };
                    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                    sign * scale * z.re
                })
                .collect()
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
