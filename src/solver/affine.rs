//! The interior operator S of one operator's systems as C₀ + A·C₁ + diag(q sin θ): with
//! the paper's tip condition (θ′(1) = 0, a tip row t that does not depend on A) and no
//! contact, S = L_II + diag − L_I,N t_Iᵀ / t_N with L = D² + A·F, so the difference of two
//! points' S is ΔA·C₁ + diag(Δd). The stability tracker bounds ‖S − S′‖₂ at every point;
//! from this form it costs O(N) instead of a pass over both matrices.
//!
//! The bound is for the matrices `System::interior_operator_into` writes, rounding
//! included: each entry of those is within 8u of the exact affine form's terms' moduli
//! (u the unit roundoff; L's entries carry at most two roundings, the quotient t_c / t_N
//! two, the product and the subtraction one each, the diagonal's addition of the load
//! one more), and C₁ as computed here is within as much of the exact one, so Frobenius
//! norms of the moduli bound both errors. The norms' own sums are given γ of their
//! length to spare (at least 1e-12).

use super::eigenbasis::gamma;
use super::operator::Operator;
use faer::Mat;
use std::sync::Arc;

/// What the bound needs of C₁ = F_II − F_I,N t_Iᵀ / t_N, and the rounding allowances.
#[derive(Debug)]
pub struct AffineShape {
    /// ‖C̃₁‖_F² of the computed C̃₁ (with its sum's rounding to spare).
    c1_fro2: f64,
    /// C̃₁'s diagonal.
    c1_diag: Vec<f64>,
    /// ‖C̃₁‖₁ and ‖C̃₁‖∞ (likewise).
    c1_one: f64,
    c1_inf: f64,
    /// 8u of the moduli of C₁'s terms in Frobenius norm: a bound of ‖C₁ − C̃₁‖_F, and
    /// of what F's part of a written S̃ adds to its rounding per unit of |A|.
    f_err: f64,
    /// ‖S̃ − S‖_F ≤ `d2_err` + |A|·`f_err` + 8u‖d‖₂ for the written S̃ and the exact S.
    d2_err: f64,
}

/// One point's S in the affine form: the shape it shares with every point of its
/// operator, whether the global regime set the gain to 0, the gain and the interior
/// load diagonal.
#[derive(Debug, Clone)]
pub struct AffinePoint {
    shape: Arc<AffineShape>,
    global: bool,
    a: f64,
    diag: Vec<f64>,
}

const U: f64 = f64::EPSILON / 2.0;

impl AffineShape {
    /// The shape for `op` with the tip row `tip` (length N + 1, t_N ≠ 0).
    pub fn of(op: &Operator, tip: &[f64]) -> Self {
        let n = tip.len() - 1;
        let (d2, f) = (op.grid.d2(), &op.feedback);
        let inv = 1.0 / tip[n];
        let m = n - 1;
        // interior rows and columns 1..n, the tip column n
        let c1 = Mat::from_fn(m, m, |r, c| {
            f[(r + 1, c + 1)] - (inv * tip[c + 1]) * f[(r + 1, n)]
        });
        let fro = |x: &dyn Fn(usize, usize) -> f64| {
            let mut sum = 0.0;
            for c in 0..m {
                for r in 0..m {
                    sum += x(r, c) * x(r, c);
                }
            }
            sum.sqrt()
        };
        let col_norm = |x: &Mat<f64>| (1..n).map(|r| x[(r, n)] * x[(r, n)]).sum::<f64>().sqrt();
        let t_ratio = (1..n).map(|c| tip[c] * tip[c]).sum::<f64>().sqrt() * inv.abs();
        let spare = 1.0 + gamma(m * m + 2).max(1e-12);
        let (mut one, mut inf) = (0.0f64, vec![0.0; m]);
        for c in 0..m {
            let mut sum = 0.0;
            for r in 0..m {
                sum += c1[(r, c)].abs();
                inf[r] += c1[(r, c)].abs();
            }
            one = one.max(sum);
        }
        let f_sub = fro(&|r, c| f[(r + 1, c + 1)]);
        let d2_sub = fro(&|r, c| d2[(r + 1, c + 1)]);
        Self {
            c1_fro2: fro(&|r, c| c1[(r, c)]).powi(2) * spare,
            c1_diag: (0..m).map(|i| c1[(i, i)]).collect(),
            c1_one: one * spare,
            c1_inf: inf.iter().copied().fold(0.0, f64::max) * spare,
            f_err: 8.0 * U * (f_sub + col_norm(f) * t_ratio) * spare,
            d2_err: 8.0 * U * (d2_sub + col_norm(d2) * t_ratio) * spare,
        }
    }
}

impl AffinePoint {
    /// The point with gain `a` (0 in the global regime) and load diagonal `diag` (all N + 1
    /// nodes, taken over: the interior ones are read).
    pub fn new(shape: Arc<AffineShape>, global: bool, a: f64, diag: Vec<f64>) -> Self {
        Self {
            shape,
            global,
            a,
            diag,
        }
    }

    /// The load diagonal at the interior nodes (S's diagonal part).
    fn interior(&self) -> &[f64] {
        &self.diag[1..self.diag.len() - 1]
    }

    /// An upper bound of ‖S̃ − S̃′‖₂ for the two points' written matrices, `None` unless
    /// both come from one operator's shape in one regime (or a bound is not finite).
    pub fn distance_bound(&self, other: &AffinePoint) -> Option<f64> {
        let (frobenius, product, rest) = self.parts(other)?;
        let bound = frobenius.min(product) + rest;
        bound.is_finite().then_some(bound)
    }

    /// The two upper bounds of ‖ΔA C̃₁ + diag(Δd)‖₂ (its Frobenius norm written out, and
    /// √(‖·‖₁‖·‖∞) through the triangle inequality) and what every rounding adds.
    fn parts(&self, other: &AffinePoint) -> Option<(f64, f64, f64)> {
        let s = &self.shape;
        if !Arc::ptr_eq(s, &other.shape) || self.global != other.global {
            return None;
        }
        let da = self.a - other.a;
        let m = s.c1_diag.len();
        let (mut cross, mut cross_abs, mut dd2, mut dd_max) = (0.0, 0.0, 0.0, 0.0f64);
        for ((&x, &y), &c) in self.interior().iter().zip(other.interior()).zip(&s.c1_diag) {
            let dd = x - y;
            cross += c * dd;
            cross_abs += (c * dd).abs();
            dd2 += dd * dd;
            dd_max = dd_max.max(dd.abs());
        }
        // ‖ΔA C̃₁ + diag(Δd)‖_F² written out, with the rounding of its sums
        let squares = da * da * s.c1_fro2 + 2.0 * da * cross + dd2;
        let rounding = gamma(m + 4) * (da * da * s.c1_fro2 + 2.0 * da.abs() * cross_abs + dd2);
        let f2 = squares + rounding;
        // ∞ − ∞ where the terms overflow: no bound (a NaN must not become 0 below)
        if f2.is_nan() {
            return None;
        }
        let frobenius = f2.max(0.0).sqrt() * (1.0 + 1e-12);
        let product = ((da.abs() * s.c1_one + dd_max) * (da.abs() * s.c1_inf + dd_max)).sqrt()
            * (1.0 + 1e-12);
        // C₁'s own rounding, ΔA's and Δd's (one each), and each written S's
        let norm = |d: &[f64]| d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let written =
            |p: &AffinePoint| s.d2_err + p.a.abs() * s.f_err + 8.0 * U * norm(p.interior());
        let rest = da.abs() * s.f_err
            + U * (da.abs() * s.c1_fro2.sqrt() + dd2.sqrt()) * (1.0 + 1e-12)
            + written(self)
            + written(other);
        Some((frobenius, product, rest))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Params, TipBc};
    use crate::solver::System;
    use crate::spectral::Grid;

    /// S written by the system at θ, with its affine form.
    fn written(op: &Operator, p: &Params, theta: &[f64]) -> (Mat<f64>, Option<AffinePoint>) {
        let m = theta.len() - 2;
        let mut s = Mat::zeros(m, m);
        let (ok, point) = System::new(op, p).interior_operator_and_point(theta, &mut s);
        assert!(ok);
        (s, point)
    }

    fn shape(n: usize, k: f64, tilt: f64) -> Vec<f64> {
        (0..=n)
            .map(|i| {
                let s = i as f64 / n as f64;
                k * (2.0 * s).sin() + tilt * s * s
            })
            .collect()
    }

    /// Between two points of one operator (another gain and another θ) the bound holds
    /// the exact ‖S̃ − S̃′‖₂ of the written matrices (faer's singular values of their
    /// difference) and is within 1e-9 relative of the difference's Frobenius norm, the
    /// form's own value, with and without an actuation kernel and in the global regime;
    /// at one point it is the rounding allowance alone, tiny against ‖S‖. Points of
    /// another operator, the moment tip condition (whose tip row has the gain in it), and
    /// a global against a local point give none.
    #[test]
    fn the_affine_bound_holds_the_difference_of_the_written_matrices() {
        let n = 40;
        let grid = Arc::new(Grid::new(n));
        for (ws, wa) in [(0.22, 0.0), (0.1, 0.3), (0.0, 0.0)] {
            let op = Operator::new(grid.clone(), ws, wa);
            let at = |g: f64, a: f64| Params::kernel(g, a, ws, wa).without_contact();
            for ((g1, a1, k1), (g2, a2, k2)) in [
                ((8.0, 0.4, 0.5), (8.0, 0.9, 0.7)),
                ((3.0, -1.2, 0.2), (5.0, 2.0, 1.1)),
                ((8.0, 0.4, 0.5), (8.0, 0.4, 0.9)),
            ] {
                let (s1, p1) = written(&op, &at(g1, a1), &shape(n, k1, 0.3));
                let (s2, p2) = written(&op, &at(g2, a2), &shape(n, k2, -0.2));
                let (p1, p2) = (p1.unwrap(), p2.unwrap());
                let bound = p1.distance_bound(&p2).unwrap();
                let (fro, product, rest) = p1.parts(&p2).unwrap();
                let diff = &s1 - &s2;
                let exact = diff.singular_values().unwrap()[0];
                let frobenius = diff.norm_l2();
                assert!(bound >= exact, "{ws} {wa}: {bound} against {exact}");
                // each part an upper bound on its own, the Frobenius one the difference's
                assert!(
                    product + rest >= exact,
                    "{ws} {wa}: {product} against {exact}"
                );
                assert!(
                    (fro - frobenius).abs() <= 1e-9 * frobenius,
                    "{ws} {wa}: {fro} against ‖·‖_F {frobenius}"
                );
                assert!(rest < 1e-9 * frobenius, "{ws} {wa}: rounding {rest}");
                // sharp: the Frobenius part with its roundings is never below the
                // difference's own Frobenius norm, summed with compensation
                let (mut sum, mut carry) = (0.0f64, 0.0f64);
                for c in 0..diff.ncols() {
                    for &v in diff.col_as_slice(c) {
                        let y = v * v - carry;
                        let t = sum + y;
                        carry = (t - sum) - y;
                        sum = t;
                    }
                }
                assert!(
                    fro + rest >= sum.sqrt(),
                    "{ws} {wa}: {fro} + {rest} against {}",
                    sum.sqrt()
                );
            }
            let theta = shape(n, 0.5, 0.3);
            let (s, p) = written(&op, &at(8.0, 0.4), &theta);
            let p = p.unwrap();
            let alone = p.distance_bound(&p).unwrap();
            assert!(alone > 0.0 && alone < 1e-13 * s.norm_l2(), "{alone}");
            // another operator of the same widths: no shared shape
            let other = Operator::new(grid.clone(), ws, wa);
            let (_, q) = written(&other, &at(8.0, 0.4), &theta);
            assert!(p.distance_bound(&q.unwrap()).is_none());
            // the moment tip condition: no affine form outside the global regime (the
            // gating is on the condition, not on the gain's value)
            let moment = at(8.0, 0.4).with_bc(TipBc::Moment);
            assert!(written(&op, &moment, &theta).1.is_none());
        }
        // the global regime: the gain is 0, the load is all that moves
        let op = Operator::new(grid.clone(), 0.0, 0.0);
        let global = |g: f64| Params::global(g, 0.3).without_contact();
        let (s1, p1) = written(&op, &global(2.0), &shape(n, 0.5, 0.3));
        let (s2, p2) = written(&op, &global(6.0), &shape(n, 0.8, 0.1));
        let (p1, p2) = (p1.unwrap(), p2.unwrap());
        let bound = p1.distance_bound(&p2).unwrap();
        let diff = &s1 - &s2;
        assert!(bound >= diff.singular_values().unwrap()[0]);
        let fro = p1.parts(&p2).unwrap().0;
        assert!((fro - diff.norm_l2()).abs() <= 1e-9 * diff.norm_l2());
        let local = Params::kernel(2.0, 0.0, 0.0, 0.0).without_contact();
        let (_, q) = written(&op, &local, &shape(n, 0.5, 0.3));
        assert!(p1.distance_bound(&q.unwrap()).is_none());
        // the global regime keeps its form under the moment tip condition (its gain is 0)
        let moment = Params::global(2.0, 0.3)
            .without_contact()
            .with_bc(TipBc::Moment);
        assert!(written(&op, &moment, &shape(n, 0.5, 0.3)).1.is_some());
    }

    /// With contact: a shape that cannot touch keeps its form; a coil that touches
    /// itself (1.5 turns on one circle) has the penalty in S and none.
    #[test]
    fn contact_acting_gives_no_affine_form() {
        let n = 48;
        let op = Operator::new(Arc::new(Grid::new(n)), 0.22, 0.0);
        let p = Params::kernel(8.0, 0.4, 0.22, 0.0).with_thickness(0.05);
        assert!(written(&op, &p, &shape(n, 0.3, 0.1)).1.is_some());
        let coil: Vec<f64> = (0..=n)
            .map(|i| 3.0 * std::f64::consts::PI * i as f64 / n as f64)
            .collect();
        assert!(System::new(&op, &p).touch(&coil).is_some());
        assert!(written(&op, &p, &coil).1.is_none());
    }

    /// Gains so large that ΔA²‖C₁‖_F² and the cross term overflow with opposite signs
    /// (∞ − ∞) give no bound rather than one from a NaN taken as 0; either sign of the
    /// load's difference is tried (seen failing without the guard).
    #[test]
    fn an_overflowing_difference_gives_no_bound() {
        let n = 24;
        let op = Operator::new(Arc::new(Grid::new(n)), 0.22, 0.0);
        let at = |a: f64| Params::kernel(1e150, a, 0.22, 0.0).without_contact();
        let (x, y) = (shape(n, 0.4, 0.0), shape(n, -0.4, 0.0));
        for (t1, t2) in [(&x, &y), (&y, &x)] {
            let (s1, p1) = written(&op, &at(1e158), t1);
            let (s2, p2) = written(&op, &at(-1e158), t2);
            let largest = (0..s1.ncols())
                .flat_map(|c| (0..s1.nrows()).map(move |r| (r, c)))
                .map(|(r, c)| (s1[(r, c)] - s2[(r, c)]).abs())
                .fold(0.0, f64::max);
            match p1.unwrap().distance_bound(&p2.unwrap()) {
                None => {}
                Some(b) => assert!(b >= largest, "{b} against an entry of {largest}"),
            }
        }
    }
}
