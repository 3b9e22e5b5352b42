//! A perturbation measured in the eigenbasis of a reference matrix: an upper bound of
//! ‖U⁻¹ E U‖₂ from an approximate inverse W of U, every rounding error of the products
//! accounted for. The stability tracker's Bauer–Fike discs use it at an anchor in place
//! of κ₂(U)·‖E‖₂, which it never exceeds by more than rounding and is usually well below.
//!
//! With P = W U (so U⁻¹ = P⁻¹ W when ‖I − P‖₂ ≤ ρ < 1): ‖U⁻¹ E U‖₂ ≤ ‖W E U‖₂ / (1 − ρ).
//! A product of length-m dot products is within γ_m |A||B| of the exact one entry by
//! entry (γ_m = m u / (1 − m u), u the unit roundoff), whose Frobenius norm is at most
//! γ_m ‖A‖_F ‖B‖_F; the difference S − S_ref is within u of exact entry by entry.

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

impl Eigenbasis {
    /// An upper bound of ‖U⁻¹ (A − B) U‖₂, `None` where U cannot be inverted well
    /// enough (or the bound is not finite).
    pub(super) fn similar_norm_bound(&mut self, a: &Mat<f64>, b: &Mat<f64>) -> Option<f64> {
        *self = match std::mem::replace(self, Self::Unusable) {
            Self::Vectors(u) => Inverse::of(u).map_or(Self::Unusable, Self::Inverted),
            kept => kept,
        };
        match self {
            Self::Inverted(inverse) => inverse.similar_norm_bound(a, b),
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

    /// An upper bound of ‖U⁻¹ (A − B) U‖₂ (`None` if not finite).
    fn similar_norm_bound(&self, a: &Mat<f64>, b: &Mat<f64>) -> Option<f64> {
        let m = self.u.nrows();
        let d = a - b;
        let x = product(&d, &self.u);
        let y = product(&self.w, &x);
        let g = gamma(m);
        // ‖W (D U) − fl(W fl(D U))‖_F, and W δ U for the subtraction's error δ (|δ| ≤ u|D|
        // up to a factor 1 + u, covered by taking 2u)
        let rounding =
            self.w_fro * (g * x.norm_l2() + (g + f64::EPSILON) * d.norm_l2() * self.u_fro);
        let bound = self.scale * (1.01 * norm2_bound(&y, None) + rounding);
        bound.is_finite().then_some(bound)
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

    /// U = H D (H a Householder reflection that nearly swaps the first and last unit
    /// vectors, D from 1 to 10), so that U⁻¹ = D⁻¹ H and Uᵀ = D H in closed form and
    /// κ₂(U) = 10; S = S_ref + a bᵀ, where U⁻¹ a bᵀ U = (D⁻¹ H a)(D H b)ᵀ has (rank one)
    /// the product of the two vectors' norms as its 2-norm. Returns U, U⁻¹, S_ref, S,
    /// that norm and κ₂(U)·‖a bᵀ‖₂.
    fn rank_one_case() -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, f64, f64) {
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
        let exact = norm(&left) * norm(&right);
        (u, u_inv, s_ref, s, exact, 10.0 * norm(&a) * norm(&b))
    }

    #[test]
    fn a_rank_one_perturbation_is_bounded_to_one_percent_in_the_eigenbasis() {
        let (u, _, s_ref, s, exact, plain) = rank_one_case();
        let mut basis = Eigenbasis::Vectors(u);
        let bound = basis.similar_norm_bound(&s, &s_ref).unwrap();
        assert!(matches!(basis, Eigenbasis::Inverted(_)));
        // the inverse is kept for the next anchor, which gets the same bound
        assert_eq!(basis.similar_norm_bound(&s, &s_ref), Some(bound));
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
        let (u, u_inv, s_ref, s, exact, _) = rank_one_case();
        let rough = Inverse::from_parts(u.clone(), &u_inv * 0.7).expect("ρ = 0.3");
        let bound = rough.similar_norm_bound(&s, &s_ref).unwrap();
        assert!(
            bound >= exact && bound <= 1.015 * exact,
            "{bound} against {exact}"
        );
        // W = 0.4 U⁻¹: ρ = 0.6, not below one half
        assert!(Inverse::from_parts(u, &u_inv * 0.4).is_none());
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
        assert!(basis.similar_norm_bound(&s, &s).is_none());
        assert!(matches!(basis, Eigenbasis::Unusable));
    }
}
