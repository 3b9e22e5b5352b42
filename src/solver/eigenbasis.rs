//! A perturbation measured in the eigenbasis of a reference matrix: upper bounds of
//! ‖U⁻¹ E U‖₂ and of the 2-norms of its four blocks (rows and columns split into the
//! followed eigenvalues' coordinates and the others'), from an approximate inverse W of
//! U, every rounding error of the products accounted for. The stability tracker's
//! discs use them at an anchor in place of κ₂(U)·‖E‖₂, which the whole never exceeds
//! by more than rounding and is usually well below.
//!
//! With P = W U (so U⁻¹ = P⁻¹ W when ‖I − P‖₂ ≤ ρ < 1): U⁻¹ E U = (I + Δ) Z for
//! Z = W E U and ‖Δ‖₂ ≤ ρ / (1 − ρ), so ‖U⁻¹ E U‖₂ ≤ ‖Z‖₂ / (1 − ρ) and each block is
//! within ρ / (1 − ρ) · ‖Z‖₂ of Z's. A product of length-m dot products is within
//! γ_m |A||B| of the exact one entry by entry (γ_m = m u / (1 − m u), u the unit
//! roundoff), whose Frobenius norm is at most γ_m ‖A‖_F ‖B‖_F and bounds every block's
//! error too; the difference S − S_ref is within u of exact entry by entry.

use super::dense::Lu;
use super::tracking::norm2_bound;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// γ_m = m u / (1 − m u): the relative rounding bound of a length-m dot product.
pub(super) fn gamma(m: usize) -> f64 {
    let mu = m as f64 * (f64::EPSILON / 2.0);
    mu / (1.0 - mu)
}

/// a · b (faer's product, sequential).
fn product(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, 1.0, Par::Seq);
    c
}

/// A reference's eigenvectors U, inverted at the first call that needs the bound (it
/// costs about as much as two products, and most references never need it).
pub(super) enum Eigenbasis {
    Vectors(Mat<f64>),
    Inverted(Inverse),
    /// U is too ill-conditioned for an approximate inverse to be shown good.
    Unusable,
}

/// Upper bounds of the 2-norms of Y = U⁻¹ E U and of its blocks, the index set I being
/// the followed eigenvalues' columns of U (rows of U⁻¹) and J the rest: Y_II, Y_IJ (rows
/// I, columns J), Y_JI and Y_JJ. An empty block has norm 0.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub(super) struct Split {
    pub whole: f64,
    pub ii: f64,
    pub ij: f64,
    pub ji: f64,
    pub jj: f64,
}

impl Split {
    /// Every block and the whole `x` larger: the bounds for Y + X with ‖X‖₂ ≤ x.
    pub fn grown(&self, x: f64) -> Self {
        Self {
            whole: self.whole + x,
            ii: self.ii + x,
            ij: self.ij + x,
            ji: self.ji + x,
            jj: self.jj + x,
        }
    }

    /// Every bound times `k`.
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            whole: k * self.whole,
            ii: k * self.ii,
            ij: k * self.ij,
            ji: k * self.ji,
            jj: k * self.jj,
        }
    }
}

impl Eigenbasis {
    /// The bounds of U⁻¹ (A − B) U split at the columns `watched` of U, `None` where U
    /// cannot be inverted well enough (or a bound is not finite).
    pub(super) fn similar_split(
        &mut self,
        a: &Mat<f64>,
        b: &Mat<f64>,
        watched: &[usize],
    ) -> Option<Split> {
        *self = match std::mem::replace(self, Self::Unusable) {
            Self::Vectors(u) => Inverse::of(u).map_or(Self::Unusable, Self::Inverted),
            kept => kept,
        };
        match self {
            Self::Inverted(inverse) => inverse.similar_split(a, b, watched),
            _ => None,
        }
    }
}

/// W ≈ U⁻¹ with U and what the bound needs of them.
pub(super) struct Inverse {
    u: Mat<f64>,
    w: Mat<f64>,
    /// ‖U‖_F and ‖W‖_F.
    u_fro: f64,
    w_fro: f64,
    /// 1 / (1 − ρ) for ρ ≥ ‖I − W U‖₂.
    scale: f64,
}

impl Inverse {
    /// W from U's LU, one solve per unit vector; `None` where U is singular to working
    /// precision or ‖I − W U‖₂ is not shown below one half.
    fn of(u: Mat<f64>) -> Option<Self> {
        let m = u.nrows();
        let mut lu = Lu::new(u.as_ref());
        if lu.is_singular() {
            return None;
        }
        let mut w = Mat::<f64>::zeros(m, m);
        for j in 0..m {
            let col = w.col_as_slice_mut(j);
            col[j] = 1.0;
            lu.solve_in_place(col);
        }
        Self::from_parts(u, w)
    }

    /// Any W as U's approximate inverse, `None` unless ‖I − W U‖₂ is shown below one half
    /// (the bound holds for any such W; a better one only makes it tighter).
    fn from_parts(u: Mat<f64>, w: Mat<f64>) -> Option<Self> {
        let m = u.nrows();
        let (u_fro, w_fro) = (u.norm_l2(), w.norm_l2());
        let mut r = product(&w, &u);
        (0..m).for_each(|i| r[(i, i)] -= 1.0);
        // 1 % for the rounding of the norm bound's own sums and the diagonal's subtraction
        let rho = 1.01 * norm2_bound(&r, None) + gamma(m) * w_fro * u_fro;
        (rho.is_finite() && rho < 0.5).then(|| Self {
            u,
            w,
            u_fro,
            w_fro,
            scale: 1.0 / (1.0 - rho),
        })
    }

    /// `Eigenbasis::similar_split` with this inverse.
    fn similar_split(&self, a: &Mat<f64>, b: &Mat<f64>, watched: &[usize]) -> Option<Split> {
        let m = self.u.nrows();
        let d = a - b;
        let x = product(&d, &self.u);
        let y = product(&self.w, &x);
        let g = gamma(m);
        // ‖W (D U) − fl(W fl(D U))‖_F, and W δ U for the subtraction's error δ (|δ| ≤ u|D|
        // up to a factor 1 + u, covered by taking 2u): it bounds every block's error too
        let rounding =
            self.w_fro * (g * x.norm_l2() + (g + f64::EPSILON) * d.norm_l2() * self.u_fro);
        // ‖Z‖₂ for the exact Z = W D U, and what (I + Δ) Z adds to any block of Z
        let z = 1.01 * norm2_bound(&y, None) + rounding;
        let spill = (self.scale - 1.0) * z;
        let others: Vec<usize> = (0..m).filter(|i| !watched.contains(i)).collect();
        let block = |rows: &[usize], cols: &[usize]| {
            if rows.is_empty() || cols.is_empty() {
                return 0.0;
            }
            let part = Mat::from_fn(rows.len(), cols.len(), |r, c| y[(rows[r], cols[c])]);
            1.01 * norm2_bound(&part, None) + rounding + spill
        };
        let split = Split {
            whole: self.scale * z,
            ii: block(watched, watched),
            ij: block(watched, &others),
            ji: block(&others, watched),
            jj: block(&others, &others),
        };
        let finite = [split.whole, split.ii, split.ij, split.ji, split.jj]
            .iter()
            .all(|v| v.is_finite());
        finite.then_some(split)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x − 2 (v·x) v for a unit v.
    fn reflect(v: &[f64], x: &[f64]) -> Vec<f64> {
        let t = 2.0 * v.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        x.iter().zip(v).map(|(xi, vi)| xi - t * vi).collect()
    }

    fn norm(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// U, U⁻¹, S_ref, S, the two vectors of U⁻¹ (S − S_ref) U and κ₂(U)·‖S − S_ref‖₂.
    type RankOne = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, [Vec<f64>; 2], f64);

    /// U = H D (H a Householder reflection that nearly swaps the first and last unit
    /// vectors, D from 1 to 10), so that U⁻¹ = D⁻¹ H and Uᵀ = D H in closed form and
    /// κ₂(U) = 10; S = S_ref + a bᵀ, where U⁻¹ a bᵀ U = (D⁻¹ H a)(D H b)ᵀ has (rank one)
    /// the product of the two vectors' norms as its 2-norm, and each block the product
    /// of the parts' norms. Returns U, U⁻¹, S_ref, S, the two vectors D⁻¹ H a and D H b
    /// and κ₂(U)·‖a bᵀ‖₂.
    fn rank_one_case() -> RankOne {
        let m = 40;
        let raw: Vec<f64> = (0..m)
            .map(|i| f64::from(u8::from(i == 0 || i == m - 1)) + 0.1 * ((i * 7 + 3) % 11) as f64)
            .collect();
        let v: Vec<f64> = raw.iter().map(|x| x / norm(&raw)).collect();
        let d: Vec<f64> = (0..m)
            .map(|i| 1.0 + 9.0 * i as f64 / (m - 1) as f64)
            .collect();
        let h = |r: usize, c: usize| f64::from(u8::from(r == c)) - 2.0 * v[r] * v[c];
        let u = Mat::from_fn(m, m, |r, c| h(r, c) * d[c]);
        let u_inv = Mat::from_fn(m, m, |r, c| h(r, c) / d[r]);
        let a: Vec<f64> = (0..m)
            .map(|i| 0.2 * (0.3 * i as f64).sin() + f64::from(u8::from(i == 0)))
            .collect();
        let b: Vec<f64> = (0..m)
            .map(|i| 0.2 * (0.7 * i as f64).cos() + f64::from(u8::from(i == m - 1)))
            .collect();
        let s_ref = Mat::from_fn(m, m, |r, c| ((r * 3 + c * 5) % 7) as f64 - 3.0);
        let s = Mat::from_fn(m, m, |r, c| s_ref[(r, c)] + a[r] * b[c]);
        let left: Vec<f64> = reflect(&v, &a)
            .iter()
            .zip(&d)
            .map(|(x, di)| x / di)
            .collect();
        let right: Vec<f64> = reflect(&v, &b)
            .iter()
            .zip(&d)
            .map(|(x, di)| x * di)
            .collect();
        (
            u,
            u_inv,
            s_ref,
            s,
            [left, right],
            10.0 * norm(&a) * norm(&b),
        )
    }

    /// ‖x_rows‖ ‖y_cols‖: the 2-norm of the block (rows, cols) of x yᵀ.
    fn block_norm(xy: &[Vec<f64>; 2], rows: &[usize], cols: &[usize]) -> f64 {
        let part = |v: &[f64], at: &[usize]| at.iter().map(|&i| v[i] * v[i]).sum::<f64>().sqrt();
        part(&xy[0], rows) * part(&xy[1], cols)
    }

    #[test]
    fn a_rank_one_perturbation_is_bounded_to_one_percent_in_the_eigenbasis() {
        let (u, _, s_ref, s, xy, plain) = rank_one_case();
        let m = u.nrows();
        let exact = norm(&xy[0]) * norm(&xy[1]);
        let watched = [0, 5, 6];
        let mut basis = Eigenbasis::Vectors(u);
        let split = basis.similar_split(&s, &s_ref, &watched).unwrap();
        let bound = split.whole;
        assert!(matches!(basis, Eigenbasis::Inverted(_)));
        // the inverse is kept for the next anchor, which gets the same bounds
        assert_eq!(basis.similar_split(&s, &s_ref, &watched), Some(split));
        // each block against its closed form, to the same 1 % (blocks taken from the
        // wrong side of U⁻¹ E U, or I and J swapped, are off by factors: seen failing)
        let others: Vec<usize> = (0..m).filter(|i| !watched.contains(i)).collect();
        for (got, rows, cols) in [
            (split.ii, &watched[..], &watched[..]),
            (split.ij, &watched[..], &others[..]),
            (split.ji, &others[..], &watched[..]),
            (split.jj, &others[..], &others[..]),
        ] {
            let want = block_norm(&xy, rows, cols);
            assert!(
                got >= want && got <= 1.0101 * want + 1e-12 * exact,
                "{got} against {want}"
            );
        }
        // the blocks differ by far here: the rows of the columns asked for carry most of
        // it and the others' rows little, as along the bench path
        assert!(split.ji < 0.05 * split.ij, "{split:?}");
        // an upper bound, and no looser than the 1 % the norm bound's sums are given
        // (with the swap, Uᵀ for U⁻¹ gives 9.66 against 7.85: seen failing)
        assert!(
            bound >= exact && bound <= 1.0101 * exact,
            "{bound} against {exact}"
        );
        // well below κ₂(U)·‖E‖₂ here
        assert!(bound < 0.5 * plain, "{bound} against {plain}");
    }

    #[test]
    fn a_rough_inverse_is_paid_for_by_the_factor_and_a_poor_one_refused() {
        // W = 0.7 U⁻¹: ‖I − W U‖₂ = 0.3, so ‖W E U‖₂ is 0.7 of the exact norm and the
        // factor 1 / (1 − ρ) must bring it back (without it: 0.707 of it); ρ itself is
        // bounded with 1 % to spare, so the bound is 1.01 · 0.7 / (1 − 0.303) of it
        // (each block gains 0.3 / 0.7 of the whole's bound for Δ Z)
        let (u, u_inv, s_ref, s, xy, _) = rank_one_case();
        let exact = norm(&xy[0]) * norm(&xy[1]);
        let rough = Inverse::from_parts(u.clone(), &u_inv * 0.7).expect("ρ = 0.3");
        let split = rough.similar_split(&s, &s_ref, &[1, 2]).unwrap();
        let bound = split.whole;
        assert!(
            bound >= exact && bound <= 1.015 * exact,
            "{bound} against {exact}"
        );
        let others: Vec<usize> = (0..u.nrows()).filter(|i| ![1, 2].contains(i)).collect();
        let want = block_norm(&xy, &others, &[1, 2]);
        assert!(
            split.ji >= want && split.ji <= 0.71 * want + 0.31 * exact,
            "{} against {want}",
            split.ji
        );
        // W = 0.4 U⁻¹: ρ = 0.6, not below one half
        assert!(Inverse::from_parts(u, &u_inv * 0.4).is_none());
    }

    /// W = (I + N) U⁻¹ with N coupling the others' coordinates into the followed ones so
    /// that Z = W E U has a zero followed block while U⁻¹ E U's is not: only the whole's
    /// spill, ρ/(1 − ρ)·‖Z‖₂, can bring that block's bound back up to its true norm (seen
    /// failing with the spill taken from the block's own ‖Z_II‖, which leaves it at
    /// rounding; the scalar W of the test above passes that too).
    #[test]
    fn a_block_the_rough_inverse_cancels_is_bounded_through_the_whole() {
        let (u, u_inv, s_ref, s, xy, _) = rank_one_case();
        let m = u.nrows();
        // the pair of coordinates with the largest ‖x_I‖‖y_I‖ among those with
        // ‖x_I‖ ≤ 0.4 ‖x_J‖ (so that ρ = ‖N‖₂ stays below one half)
        let (x, y) = (&xy[0], &xy[1]);
        let total: f64 = x.iter().map(|v| v * v).sum();
        let mut best = (0.0, [0, 1]);
        for i in 0..m {
            for j in i + 1..m {
                let xi2 = x[i] * x[i] + x[j] * x[j];
                let size = xi2.sqrt() * (y[i] * y[i] + y[j] * y[j]).sqrt();
                if xi2 <= 0.16 * (total - xi2) && size > best.0 {
                    best = (size, [i, j]);
                }
            }
        }
        let watched = best.1;
        let others: Vec<usize> = (0..m).filter(|i| !watched.contains(i)).collect();
        // N x = −x on the followed rows: (x + N x)_I = 0, so Z_II = 0 exactly in exact
        // arithmetic, and ‖N‖₂ = ‖x_I‖ / ‖x_J‖
        let xj2: f64 = others.iter().map(|&j| x[j] * x[j]).sum();
        let mut n = Mat::<f64>::zeros(m, m);
        for &i in &watched {
            for &j in &others {
                n[(i, j)] = -x[i] * x[j] / xj2;
            }
        }
        let w = &(Mat::<f64>::identity(m, m) + &n) * &u_inv;
        let rough = Inverse::from_parts(u.clone(), w).expect("‖N‖₂ below one half");
        let split = rough.similar_split(&s, &s_ref, &watched).unwrap();
        let want = block_norm(&xy, &watched, &watched);
        assert!(
            want > 0.05 * norm(x) * norm(y),
            "{want} of {}",
            norm(x) * norm(y)
        );
        assert!(split.ii >= want, "{} against {want}", split.ii);
        for (got, rows, cols) in [
            (split.ij, &watched[..], &others[..]),
            (split.ji, &others[..], &watched[..]),
            (split.jj, &others[..], &others[..]),
        ] {
            assert!(got >= block_norm(&xy, rows, cols), "{got}");
        }
    }

    #[test]
    fn a_singular_basis_gives_no_inverse() {
        let m = 6;
        let mut u = Mat::from_fn(m, m, |r, c| if r == c { 2.0 } else { 0.1 * (r + c) as f64 });
        for r in 0..m {
            u[(r, 4)] = u[(r, 1)];
        }
        let s = Mat::<f64>::identity(m, m);
        let mut basis = Eigenbasis::Vectors(u);
        assert!(basis.similar_split(&s, &s, &[0]).is_none());
        assert!(matches!(basis, Eigenbasis::Unusable));
    }
}
