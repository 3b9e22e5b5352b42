//! Dense LU: the crate's own factorisation up to `SMALL_LU` rows
//! (`spectral::lu_factor`), faer's above (sequential, reusable storage), and the crate's
//! own triangular solves (`spectral::kernels::lu_solve`); the solver's systems are small
//! (N ≤ 2048), where threads cost more than they save.

use crate::spectral::kernels::lu_solve;
use crate::spectral::lu_factor::{SMALL_LU, lu_factor};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::factor;
use faer::{Mat, MatRef, Par};

/// An LU factorisation P A = L U kept in place, with the sign of det A.
pub struct Lu {
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    transpositions: usize,
    /// faer's working storage (empty up to `SMALL_LU` rows).
    buf: MemBuffer,
    /// The crate's factorisation's working storage (four columns).
    panel: Vec<f64>,
    /// Working storage of a solve (the permuted right-hand side, or the solution before
    /// its permutation in a transposed solve).
    scratch: Vec<f64>,
    /// Solves so far (for counts).
    solves: usize,
}

impl std::fmt::Debug for Lu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Lu({}×{})", self.lu.nrows(), self.lu.ncols())
    }
}

impl Lu {
    /// Factors a copy of `a`.
    pub fn new(a: MatRef<'_, f64>) -> Self {
        let n = a.nrows();
        let mut lu = Mat::zeros(n, n);
        lu.copy_from(a);
        let mut this = Self {
            lu,
            perm: vec![0; n],
            perm_inv: vec![0; n],
            transpositions: 0,
            buf: faer_storage(n),
            panel: Vec::new(),
            scratch: Vec::with_capacity(n),
            solves: 0,
        };
        this.factor();
        this
    }

    /// Factors `a` (consumed, reused as storage).
    pub fn from_owned(a: Mat<f64>) -> Self {
        let n = a.nrows();
        let mut this = Self {
            lu: a,
            perm: vec![0; n],
            perm_inv: vec![0; n],
            transpositions: 0,
            buf: faer_storage(n),
            panel: Vec::new(),
            scratch: Vec::with_capacity(n),
            solves: 0,
        };
        this.factor();
        this
    }

    /// Lets `fill` write the matrix into the existing storage, then factors it.
    pub fn refactor_with(&mut self, fill: impl FnOnce(&mut Mat<f64>)) {
        fill(&mut self.lu);
        self.factor();
    }

    /// Solves with this storage so far (either kind, any factorisation).
    pub fn solves(&self) -> usize {
        self.solves
    }

    /// Order of the factored matrix.
    pub fn dim(&self) -> usize {
        self.lu.nrows()
    }

    fn factor(&mut self) {
        if self.lu.nrows() <= SMALL_LU {
            self.transpositions = lu_factor(
                &mut self.lu,
                &mut self.perm,
                &mut self.perm_inv,
                &mut self.panel,
            );
            return;
        }
        let stack = MemStack::new(&mut self.buf);
        let (info, _) = factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        self.transpositions = info.transposition_count;
    }

    /// Solves A x = b in place (b overwritten by x).
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        self.solve_with(b, false);
    }

    /// Solves Aᵀ x = b in place.
    pub fn solve_transpose_in_place(&mut self, b: &mut [f64]) {
        self.solve_with(b, true);
    }

    /// The two triangular solves (`spectral::kernels::lu_solve`).
    fn solve_with(&mut self, b: &mut [f64], transpose: bool) {
        assert_eq!(
            b.len(),
            self.lu.nrows(),
            "right-hand side of the wrong length"
        );
        self.scratch.resize(b.len(), 0.0);
        self.solves += 1;
        lu_solve(&self.lu, &self.perm, b, &mut self.scratch, transpose);
    }

    /// An estimate of ‖A⁻¹‖∞ (largest absolute row sum) from a few solves with A and
    /// Aᵀ: the 1-norm estimate of A⁻ᵀ (see `norm1_estimate_from`), started from column
    /// `start` where given, with the column it ended on.
    pub fn inv_norm_inf_estimate_from(&mut self, start: Option<usize>) -> (f64, Option<usize>) {
        let n = self.dim();
        norm1_estimate_from(n, start, |x, transpose| {
            if transpose {
                self.solve_in_place(x)
            } else {
                self.solve_transpose_in_place(x)
            }
        })
    }

    /// Sign of det A (+1, −1, or 0 when a pivot is exactly zero) and log|det A|.
    pub fn det_sign_log(&self) -> (f64, f64) {
        let mut sign = if self.transpositions.is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        let mut log = 0.0;
        for i in 0..self.lu.nrows() {
            let d = self.lu[(i, i)];
            if d == 0.0 {
                return (0.0, f64::NEG_INFINITY);
            }
            if d < 0.0 {
                sign = -sign;
            }
            log += d.abs().ln();
        }
        (sign, log)
    }

    /// True when some pivot is zero or not finite.
    pub fn is_singular(&self) -> bool {
        (0..self.lu.nrows()).any(|i| {
            let d = self.lu[(i, i)];
            d == 0.0 || !d.is_finite()
        })
    }
}

/// faer's factorisation's working storage for n rows (none where the crate's runs).
fn faer_storage(n: usize) -> MemBuffer {
    let n = if n <= SMALL_LU { 0 } else { n };
    MemBuffer::new(factor::lu_in_place_scratch::<usize, f64>(
        n,
        n,
        Par::Seq,
        Default::default(),
    ))
}

/// An estimate of ‖B‖₁ for an n × n operator given by `apply(x, false)` (x ← B x) and
/// `apply(x, true)` (x ← Bᵀ x): Hager's method as refined by Higham (LAPACK's xLACON),
/// at most five products each way plus one extra test vector. It is a lower bound, in
/// practice within a small factor of ‖B‖₁ and usually equal to it.
///
/// With `start`, the iteration begins at the unit vector e_j of that column (where an
/// earlier estimate of a nearby operator ended) instead of the uniform vector; the column
/// whose product gave this estimate is returned with it. Along a branch the maximising column rarely moves, and the
/// iteration then stops after one product each way instead of two or three.
pub fn norm1_estimate_from(
    n: usize,
    start: Option<usize>,
    mut apply: impl FnMut(&mut [f64], bool),
) -> (f64, Option<usize>) {
    if n == 0 {
        return (0.0, None);
    }
    let norm1 = |v: &[f64]| v.iter().map(|x| x.abs()).sum::<f64>();
    let mut x = vec![1.0 / n as f64; n];
    let mut est = 0.0f64;
    let mut last_j = usize::MAX;
    // the unit column x is (None while it is the uniform vector), and the one that gave est
    let (mut column, mut best) = (None, None);
    if let Some(j) = start.filter(|&j| j < n) {
        x.iter_mut().for_each(|v| *v = 0.0);
        x[j] = 1.0;
        last_j = j;
        column = Some(j);
    }
    for _ in 0..5 {
        let mut y = x.clone();
        apply(&mut y, false);
        let e = norm1(&y);
        if !e.is_finite() {
            return (f64::INFINITY, None);
        }
        if e <= est {
            break;
        }
        est = e;
        best = column;
        let mut z: Vec<f64> = y
            .iter()
            .map(|v| if *v >= 0.0 { 1.0 } else { -1.0 })
            .collect();
        apply(&mut z, true);
        let (j, zj) =
            z.iter().enumerate().fold(
                (0, 0.0f64),
                |b, (i, v)| {
                    if v.abs() > b.1 { (i, v.abs()) } else { b }
                },
            );
        let ztx: f64 = z.iter().zip(&x).map(|(a, b)| a * b).sum();
        if j == last_j || zj <= ztx {
            break;
        }
        last_j = j;
        column = Some(j);
        x.iter_mut().for_each(|v| *v = 0.0);
        x[j] = 1.0;
    }
    // Higham's extra test vector guards against the cases the iteration misses.
    let mut alt: Vec<f64> = (0..n)
        .map(|i| {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            sign * (1.0 + i as f64 / (n.max(2) - 1) as f64)
        })
        .collect();
    apply(&mut alt, false);
    (est.max(2.0 * norm1(&alt) / (3.0 * n as f64)), best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_signs() {
        let a = Mat::from_fn(3, 3, |i, j| {
            [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]][i][j]
        });
        // det = 0(1) − 2(1 − 0) + 1(0 − 3) = −5
        let mut lu = Lu::new(a.as_ref());
        let (sign, log) = lu.det_sign_log();
        assert_eq!(sign, -1.0);
        assert!((log - 5f64.ln()).abs() < 1e-14);
        let mut b = vec![3.0, 2.0, 4.0]; // x = (1, 1, 1)
        lu.solve_in_place(&mut b);
        for v in b {
            assert!((v - 1.0).abs() < 1e-14);
        }
        // Aᵀ x = (4, 3, 2) has x = (1, 1, 1): columns sums of A
        let mut c = vec![4.0, 3.0, 2.0];
        lu.solve_transpose_in_place(&mut c);
        for v in c {
            assert!((v - 1.0).abs() < 1e-14);
        }
    }

    /// A x − b and Aᵀ x − b for the hand-written triangular solves, on pivoting-heavy
    /// matrices of several sizes (odd ones leave remainders in the dot products).
    #[test]
    fn triangular_solves_leave_rounding_residuals() {
        for n in [1, 2, 3, 4, 5, 7, 8, 9, 65, 130] {
            let a = Mat::from_fn(n, n, |i, j| {
                let v = ((i * 37 + j * 11 + 3) % 23) as f64 / 23.0 - 0.5;
                if i == (j + 1) % n { v + 2.0 } else { v }
            });
            let mut lu = Lu::new(a.as_ref());
            assert!(!lu.is_singular());
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.1).collect();
            for (transpose, portable) in
                [(false, false), (true, false), (false, true), (true, true)]
            {
                let mut x = b.clone();
                if portable {
                    let mut scratch = vec![0.0; n];
                    crate::spectral::kernels::lu_solve_portable(
                        &lu.lu,
                        &lu.perm,
                        &mut x,
                        &mut scratch,
                        transpose,
                    );
                } else {
                    lu.solve_with(&mut x, transpose);
                }
                let scale = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for i in 0..n {
                    let ax: f64 = (0..n)
                        .map(|j| if transpose { a[(j, i)] } else { a[(i, j)] } * x[j])
                        .sum();
                    assert!(
                        (ax - b[i]).abs() < 1e-12 * scale * n as f64,
                        "n = {n}, transpose = {transpose}, portable = {portable}, row {i}: {ax} against {}",
                        b[i]
                    );
                }
            }
        }
    }

    #[test]
    fn the_column_returned_is_the_one_that_gave_the_estimate() {
        // small pseudo-random matrices, many of which send the iteration to a column
        // whose product is smaller than the best one's before it stops
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = 5;
        for case in 0..2000 {
            let b = Mat::from_fn(n, n, |_, _| next());
            let apply = |x: &mut [f64], transpose: bool| {
                let y: Vec<f64> = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| if transpose { b[(j, i)] } else { b[(i, j)] } * x[j])
                            .sum()
                    })
                    .collect();
                x.copy_from_slice(&y);
            };
            let (est, end) = norm1_estimate_from(n, None, apply);
            let col = |j: usize| (0..n).map(|i| b[(i, j)].abs()).sum::<f64>();
            let exact = (0..n).map(col).fold(0.0, f64::max);
            assert!(est <= exact * (1.0 + 1e-12), "case {case}: {est} > {exact}");
            let mut alt: Vec<f64> = (0..n)
                .map(|i| {
                    let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                    sign * (1.0 + i as f64 / (n - 1) as f64)
                })
                .collect();
            apply(&mut alt, false);
            let alt = 2.0 * alt.iter().map(|v| v.abs()).sum::<f64>() / (3.0 * n as f64);
            if let Some(j) = end {
                assert!(
                    (col(j).max(alt) - est).abs() <= 1e-12 * est,
                    "case {case}: column {j} has norm {}, estimate {est}",
                    col(j)
                );
            }
        }
    }

    #[test]
    fn inverse_norm_estimate_matches_the_explicit_inverse() {
        // a non-symmetric, moderately conditioned 40 × 40 matrix
        let n = 40;
        let a = Mat::from_fn(n, n, |i, j| {
            let d = if i == j { 3.0 + (i % 7) as f64 } else { 0.0 };
            d + ((i * 31 + j * 17) % 11) as f64 / 11.0 - 0.45
        });
        let mut lu = Lu::new(a.as_ref());
        // the inverse column by column, then ‖A⁻¹‖∞ as its largest absolute row sum
        let mut inv = vec![vec![0.0; n]; n];
        for (j, col) in inv.iter_mut().enumerate() {
            col[j] = 1.0;
            lu.solve_in_place(col);
        }
        let row_sum = |i: usize| (0..n).map(|j| inv[j][i].abs()).sum::<f64>();
        let col_sum = |j: usize| inv[j].iter().map(|v| v.abs()).sum::<f64>();
        let exact = (0..n).map(row_sum).fold(0.0, f64::max);
        let one = (0..n).map(col_sum).fold(0.0, f64::max);
        assert!(
            (exact - one).abs() > 1e-3 * exact,
            "pick a matrix whose norms differ"
        );
        let before = lu.solves();
        let (est, end) = lu.inv_norm_inf_estimate_from(None);
        let cold = lu.solves() - before;
        assert!(est <= exact * (1.0 + 1e-12), "{est} > {exact}");
        assert!(est >= exact / 3.0, "{est} far below {exact}");
        // started where it ended: the same estimate, with fewer solves (here 3 against 5)
        let before = lu.solves();
        let (warm, again) = lu.inv_norm_inf_estimate_from(end);
        let warm_solves = lu.solves() - before;
        assert_eq!((warm, again), (est, end));
        assert!(warm_solves < cold, "{warm_solves} solves warm, {cold} cold");
        // Higham's extra test vector, as the estimator forms it
        let mut alt: Vec<f64> = (0..n)
            .map(|i| {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                sign * (1.0 + i as f64 / (n - 1) as f64)
            })
            .collect();
        lu.solve_transpose_in_place(&mut alt);
        let alt = 2.0 * alt.iter().map(|v| v.abs()).sum::<f64>() / (3.0 * n as f64);
        // the column returned is the one whose product gave the estimate: the estimate is
        // that row's sum of |A⁻¹| (or the extra test vector's value); from any other
        // column it is still a lower bound of the same quality
        let given_by = |est: f64, end: Option<usize>, from: &str| {
            let j = end.unwrap_or_else(|| panic!("from {from}: no column"));
            let sum = row_sum(j);
            assert!(
                (sum.max(alt) - est).abs() <= 1e-12 * est,
                "from {from}: row {j} sums to {sum}, estimate {est}"
            );
        };
        given_by(est, end, "the uniform vector");
        for j in 0..n {
            let (other, end) = lu.inv_norm_inf_estimate_from(Some(j));
            assert!(
                other <= exact * (1.0 + 1e-12) && other >= exact / 3.0,
                "from {j}: {other}"
            );
            given_by(other, end, &format!("column {j}"));
        }
    }
}
