//! One point's interior operator S = L_II + diag(d) − L_I,N t_Iᵀ / t_N (the Jacobian
//! with its boundary values eliminated) in factored form: the stability tracker takes
//! its products straight from L, the tip row and the load, and the (N − 1) × (N − 1)
//! matrix is written out only where a factorisation, a decomposition or a bound over the
//! matrix itself needs it.
//!
//! What the products are of: L x̂ with x̂ = (0, x, −(t_Iᵀx) / t_N) has the interior rows
//! (L_II − L_I,N t_Iᵀ / t_N) x, so S x = (L x̂)_I + d_I ∘ x computes the product of S_f,
//! the exact interior operator of the stored L, t and d, with the rounding of a product
//! relative to its terms' moduli (|L_I,:| |x̂| + |d_I| |x|; where L_II's entries and the
//! tip term cancel, that is more than a written matrix's |S̃| |x|). The affine bound
//! (`affine`) is built from the same t and d and from the D² and F that L = fl(D² + A·F)
//! is formed from, so S_f differs from its exact S by L's own rounding alone (two
//! roundings an entry), within the 8u of the terms' moduli it allows for a written S̃:
//! the bound holds S_f − S̃′ as well, and at a point never written out the tracker's
//! argument is for S_f. (Only the products' finiteness check guards factors that did not
//! come from the system, as in the tests.)

use crate::spectral::kernels::{dot, mat_vec_into, wide_or_portable};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// From this many columns, S X is one general product: S's (or L's) columns are loaded
/// once for all the x, not once each (the last points' subspaces, 6 to 8 columns on the
/// bench path: 26.8 M of the classification's 526.7 M instructions less than one mat-vec
/// a column, session 23). Up to three columns, the crate's mat-vec kernel, which faer's
/// general product does not beat at that width for its set-up.
const PRODUCT_BLOCK: usize = 4;

/// S's factors at one point: L ((N + 1) square), the tip row t (N + 1 entries), 1 / t_N
/// and the load's diagonal d (all N + 1 nodes; the interior ones are read).
pub struct Factored<'a> {
    pub(super) lin: &'a Mat<f64>,
    pub(super) tip_row: &'a [f64],
    pub(super) inv: f64,
    pub(super) diag: Vec<f64>,
}

impl Factored<'_> {
    /// N − 1, S's size.
    pub fn dim(&self) -> usize {
        self.tip_row.len() - 2
    }

    /// Writes S into `s` ((N − 1) square); false where an entry (or one of L's clamp
    /// column, which the general elimination multiplies by zero) is not finite.
    pub fn write_into(&self, s: &mut Mat<f64>) -> bool {
        fill_interior(self, s) == 0.0
    }

    /// x̂ = (0, x, −(t_Iᵀx) / t_N) into `out` (N + 1 entries).
    fn lift(&self, x: &[f64], out: &mut [f64]) {
        let n = self.tip_row.len() - 1;
        out[0] = 0.0;
        out[1..n].copy_from_slice(x);
        out[n] = -(self.inv * dot(&self.tip_row[1..n], x));
    }

    /// S x for each x of `xs` (N − 1 entries each), the columns of one matrix. A value
    /// of L, t or d that is not finite makes a column's product non-finite in some row
    /// (∞·0 and NaN·0 are NaN, and every entry of L's rows 1..N − 1 and of d_I is
    /// multiplied by an entry of x̂ or x, t_I through x̂_N), so finite products of finite
    /// x prove the factors finite.
    fn products<'x>(&self, xs: impl ExactSizeIterator<Item = &'x [f64]>) -> Mat<f64> {
        let (m, k) = (self.dim(), xs.len());
        let n = m + 1;
        let d = &self.diag[1..n];
        let mut out = Mat::<f64>::zeros(m, k);
        if k >= PRODUCT_BLOCK {
            let mut lifted = Mat::<f64>::zeros(n + 1, k);
            for (j, x) in xs.enumerate() {
                self.lift(x, lifted.col_as_slice_mut(j));
            }
            let rows = self.lin.as_ref().subrows(1, m);
            matmul(out.as_mut(), Accum::Replace, rows, &lifted, 1.0, Par::Seq);
            for j in 0..k {
                let x = &lifted.col_as_slice(j)[1..n];
                add_diagonal(out.col_as_slice_mut(j), d, x);
            }
        } else {
            let (mut lifted, mut y) = (vec![0.0; n + 1], vec![0.0; n + 1]);
            for (j, x) in xs.enumerate() {
                self.lift(x, &mut lifted);
                mat_vec_into(self.lin, &lifted, &mut y);
                let o = out.col_as_slice_mut(j);
                o.copy_from_slice(&y[1..n]);
                add_diagonal(o, d, x);
            }
        }
        out
    }
}

/// o ← o + d ∘ x.
fn add_diagonal(o: &mut [f64], d: &[f64], x: &[f64]) {
    o.iter_mut()
        .zip(d)
        .zip(x)
        .for_each(|((o, d), x)| *o += d * x);
}

/// S at one point as the stability tracker holds it: written into `s`, or in factored
/// form with `s` storage that is written only when asked for (`matrix`). The products
/// come from the factored form wherever there is one, written or not, so that they do
/// not depend on which points happened to need the matrix.
pub(super) struct Interior<'a> {
    form: Option<Factored<'a>>,
    s: Mat<f64>,
    state: Written,
}

/// Whether `Interior::s` holds S.
#[derive(Clone, Copy, PartialEq)]
enum Written {
    Yes,
    /// Not yet (factored form only).
    Not,
    /// Tried, and a value was not finite.
    Refused,
}

/// `storage` if it is m × m, else a new m × m matrix.
pub(super) fn storage_for(m: usize, storage: Option<Mat<f64>>) -> Mat<f64> {
    match storage {
        Some(s) if s.nrows() == m && s.ncols() == m => s,
        _ => Mat::zeros(m, m),
    }
}

impl<'a> Interior<'a> {
    /// S already written into `s` (finite).
    pub(super) fn from_matrix(s: Mat<f64>) -> Self {
        Self {
            form: None,
            s,
            state: Written::Yes,
        }
    }

    /// S in factored form, `storage` (any size) kept for writing it out.
    pub(super) fn factored(form: Factored<'a>, storage: Option<Mat<f64>>) -> Self {
        let s = storage_for(form.dim(), storage);
        Self {
            form: Some(form),
            s,
            state: Written::Not,
        }
    }

    /// S's size.
    pub(super) fn dim(&self) -> usize {
        self.s.nrows()
    }

    /// S x for each x of `xs`, the columns of one matrix; `None` where a product is
    /// not finite (at a point in factored form, the only place where a value of S that
    /// is not finite shows before the matrix is written; with S written, a product that
    /// overflowed).
    pub(super) fn products<'x>(
        &self,
        xs: impl ExactSizeIterator<Item = &'x [f64]>,
    ) -> Option<Mat<f64>> {
        let out = match &self.form {
            Some(f) => f.products(xs),
            None => matrix_products(&self.s, xs),
        };
        let check: f64 = (0..out.ncols())
            .map(|j| zero_unless_not_finite(out.col_as_slice(j)))
            .sum();
        (check == 0.0).then_some(out)
    }

    /// The matrix S, written out first if it was not yet; `None` where a value is not
    /// finite (found once: a refused fill is not tried again).
    pub(super) fn matrix(&mut self) -> Option<&Mat<f64>> {
        if self.state == Written::Not
            && let Some(form) = &self.form
        {
            self.state = if form.write_into(&mut self.s) {
                Written::Yes
            } else {
                Written::Refused
            };
        }
        self.written_matrix()
    }

    /// The matrix S where it is written (`matrix` wrote it, or it was given written).
    pub(super) fn written_matrix(&self) -> Option<&Mat<f64>> {
        (self.state == Written::Yes).then_some(&self.s)
    }

    /// Whether S was given in factored form and `matrix` wrote it out.
    pub(super) fn written_lazily(&self) -> bool {
        self.form.is_some() && self.state == Written::Yes
    }

    /// The storage, written or not, for the next point.
    pub(super) fn into_storage(self) -> Mat<f64> {
        self.s
    }
}

/// S x for each x of `xs`, with S written out.
pub(super) fn matrix_products<'x>(
    s: &Mat<f64>,
    xs: impl ExactSizeIterator<Item = &'x [f64]>,
) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(s.nrows(), xs.len());
    if xs.len() >= PRODUCT_BLOCK {
        let x = matrix_of(s.ncols(), xs);
        matmul(out.as_mut(), Accum::Replace, s, &x, 1.0, Par::Seq);
    } else {
        for (j, x) in xs.enumerate() {
            mat_vec_into(s, x, out.col_as_slice_mut(j));
        }
    }
    out
}

/// The `rows` × (number of `cols`) matrix whose columns are `cols`.
pub(super) fn matrix_of<'a>(
    rows: usize,
    cols: impl ExactSizeIterator<Item = &'a [f64]>,
) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(rows, cols.len());
    for (j, c) in cols.enumerate() {
        out.col_as_slice_mut(j).copy_from_slice(c);
    }
    out
}

/// Writes `f` into `s`; returns 0 when every entry (and L's clamp column) is finite, NaN
/// otherwise. Compiled twice like the kernels, with no fused operations, so both copies
/// give the same bits. Column c is S[:, c] = L[1..N, c+1] − (t_{c+1}/t_N)·L[1..N, N],
/// with the load on the diagonal.
fn fill_interior(f: &Factored<'_>, s: &mut Mat<f64>) -> f64 {
    wide_or_portable!(fill_interior_wide, fill_interior_impl, f, s)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fill_interior_wide(f: &Factored<'_>, s: &mut Mat<f64>) -> f64 {
    fill_interior_impl(f, s)
}

#[inline(always)]
fn fill_interior_impl(f: &Factored<'_>, s: &mut Mat<f64>) -> f64 {
    let Factored {
        lin,
        tip_row,
        inv,
        ref diag,
    } = *f;
    let n = tip_row.len() - 1;
    let last = &lin.col_as_slice(n)[1..n];
    // v · 0 is NaN exactly when v is not finite: one product per entry checks them
    // all (the clamp column too, which the general elimination multiplies by zero)
    let mut check = zero_unless_not_finite(&lin.col_as_slice(0)[1..n]);
    for c in 0..n - 1 {
        let x1 = inv * tip_row[c + 1];
        let out = s.col_as_slice_mut(c);
        for ((o, &v), &l) in out.iter_mut().zip(&lin.col_as_slice(c + 1)[1..n]).zip(last) {
            *o = v - l * x1;
        }
        let i = c + 1;
        out[c] = (lin[(i, i)] + diag[i]) - last[c] * x1;
        check += zero_unless_not_finite(out);
    }
    check
}

/// Σ v·0 over `x`: 0 when every entry is finite, NaN otherwise, summed in four
/// independent lanes so that the loop vectorises (a single running sum is a chain of
/// dependent additions).
#[inline(always)]
fn zero_unless_not_finite(x: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            lanes[k] += c[k] * 0.0;
        }
    }
    for &v in chunks.remainder() {
        lanes[0] += v * 0.0;
    }
    lanes.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// L, t and d of size N + 1 with mixed signs and magnitudes (no structure the
    /// products could lean on).
    fn factors(n: usize) -> (Mat<f64>, Vec<f64>, Vec<f64>) {
        let lin = Mat::from_fn(n + 1, n + 1, |r, c| {
            (((r * 7 + c * 13) % 17) as f64 / 3.0 - 2.5) * 10f64.powi((r % 3) as i32)
        });
        let tip_row: Vec<f64> = (0..=n).map(|j| 0.3 + (j as f64 * 0.7).sin()).collect();
        let diag: Vec<f64> = (0..=n).map(|j| (j as f64).sqrt() - 1.5).collect();
        (lin, tip_row, diag)
    }

    /// Unit-ish columns with an exact zero in each (so that ∞·0 is met below).
    fn block(m: usize, k: usize) -> Vec<Vec<f64>> {
        (0..k)
            .map(|j| {
                (0..m)
                    .map(|i| {
                        if i == (3 * j) % m {
                            0.0
                        } else {
                            ((i * (j + 2)) as f64).cos()
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Products from the factors against S written out and multiplied entry by entry in
    /// a plain triple loop, for one to seven columns (the mat-vec route and the general
    /// product's): within 1e-14 of |S| |x| in every entry. Seen failing with t_Iᵀx's
    /// sign flipped in x̂, and with the load's diagonal left out of the general product.
    /// Once the tracker's `Interior` has written S out, its products are still the
    /// factors', to the bit, and its matrix is the fill's.
    #[test]
    fn products_from_the_factors_are_those_of_s_written_out() {
        let n = 37;
        let m = n - 1;
        let (lin, tip_row, diag) = factors(n);
        let form = Factored {
            lin: &lin,
            tip_row: &tip_row,
            inv: 1.0 / tip_row[n],
            diag,
        };
        let mut s = Mat::zeros(m, m);
        assert!(form.write_into(&mut s));
        for k in 1..=7 {
            let xs = block(m, k);
            let got = form.products(xs.iter().map(|x| &x[..]));
            for (j, x) in xs.iter().enumerate() {
                for r in 0..m {
                    let (mut sum, mut size) = (0.0, 0.0);
                    for c in 0..m {
                        sum += s[(r, c)] * x[c];
                        size += (s[(r, c)] * x[c]).abs();
                    }
                    let err = (got[(r, j)] - sum).abs();
                    assert!(
                        err <= 1e-14 * size,
                        "k = {k}: ({r}, {j}) off by {err:e} of {size}"
                    );
                }
            }
        }
        let mut held = Interior::factored(form, None);
        let xs = block(m, 5);
        let before = held.products(xs.iter().map(|x| &x[..])).unwrap();
        assert!(held.written_matrix().is_none() && !held.written_lazily());
        assert!(held.matrix() == Some(&s) && held.written_lazily());
        let after = held.products(xs.iter().map(|x| &x[..])).unwrap();
        let bits = |p: &Mat<f64>| {
            let cols = (0..p.ncols()).flat_map(|j| p.col_as_slice(j).to_vec());
            cols.map(f64::to_bits).collect::<Vec<_>>()
        };
        assert_eq!(bits(&before), bits(&after));
    }

    /// A value of L's interior rows (any column, the clamp's and the tip's included), of
    /// t_I or of d_I that is infinite or NaN makes the products from the factors `None`,
    /// for the mat-vec route and the general product, even where x's entry it meets is
    /// 0; the written matrix refuses the same values. Rows 0 and N of L, t_0 and d's
    /// ends are not part of S: there the products are unchanged. Seen failing with the
    /// finiteness check of the products left out.
    #[test]
    fn a_factor_that_is_not_finite_shows_in_the_products() {
        let n = 9;
        let m = n - 1;
        let (lin, tip_row, diag) = factors(n);
        let inv = 1.0 / tip_row[n];
        let clean = |lin: &Mat<f64>, tip: &[f64], d: &[f64], k: usize| {
            let form = Factored {
                lin,
                tip_row: tip,
                inv,
                diag: d.to_vec(),
            };
            let written = form.write_into(&mut Mat::zeros(m, m));
            let s = Interior::factored(form, None);
            let xs = block(m, k);
            (written, s.products(xs.iter().map(|x| &x[..])))
        };
        let expected: Vec<Mat<f64>> = [1, 5]
            .iter()
            .map(|&k| clean(&lin, &tip_row, &diag, k).1.unwrap())
            .collect();
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for (e, k) in [1, 5].into_iter().enumerate() {
                let check = |what: &str, lin: &Mat<f64>, tip: &[f64], d: &[f64], inside: bool| {
                    let (written, products) = clean(lin, tip, d, k);
                    if inside {
                        assert!(
                            products.is_none() && !written,
                            "{what} = {bad}, {k} columns"
                        );
                    } else {
                        assert!(written, "{what} = {bad}");
                        assert!(
                            products.as_ref() == Some(&expected[e]),
                            "{what} = {bad}, {k} columns"
                        );
                    }
                };
                for r in 0..=n {
                    for c in 0..=n {
                        let mut l = lin.clone();
                        l[(r, c)] = bad;
                        check(&format!("L({r}, {c})"), &l, &tip_row, &diag, r > 0 && r < n);
                    }
                }
                for i in 0..=n {
                    let mut t = tip_row.clone();
                    t[i] = bad;
                    // (t_N is J_BB's determinant: the system refuses it before S)
                    if i < n {
                        check(&format!("t_{i}"), &lin, &t, &diag, i > 0);
                    }
                    let mut d = diag.clone();
                    d[i] = bad;
                    check(&format!("d_{i}"), &lin, &tip_row, &d, i > 0 && i < n);
                }
            }
        }
    }

    /// The AVX2 copy of S's fill gives the same bits as the portable one (no fused
    /// operations in either), and both see a NaN.
    #[test]
    fn the_wide_and_portable_fills_of_s_give_the_same_bits() {
        let n = 37;
        let lin = Mat::from_fn(n + 1, n + 1, |r, c| {
            ((r * 7 + c * 13) % 17) as f64 / 3.0 - 2.5
        });
        let tip_row: Vec<f64> = (0..=n).map(|j| 0.3 + (j as f64 * 0.7).sin()).collect();
        let diag: Vec<f64> = (0..=n).map(|j| (j as f64).sqrt()).collect();
        let inv = 1.0 / tip_row[n];
        let (mut a, mut b) = (Mat::zeros(n - 1, n - 1), Mat::zeros(n - 1, n - 1));
        let fill = |lin| Factored {
            lin,
            tip_row: &tip_row,
            inv,
            diag: diag.clone(),
        };
        assert_eq!(fill_interior(&fill(&lin), &mut a), 0.0);
        assert_eq!(fill_interior_impl(&fill(&lin), &mut b), 0.0);
        for c in 0..n - 1 {
            for r in 0..n - 1 {
                assert_eq!(a[(r, c)].to_bits(), b[(r, c)].to_bits(), "({r}, {c})");
            }
        }
        let mut bad = lin.clone();
        bad[(5, 9)] = f64::NAN;
        assert!(fill_interior(&fill(&bad), &mut a).is_nan());
        assert!(fill_interior_impl(&fill(&bad), &mut b).is_nan());
    }

    /// The finiteness check over every length from 0 to 9 (empty, lanes only, tail
    /// only, both), each entry in turn made infinite or NaN.
    #[test]
    fn the_finiteness_check_sees_every_entry_in_the_lanes_and_the_tail() {
        for len in 0..10 {
            let x: Vec<f64> = (0..len).map(|i| 1e300 * (i as f64 - 3.5)).collect();
            assert_eq!(zero_unless_not_finite(&x), 0.0, "length {len}");
            for i in 0..len {
                for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                    let mut y = x.clone();
                    y[i] = bad;
                    assert!(zero_unless_not_finite(&y).is_nan(), "{bad} at {i} of {len}");
                }
            }
        }
    }
}
