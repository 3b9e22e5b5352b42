//! The few dense kernels the hot paths run (mat-vec, dot, the LU's triangular solves),
//! compiled twice: with AVX2 and FMA, picked at run time when the CPU has them, and
//! portable otherwise.
//!
//! At the solver's sizes (N ≈ 64) faer's general kernels spend as much in dispatch as in
//! arithmetic; these loops are plain enough for LLVM to vectorise, and the crate is
//! built for baseline x86-64, so the wider instructions come from the second copy.
//! The fused multiply-adds round differently from separate ones: results agree across
//! CPUs to rounding, not bit for bit (as faer's own kernels do).

use faer::Mat;

/// a·b + c, fused where the copy is compiled for FMA.
#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

#[inline(always)]
fn mat_vec_impl<const FMA: bool>(m: &Mat<f64>, x: &[f64], y: &mut [f64]) {
    let cols = m.ncols();
    y.iter_mut().for_each(|v| *v = 0.0);
    let mut j = 0;
    // four columns at a time: y is read and written once per four columns
    while j + 4 <= cols {
        let (c0, c1, c2, c3) = (
            m.col_as_slice(j),
            m.col_as_slice(j + 1),
            m.col_as_slice(j + 2),
            m.col_as_slice(j + 3),
        );
        add_four_columns::<FMA>(y, [c0, c1, c2, c3], [x[j], x[j + 1], x[j + 2], x[j + 3]]);
        j += 4;
    }
    while j < cols {
        axpy_impl::<FMA>(y, x[j], m.col_as_slice(j));
        j += 1;
    }
}

/// y += c₀ x₀ + c₁ x₁ + c₂ x₂ + c₃ x₃ entry by entry (in that order, fused where the copy
/// is compiled for FMA): the pass over four columns that the mat-vec, the triangular
/// solves and the LU's trailing update share, reading and writing y once.
#[inline(always)]
pub(super) fn add_four_columns<const FMA: bool>(y: &mut [f64], c: [&[f64]; 4], x: [f64; 4]) {
    for ((((yi, &a0), &a1), &a2), &a3) in y.iter_mut().zip(c[0]).zip(c[1]).zip(c[2]).zip(c[3]) {
        *yi = madd::<FMA>(
            a3,
            x[3],
            madd::<FMA>(a2, x[2], madd::<FMA>(a1, x[1], madd::<FMA>(a0, x[0], *yi))),
        );
    }
}

#[inline(always)]
fn axpy_impl<const FMA: bool>(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = madd::<FMA>(a, xi, *yi);
    }
}

#[inline(always)]
fn add_scaled_impl<const FMA: bool>(out: &mut [f64], base: &[f64], a: f64, v: &[f64]) {
    for ((o, &b), &x) in out.iter_mut().zip(base).zip(v) {
        *o = madd::<FMA>(a, x, b);
    }
}

#[inline(always)]
fn dot_impl<const FMA: bool>(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut acc = [0.0f64; 8];
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    let mut rest = 0.0;
    for (a, b) in xc.remainder().iter().zip(yc.remainder()) {
        rest = madd::<FMA>(*a, *b, rest);
    }
    for (a, b) in xc.zip(yc) {
        for k in 0..8 {
            acc[k] = madd::<FMA>(a[k], b[k], acc[k]);
        }
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + rest
}

/// Solves with an LU factorisation P A = L U stored in place in `lu` (unit lower L
/// below the diagonal, U on and above it; row i of P A is row `perm[i]` of A): A x = b,
/// or Aᵀ x = b, b overwritten by x, `scratch` of b's length.
///
/// Blocked by four columns: each block's small triangle is solved in scalars, and the
/// rest of the block is one pass over four columns at once (as in `mat_vec_impl`), so
/// the loops are a quarter as many and four times as long as column by column. The
/// divisions by U's diagonal are multiplications by its reciprocal, which the CPU can
/// form ahead, off the chain of dependent updates (one more rounding: ≤ 1 ulp).
#[inline(always)]
fn lu_solve_impl<const FMA: bool>(
    lu: &Mat<f64>,
    perm: &[usize],
    b: &mut [f64],
    scratch: &mut [f64],
    transpose: bool,
) {
    let n = b.len();
    let x = scratch;
    let cols = Columns::of(lu);
    if transpose {
        // Aᵀ = Uᵀ Lᵀ P: Uᵀ y = b (forward, dot products of U's columns), Lᵀ z = y
        // (backward, with L's), x = Pᵀ z. Blocks of four rows, each less what the rows
        // before it contribute, then its own triangle written out.
        let mut j = 0;
        while j + 4 <= n {
            let mut d = [0.0f64; 4];
            dots::<FMA>(&cols, j, 4, 0, j, b, &mut d);
            let [c0, c1, c2, c3] = cols.four(j);
            let y0 = over(b[j] - d[0], c0[j]);
            let y1 = over(madd::<FMA>(-c1[j], y0, b[j + 1] - d[1]), c1[j + 1]);
            let v = madd::<FMA>(-c2[j], y0, b[j + 2] - d[2]);
            let y2 = over(madd::<FMA>(-c2[j + 1], y1, v), c2[j + 2]);
            let v = madd::<FMA>(-c3[j], y0, b[j + 3] - d[3]);
            let v = madd::<FMA>(-c3[j + 2], y2, madd::<FMA>(-c3[j + 1], y1, v));
            let y3 = over(v, c3[j + 3]);
            b[j..j + 4].copy_from_slice(&[y0, y1, y2, y3]);
            j += 4;
        }
        if j < n {
            let w = n - j;
            let mut d = [0.0f64; 4];
            dots::<FMA>(&cols, j, w, 0, j, b, &mut d);
            for k in 0..w {
                let col = cols.col(j + k);
                let mut v = b[j + k] - d[k];
                for l in 0..k {
                    v = madd::<FMA>(-col[j + l], b[j + l], v);
                }
                b[j + k] = over(v, col[j + k]);
            }
        }
        let mut end = n;
        while end >= 4 {
            let j = end - 4;
            let mut d = [0.0f64; 4];
            dots::<FMA>(&cols, j, 4, end, n, b, &mut d);
            let [c0, c1, c2, _] = cols.four(j);
            let z3 = b[j + 3] - d[3];
            let z2 = madd::<FMA>(-c2[j + 3], z3, b[j + 2] - d[2]);
            let v = madd::<FMA>(-c1[j + 2], z2, b[j + 1] - d[1]);
            let z1 = madd::<FMA>(-c1[j + 3], z3, v);
            let v = madd::<FMA>(-c0[j + 1], z1, b[j] - d[0]);
            let z0 = madd::<FMA>(-c0[j + 3], z3, madd::<FMA>(-c0[j + 2], z2, v));
            b[j..j + 4].copy_from_slice(&[z0, z1, z2, z3]);
            end = j;
        }
        if end > 0 {
            let mut d = [0.0f64; 4];
            dots::<FMA>(&cols, 0, end, end, n, b, &mut d);
            for k in (0..end).rev() {
                let col = cols.col(k);
                let mut v = b[k] - d[k];
                for l in k + 1..end {
                    v = madd::<FMA>(-col[l], b[l], v);
                }
                b[k] = v;
            }
        }
        for (i, &p) in perm.iter().enumerate() {
            x[p] = b[i];
        }
    } else {
        // A = Pᵀ L U: L z = P b, U x = z
        for (xi, &p) in x.iter_mut().zip(perm) {
            *xi = b[p];
        }
        let mut j = 0;
        while j + 4 <= n {
            // the block's unit lower triangle written out (the loop below, unrolled: the
            // same operations in the same order), then the rows under it
            let [c0, c1, c2, c3] = cols.four(j);
            let x0 = x[j];
            let x1 = madd::<FMA>(-c0[j + 1], x0, x[j + 1]);
            let x2 = madd::<FMA>(-c1[j + 2], x1, madd::<FMA>(-c0[j + 2], x0, x[j + 2]));
            let x3 = madd::<FMA>(
                -c2[j + 3],
                x2,
                madd::<FMA>(-c1[j + 3], x1, madd::<FMA>(-c0[j + 3], x0, x[j + 3])),
            );
            x[j + 1] = x1;
            x[j + 2] = x2;
            x[j + 3] = x3;
            let below = [&c0[j + 4..], &c1[j + 4..], &c2[j + 4..], &c3[j + 4..]];
            add_four_columns::<FMA>(&mut x[j + 4..], below, [-x0, -x1, -x2, -x3]);
            j += 4;
        }
        // the last rows (fewer than four), with nothing below them
        for k in j..n {
            let col = cols.col(k);
            let xk = x[k];
            for l in k + 1..n {
                x[l] = madd::<FMA>(-col[l], xk, x[l]);
            }
        }
        let mut end = n;
        while end >= 4 {
            let j = end - 4;
            let [c0, c1, c2, c3] = cols.four(j);
            let x3 = over(x[j + 3], c3[j + 3]);
            let y2 = madd::<FMA>(-c3[j + 2], x3, x[j + 2]);
            let y1 = madd::<FMA>(-c3[j + 1], x3, x[j + 1]);
            let y0 = madd::<FMA>(-c3[j], x3, x[j]);
            let x2 = over(y2, c2[j + 2]);
            let y1 = madd::<FMA>(-c2[j + 1], x2, y1);
            let y0 = madd::<FMA>(-c2[j], x2, y0);
            let x1 = over(y1, c1[j + 1]);
            let y0 = madd::<FMA>(-c1[j], x1, y0);
            let x0 = over(y0, c0[j]);
            x[j] = x0;
            x[j + 1] = x1;
            x[j + 2] = x2;
            x[j + 3] = x3;
            let above = [&c0[..j], &c1[..j], &c2[..j], &c3[..j]];
            add_four_columns::<FMA>(&mut x[..j], above, [-x0, -x1, -x2, -x3]);
            end = j;
        }
        // the first rows (fewer than four), with nothing above them
        for k in (0..end).rev() {
            let col = cols.col(k);
            x[k] = over(x[k], col[k]);
            let xk = x[k];
            for l in 0..k {
                x[l] = madd::<FMA>(-col[l], xk, x[l]);
            }
        }
    }
    b.copy_from_slice(x);
}

/// A matrix's columns as plain slices: what the kernels index in their inner loops,
/// without faer's checked accessors on every column.
struct Columns<'a> {
    ptr: *const f64,
    stride: usize,
    n: usize,
    ncols: usize,
    _matrix: std::marker::PhantomData<&'a Mat<f64>>,
}

impl<'a> Columns<'a> {
    #[inline(always)]
    fn of(m: &'a Mat<f64>) -> Self {
        // an owned faer matrix is column-major: unit row stride, and a column stride of
        // at least its row count (its row capacity)
        assert!(m.row_stride() == 1 && m.col_stride() >= m.nrows() as isize);
        Self {
            ptr: m.as_ptr(),
            stride: m.col_stride().unsigned_abs(),
            n: m.nrows(),
            ncols: m.ncols(),
            _matrix: std::marker::PhantomData,
        }
    }

    #[inline(always)]
    fn col(&self, j: usize) -> &'a [f64] {
        assert!(j < self.ncols, "column {j} of {}", self.ncols);
        // SAFETY: column j < ncols of a column-major matrix borrowed for 'a starts j
        // strides from its first entry and holds n initialised entries (the padding
        // between columns is never part of a slice).
        unsafe { std::slice::from_raw_parts(self.ptr.add(j * self.stride), self.n) }
    }

    #[inline(always)]
    fn four(&self, j: usize) -> [&'a [f64]; 4] {
        [
            self.col(j),
            self.col(j + 1),
            self.col(j + 2),
            self.col(j + 3),
        ]
    }
}

/// v / d as v times the reciprocal of d, which does not wait for v; a division where
/// the reciprocal overflows (a subnormal pivot), so that 0 / d stays 0.
#[inline(always)]
pub(super) fn over(v: f64, d: f64) -> f64 {
    let r = 1.0 / d;
    if r.is_finite() { v * r } else { v / d }
}

/// d[k] = M[rows, j + k] · v[rows] for the w ≤ 4 columns from j, in one pass.
#[inline(always)]
fn dots<const FMA: bool>(
    m: &Columns<'_>,
    j: usize,
    w: usize,
    from: usize,
    to: usize,
    v: &[f64],
    d: &mut [f64; 4],
) {
    if from >= to {
        return;
    }
    let v = &v[from..to];
    if w == 4 {
        let col = |k: usize| &m.col(j + k)[from..to];
        // four lanes of partial sums per column
        let mut acc = [[0.0f64; 4]; 4];
        let (c0, c1, c2, c3) = (col(0), col(1), col(2), col(3));
        let chunks = v
            .chunks_exact(4)
            .zip(c0.chunks_exact(4))
            .zip(c1.chunks_exact(4))
            .zip(c2.chunks_exact(4))
            .zip(c3.chunks_exact(4));
        for ((((vc, a0), a1), a2), a3) in chunks {
            for l in 0..4 {
                acc[0][l] = madd::<FMA>(a0[l], vc[l], acc[0][l]);
                acc[1][l] = madd::<FMA>(a1[l], vc[l], acc[1][l]);
                acc[2][l] = madd::<FMA>(a2[l], vc[l], acc[2][l]);
                acc[3][l] = madd::<FMA>(a3[l], vc[l], acc[3][l]);
            }
        }
        let done = v.len() - v.len() % 4;
        for (k, a) in acc.iter().enumerate() {
            let mut sum = (a[0] + a[2]) + (a[1] + a[3]);
            let ck = col(k);
            for i in done..v.len() {
                sum = madd::<FMA>(ck[i], v[i], sum);
            }
            d[k] = sum;
        }
    } else {
        for (k, dk) in d.iter_mut().enumerate().take(w) {
            *dk = dot_impl::<FMA>(&m.col(j + k)[from..to], v);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod wide {
    use faer::Mat;

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn lu_solve(
        lu: &Mat<f64>,
        perm: &[usize],
        b: &mut [f64],
        scratch: &mut [f64],
        transpose: bool,
    ) {
        super::lu_solve_impl::<true>(lu, perm, b, scratch, transpose)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn mat_vec(m: &Mat<f64>, x: &[f64], y: &mut [f64]) {
        super::mat_vec_impl::<true>(m, x, y)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn add_scaled_columns(out: &mut Mat<f64>, base: &Mat<f64>, a: f64, v: &Mat<f64>) {
        super::add_scaled_columns_impl::<true>(out, base, a, v)
    }

    /// `dot_impl::<true>` with its two groups of four partial sums held in two
    /// registers (the same operations in the same order, so the same bits): the
    /// compiler vectorised the generic copy at half width with shuffles, about three
    /// times the instructions.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn dot(x: &[f64], y: &[f64]) -> f64 {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_setzero_pd, _mm256_storeu_pd,
        };
        let n = x.len().min(y.len());
        let (x, y) = (&x[..n], &y[..n]);
        let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
        let mut rest = 0.0f64;
        for (a, b) in xc.remainder().iter().zip(yc.remainder()) {
            rest = a.mul_add(*b, rest);
        }
        // lanes k of `lo` and `hi`: the partial sums k and k + 4
        let (mut lo, mut hi) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        for (a, b) in xc.zip(yc) {
            // SAFETY: a and b are eight f64 each, read as two unaligned groups of four.
            unsafe {
                let (a, b) = (a.as_ptr(), b.as_ptr());
                lo = _mm256_fmadd_pd(_mm256_loadu_pd(a), _mm256_loadu_pd(b), lo);
                hi = _mm256_fmadd_pd(_mm256_loadu_pd(a.add(4)), _mm256_loadu_pd(b.add(4)), hi);
            }
        }
        let mut s = [0.0f64; 4];
        // SAFETY: s holds four f64.
        unsafe { _mm256_storeu_pd(s.as_mut_ptr(), _mm256_add_pd(lo, hi)) };
        ((s[0] + s[1]) + (s[2] + s[3])) + rest
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn mat_t_vec(m: &Mat<f64>, x: &[f64], y: &mut [f64]) {
        super::mat_t_vec_impl::<true>(m, x, y)
    }
}

/// The CPU runs the AVX2 + FMA copies (detected once; std caches the answer).
#[inline]
pub(crate) fn wide() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs `$wide(args)`, the AVX2 + FMA copy, where the CPU has them, else
/// `$portable(args)`: the dispatch every kernel entry point ends with (a `return`
/// inside, so it stands last in a function).
macro_rules! wide_or_portable {
    ($wide:path, $portable:path, $($arg:expr),* $(,)?) => {{
        #[cfg(target_arch = "x86_64")]
        if $crate::spectral::kernels::wide() {
            // SAFETY: the CPU was just found to support AVX2 and FMA.
            return unsafe { $wide($($arg),*) };
        }
        $portable($($arg),*)
    }};
}
pub(crate) use wide_or_portable;

/// y = M x (y has M's row count, x its column count).
pub fn mat_vec_into(m: &Mat<f64>, x: &[f64], y: &mut [f64]) {
    assert!(
        x.len() == m.ncols() && y.len() == m.nrows(),
        "mat_vec: {}×{} matrix, x of {}, y of {}",
        m.nrows(),
        m.ncols(),
        x.len(),
        y.len()
    );
    wide_or_portable!(wide::mat_vec, mat_vec_impl::<false>, m, x, y)
}

/// Solves A x = b (or Aᵀ x = b) in place with the LU factorisation P A = L U held in
/// `lu` (L unit lower, below the diagonal; U on and above it) and the row permutation
/// `perm` (row i of P A is row `perm[i]` of A); `scratch` is overwritten.
///
/// Written out rather than through faer's blocked, recursive solve: at the solver's
/// sizes (N ≈ 64) that one spends more in dispatch than in arithmetic. Column-major
/// storage makes the forward and back substitutions passes over four contiguous
/// columns at a time, and the transposed ones four dot products of contiguous columns
/// at a time (see `lu_solve_impl`).
pub fn lu_solve(
    lu: &Mat<f64>,
    perm: &[usize],
    b: &mut [f64],
    scratch: &mut [f64],
    transpose: bool,
) {
    let n = b.len();
    assert!(
        lu.nrows() == n && lu.ncols() == n && perm.len() == n && scratch.len() == n,
        "lu_solve: {}×{} factors, {} pivots, b of {n}, scratch of {}",
        lu.nrows(),
        lu.ncols(),
        perm.len(),
        scratch.len()
    );
    wide_or_portable!(
        wide::lu_solve,
        lu_solve_impl::<false>,
        lu,
        perm,
        b,
        scratch,
        transpose
    )
}

/// `lu_solve`'s portable copy, for tests on machines where the wide one runs.
#[cfg(test)]
pub(crate) fn lu_solve_portable(
    lu: &Mat<f64>,
    perm: &[usize],
    b: &mut [f64],
    scratch: &mut [f64],
    transpose: bool,
) {
    lu_solve_impl::<false>(lu, perm, b, scratch, transpose)
}

/// out = base + a·v for three matrices of one shape, column by column in one call (one
/// dispatch for the whole matrix: per column it cost as much as the arithmetic).
pub fn add_scaled_columns(out: &mut Mat<f64>, base: &Mat<f64>, a: f64, v: &Mat<f64>) {
    let shape = |m: &Mat<f64>| (m.nrows(), m.ncols());
    assert!(
        shape(base) == shape(out) && shape(v) == shape(out),
        "add_scaled_columns: out {:?}, base {:?}, v {:?}",
        shape(out),
        shape(base),
        shape(v)
    );
    wide_or_portable!(
        wide::add_scaled_columns,
        add_scaled_columns_impl::<false>,
        out,
        base,
        a,
        v
    )
}

#[inline(always)]
fn add_scaled_columns_impl<const FMA: bool>(
    out: &mut Mat<f64>,
    base: &Mat<f64>,
    a: f64,
    v: &Mat<f64>,
) {
    for j in 0..out.ncols() {
        add_scaled_impl::<FMA>(
            out.col_as_slice_mut(j),
            base.col_as_slice(j),
            a,
            v.col_as_slice(j),
        );
    }
}

/// x · y over the shorter of the two (eight partial sums).
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    wide_or_portable!(wide::dot, dot_impl::<false>, x, y)
}

#[inline(always)]
fn mat_t_vec_impl<const FMA: bool>(m: &Mat<f64>, x: &[f64], y: &mut [f64]) {
    let rows = m.nrows();
    let cols = Columns::of(m);
    let mut j = 0;
    while j < y.len() {
        let w = (y.len() - j).min(4);
        let mut d = [0.0f64; 4];
        dots::<FMA>(&cols, j, w, 0, rows, x, &mut d);
        y[j..j + w].copy_from_slice(&d[..w]);
        j += w;
    }
}

/// y = Mᵀ x (y has M's column count, x its row count): four column dot products per
/// pass over x.
pub fn mat_t_vec_into(m: &Mat<f64>, x: &[f64], y: &mut [f64]) {
    assert!(
        x.len() == m.nrows() && y.len() == m.ncols(),
        "mat_t_vec: {}×{} matrix, x of {}, y of {}",
        m.nrows(),
        m.ncols(),
        x.len(),
        y.len()
    );
    wide_or_portable!(wide::mat_t_vec, mat_t_vec_impl::<false>, m, x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 dot product's two registers of partial sums give the generic copy's
    /// bits, at every length around the groups of eight and with mixed magnitudes
    /// (where a different order of additions would show).
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_wide_dot_product_has_the_generic_ones_bits() {
        if !wide() {
            return;
        }
        let mut state = 0x2545f4914f6cdd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            // magnitudes from 1e-8 to 1e8
            unit * 10f64.powi((state % 17) as i32 - 8)
        };
        for n in 0..70 {
            let x: Vec<f64> = (0..n).map(|_| next()).collect();
            let y: Vec<f64> = (0..n + 3).map(|_| next()).collect();
            // SAFETY: the CPU was just found to support AVX2 and FMA.
            let got = unsafe { wide::dot(&x, &y) };
            let want = dot_impl::<true>(&x, &y);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "n = {n}: {got:e} against {want:e}"
            );
            // over the shorter of the two, whichever it is
            // SAFETY: as above.
            let swapped = unsafe { wide::dot(&y, &x) };
            assert_eq!(swapped.to_bits(), want.to_bits(), "n = {n}, swapped");
        }
    }

    /// The reciprocal where it is finite, the division where it is not.
    #[test]
    fn over_divides_by_subnormal_pivots() {
        assert_eq!(over(1.0, 4.0), 0.25);
        assert_eq!(over(0.0, 5e-324), 0.0);
        assert_eq!(over(1e-300, 5e-324), 1e-300 / 5e-324);
        assert_eq!(over(-3.0, -2.0), 1.5);
    }

    /// Both copies against sums written out in the test, at sizes that leave remainders
    /// in every blocked loop.
    #[test]
    fn kernels_match_plain_sums() {
        for (r, c) in [(1, 1), (3, 5), (65, 65), (66, 67), (9, 130)] {
            let m = Mat::from_fn(r, c, |i, j| ((i * 13 + j * 7) % 17) as f64 / 17.0 - 0.4);
            let x: Vec<f64> = (0..c).map(|j| (j as f64 * 0.37).cos()).collect();
            let plain: Vec<f64> = (0..r)
                .map(|i| (0..c).map(|j| m[(i, j)] * x[j]).sum())
                .collect();
            let mut y = vec![f64::NAN; r];
            mat_vec_into(&m, &x, &mut y);
            let mut z = vec![f64::NAN; r];
            mat_vec_impl::<false>(&m, &x, &mut z);
            for i in 0..r {
                assert!(
                    (y[i] - plain[i]).abs() < 1e-14 * c as f64,
                    "{r}×{c} row {i}"
                );
                assert!(
                    (z[i] - plain[i]).abs() < 1e-14 * c as f64,
                    "{r}×{c} row {i}"
                );
            }
            let col = m.col_as_slice(c - 1);
            let d: f64 = col.iter().zip(&plain).map(|(a, b)| a * b).sum();
            assert!((dot(col, &plain) - d).abs() < 1e-13 * r as f64);
            assert!((dot_impl::<false>(col, &plain) - d).abs() < 1e-13 * r as f64);
            // base + a·v, the portable copy exactly the plain expression
            let mut portable = vec![f64::NAN; r];
            add_scaled_impl::<false>(&mut portable, col, -0.7, &plain);
            for i in 0..r {
                let e = col[i] + -0.7 * plain[i];
                assert_eq!(portable[i], e, "{r}×{c} portable add_scaled row {i}");
            }
            // over whole matrices, the dispatched (wide) copy within one rounding of it
            // (out = M + a·M²-like second matrix)
            let v = Mat::from_fn(r, c, |i, j| ((i * 3 + j) as f64 * 0.13).cos());
            let mut whole = Mat::from_fn(r, c, |_, _| f64::NAN);
            add_scaled_columns(&mut whole, &m, 1.3, &v);
            for j in 0..c {
                for i in 0..r {
                    let e = m[(i, j)] + 1.3 * v[(i, j)];
                    let tol = 2.0 * f64::EPSILON * (m[(i, j)].abs() + (1.3 * v[(i, j)]).abs());
                    assert!(
                        (whole[(i, j)] - e).abs() <= tol,
                        "{r}×{c} add_scaled_columns"
                    );
                }
            }
            // Mᵀ x, both copies, against the plain sums over each column
            let xt: Vec<f64> = (0..r).map(|i| (i as f64 * 0.61).sin() - 0.2).collect();
            let (mut t, mut tp) = (vec![f64::NAN; c], vec![f64::NAN; c]);
            mat_t_vec_into(&m, &xt, &mut t);
            mat_t_vec_impl::<false>(&m, &xt, &mut tp);
            for j in 0..c {
                let e: f64 = (0..r).map(|i| m[(i, j)] * xt[i]).sum();
                assert!((t[j] - e).abs() < 1e-14 * r as f64, "{r}×{c} Mᵀx {j}");
                assert!((tp[j] - e).abs() < 1e-14 * r as f64, "{r}×{c} Mᵀx {j}");
            }
        }
    }
}
