//! The LU factorisation with partial pivoting for the solver's small dense systems
//! (up to `SMALL_LU` rows), compiled twice like the other kernels (AVX2 + FMA picked at
//! run time, portable otherwise).
//!
//! Right-looking, four pivots at a time: a panel of four columns is copied out and
//! factored by rank-1 steps (its row interchanges applied to the whole matrix as they
//! are chosen), then every later column gets its four U entries (a 4 × 4 unit lower
//! triangle) and one pass over the rows below them with the panel's four columns — a
//! rank-4 update that reads and writes each trailing column once per four pivots.
//! Measured on this project's machine (factor only, the same process, best of nine):
//! 1.26–1.45 × faster than faer's recursive factorisation at 63–65 rows, where faer
//! spends much of its time in set-up and dispatch, 1.06–1.16 × at 129, even at 161;
//! above that faer's cache blocking wins, and it is used there.

use super::kernels::{add_four_columns, madd, over};
use faer::Mat;

/// Matrices up to this many rows are factored here, larger ones by faer.
pub const SMALL_LU: usize = 160;

/// Factors `a` in place as P A = L U (L unit lower below the diagonal, U on and above
/// it; row i of P A is row `perm[i]` of A, and `perm_inv` is its inverse) with partial
/// pivoting (the largest magnitude in the column, the first of equals). Returns the
/// number of row interchanges (the parity of P). A zero pivot leaves its column of L
/// unscaled; the factorisation is then singular, as U's diagonal shows. `panel` is
/// working storage (resized to 4 columns).
pub fn lu_factor(
    a: &mut Mat<f64>,
    perm: &mut [usize],
    perm_inv: &mut [usize],
    panel: &mut Vec<f64>,
) -> usize {
    let n = a.nrows();
    assert!(
        a.ncols() == n && perm.len() == n && perm_inv.len() == n,
        "lu_factor: {}×{} matrix, {} and {} permutation entries",
        a.nrows(),
        a.ncols(),
        perm.len(),
        perm_inv.len()
    );
    panel.resize(4 * n, 0.0);
    #[cfg(target_arch = "x86_64")]
    if super::kernels::wide() {
        // SAFETY: the CPU was just found to support AVX2 and FMA.
        return unsafe { wide(a, perm, perm_inv, panel) };
    }
    lu_factor_impl::<false>(a, perm, perm_inv, panel)
}

/// `lu_factor`'s portable copy, for tests on machines where the wide one runs.
#[cfg(test)]
pub(crate) fn lu_factor_portable(
    a: &mut Mat<f64>,
    perm: &mut [usize],
    perm_inv: &mut [usize],
    panel: &mut Vec<f64>,
) -> usize {
    panel.resize(4 * a.nrows(), 0.0);
    lu_factor_impl::<false>(a, perm, perm_inv, panel)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn wide(a: &mut Mat<f64>, perm: &mut [usize], perm_inv: &mut [usize], panel: &mut [f64]) -> usize {
    lu_factor_impl::<true>(a, perm, perm_inv, panel)
}

#[inline(always)]
fn lu_factor_impl<const FMA: bool>(
    a: &mut Mat<f64>,
    perm: &mut [usize],
    perm_inv: &mut [usize],
    panel: &mut [f64],
) -> usize {
    let n = a.nrows();
    // pivots[t]: the row interchanged with row t at step t (LAPACK's ipiv)
    let pivots = perm_inv;
    let mut swaps = 0;
    let mut k = 0;
    while k < n {
        let w = (n - k).min(4);
        for s in 0..w {
            panel[s * n..(s + 1) * n].copy_from_slice(a.col_as_slice(k + s));
        }
        for t in 0..w {
            let row = k + t;
            let (head, tail) = panel.split_at_mut((t + 1) * n);
            let (before, ct) = head.split_at_mut(t * n);
            // the largest magnitude from the diagonal down (the first of equals)
            let mut p = row;
            let mut best = ct[row].abs();
            for (i, v) in ct.iter().enumerate().skip(row + 1) {
                if v.abs() > best {
                    best = v.abs();
                    p = i;
                }
            }
            pivots[row] = p;
            if p != row {
                swaps += 1;
                ct.swap(row, p);
                before.chunks_exact_mut(n).for_each(|c| c.swap(row, p));
                tail[..(w - t - 1) * n]
                    .chunks_exact_mut(n)
                    .for_each(|c| c.swap(row, p));
                // the columns outside the panel: one strided pass on each side
                let (left, right) = a.as_mut().split_at_col_mut(k);
                faer::perm::swap_rows_idx(left, row, p);
                faer::perm::swap_rows_idx(right.subcols_mut(w, n - k - w), row, p);
            }
            let d = ct[row];
            if d != 0.0 {
                ct[row + 1..].iter_mut().for_each(|v| *v = over(*v, d));
            }
            let l = &ct[row + 1..];
            for cj in tail[..(w - t - 1) * n].chunks_exact_mut(n) {
                let x = -cj[row];
                for (y, &v) in cj[row + 1..].iter_mut().zip(l) {
                    *y = madd::<FMA>(v, x, *y);
                }
            }
        }
        for s in 0..w {
            a.col_as_slice_mut(k + s)
                .copy_from_slice(&panel[s * n..(s + 1) * n]);
        }
        if w == 4 {
            // (w < 4 only in the last panel, with no columns after it)
            let (l0, rest) = panel.split_at(n);
            let (l1, rest) = rest.split_at(n);
            let (l2, l3) = rest.split_at(n);
            let l = [l0, l1, l2, l3];
            let from = k + 4;
            for j in from..n {
                let c = a.col_as_slice_mut(j);
                let x = upper::<FMA>(&l, k, c);
                let below = [&l0[from..], &l1[from..], &l2[from..], &l3[from..]];
                add_four_columns::<FMA>(&mut c[from..], below, x);
            }
        }
        k += w;
    }
    // the interchanges as one permutation: row i of P A is row perm[i] of A
    perm.iter_mut().enumerate().for_each(|(i, v)| *v = i);
    for (t, &p) in pivots.iter().enumerate() {
        perm.swap(t, p);
    }
    for (i, &p) in perm.iter().enumerate() {
        pivots[p] = i;
    }
    swaps
}

/// A trailing column's four U entries (rows k..k + 4: the panel's unit lower triangle
/// solved), written back; returns them negated, as the multipliers of the update below.
#[inline(always)]
fn upper<const FMA: bool>(l: &[&[f64]; 4], k: usize, c: &mut [f64]) -> [f64; 4] {
    let u0 = c[k];
    let u1 = madd::<FMA>(-l[0][k + 1], u0, c[k + 1]);
    let u2 = madd::<FMA>(-l[1][k + 2], u1, madd::<FMA>(-l[0][k + 2], u0, c[k + 2]));
    let u3 = madd::<FMA>(
        -l[2][k + 3],
        u2,
        madd::<FMA>(-l[1][k + 3], u1, madd::<FMA>(-l[0][k + 3], u0, c[k + 3])),
    );
    c[k + 1] = u1;
    c[k + 2] = u2;
    c[k + 3] = u3;
    [-u0, -u1, -u2, -u3]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible matrix with entries in [−1, 1) (a linear congruential sequence).
    fn random(n: usize, seed: u64) -> Mat<f64> {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        Mat::from_fn(n, n, |_, _| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
    }

    /// max |(P A − L U)_ij| / max |A_ij|, with L U multiplied out in plain sums.
    fn defect(a: &Mat<f64>, lu: &Mat<f64>, perm: &[usize]) -> f64 {
        let n = a.nrows();
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..=i.min(j) {
                    let l = if k == i { 1.0 } else { lu[(i, k)] };
                    s += l * lu[(k, j)];
                }
                worst = worst.max((s - a[(perm[i], j)]).abs());
                scale = scale.max(a[(i, j)].abs());
            }
        }
        worst / scale
    }

    #[test]
    fn both_copies_factor_with_rounding_defects_and_faers_determinant() {
        for n in (1..=20).chain([31, 63, 64, 65, 66, 67, 129, 130, SMALL_LU]) {
            let a = random(n, n as u64);
            let faer_lu = a.as_ref().partial_piv_lu();
            let faer_det = a.as_ref().determinant();
            for wide in [true, false] {
                let mut lu = a.clone();
                let (mut perm, mut inv, mut panel) = (vec![0; n], vec![0; n], Vec::new());
                let swaps = if wide {
                    lu_factor(&mut lu, &mut perm, &mut inv, &mut panel)
                } else {
                    lu_factor_portable(&mut lu, &mut perm, &mut inv, &mut panel)
                };
                let d = defect(&a, &lu, &perm);
                assert!(d < 1e-15 * n as f64, "n = {n}, wide {wide}: defect {d:e}");
                for (i, &p) in perm.iter().enumerate() {
                    assert_eq!(inv[p], i, "n = {n}: perm_inv is not perm's inverse");
                }
                // the same pivots as faer's partial pivoting, and the same determinant
                let faer_perm: Vec<usize> = faer_lu.P().arrays().0.to_vec();
                assert_eq!(perm, faer_perm, "n = {n}, wide {wide}: pivots differ");
                let sign = if swaps % 2 == 0 { 1.0 } else { -1.0 };
                let det: f64 = sign * (0..n).map(|i| lu[(i, i)]).product::<f64>();
                assert!(
                    (det - faer_det).abs() <= 1e-12 * faer_det.abs(),
                    "n = {n}: det {det:e} against faer's {faer_det:e}"
                );
            }
        }
    }

    #[test]
    fn pivots_are_exact_on_a_permutation_and_a_zero_pivot_shows_on_the_diagonal() {
        // a cyclic permutation: every step interchanges, and L U is exact
        let n = 9;
        let a = Mat::from_fn(n, n, |i, j| f64::from(u8::from((i + 1) % n == j)) * 2.0);
        let mut lu = a.clone();
        let (mut perm, mut inv, mut panel) = (vec![0; n], vec![0; n], Vec::new());
        lu_factor(&mut lu, &mut perm, &mut inv, &mut panel);
        assert_eq!(defect(&a, &lu, &perm), 0.0);
        assert!((0..n).all(|i| lu[(i, i)] == 2.0));
        // a zero column in the second panel: its pivot is zero, nothing becomes NaN, and
        // P A = L U still holds
        let mut b = random(9, 3);
        (0..9).for_each(|i| b[(i, 5)] = 0.0);
        let mut lu = b.clone();
        lu_factor(&mut lu, &mut perm, &mut inv, &mut panel);
        assert_eq!(lu[(5, 5)], 0.0);
        assert!((0..9).all(|i| (0..9).all(|j| lu[(i, j)].is_finite())));
        assert!(defect(&b, &lu, &perm) < 1e-15);
        // equal magnitudes: the first of them is the pivot (no interchange)
        let mut c = Mat::from_fn(3, 3, |i, j| {
            if j == 0 {
                [1.0, -1.0, 1.0][i]
            } else {
                (i + 2 * j) as f64
            }
        });
        let (mut perm, mut inv) = (vec![0; 3], vec![0; 3]);
        lu_factor(&mut c, &mut perm, &mut inv, &mut panel);
        assert_eq!(perm[0], 0);
    }
}
