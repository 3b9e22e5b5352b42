//! A second method for the kernel regimes, sharing nothing with the crate's spectral
//! collocation: the equation θ'' + A d/ds[K_a K_s θ'] − G(1 − s) cos θ = 0 integrated once
//! from s to the tip,
//!
//!     κ(s) + A m(s) = [κ + A m](1) − ∫ₛ¹ G(1 − t) cos θ(t) dt,   θ(s) = ∫₀ˢ κ,
//!
//! with κ = θ', m = K_a K_s κ, and [κ + A m](1) = A m(1) for the paper's tip condition
//! κ(1) = 0 or 0 for the zero-moment one. The unknown is κ at the nodes of composite
//! Gauss–Legendre panels (uniform in s); the kernels are Nyström sums with the
//! Gauss–Legendre weights, the indefinite integrals come from integrating each panel's
//! Lagrange interpolant (itself by Gauss–Legendre), and Newton with the exact Jacobian
//! solves the discrete system, ramping G from 0 so that the sagging branch is followed.

use super::quadrature::{gauss_kernel, gauss_legendre, solve_dense};

/// What the Nyström method gives at one parameter point.
#[derive(Debug, Clone, Copy)]
pub struct NystromResult {
    pub kappa0: f64,
    pub tip_y: f64,
    /// ‖R‖∞ of the discrete system at the returned κ.
    pub residual: f64,
}

type Rows = Vec<Vec<f64>>;

fn matmul(a: &Rows, b: &Rows) -> Rows {
    let n = a.len();
    let m = b[0].len();
    let mut c = vec![vec![0.0; m]; n];
    for (ci, ai) in c.iter_mut().zip(a) {
        for (aik, bk) in ai.iter().zip(b) {
            if *aik == 0.0 {
                continue;
            }
            for (cij, bkj) in ci.iter_mut().zip(bk) {
                *cij += aik * bkj;
            }
        }
    }
    c
}

fn matvec(a: &Rows, x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|r| r.iter().zip(x).map(|(a, b)| a * b).sum())
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// Solves the kernel regimes (at least one width positive) on `panels` panels of `q`
/// Gauss–Legendre points; `moment_bc` selects θ'(1) + m_a(1) = 0 instead of θ'(1) = 0.
pub fn nystrom(
    g: f64,
    a: f64,
    ws: f64,
    wa: f64,
    moment_bc: bool,
    panels: usize,
    q: usize,
) -> NystromResult {
    assert!(ws > 0.0 || wa > 0.0, "the Nyström reference needs a kernel");
    let (x, wx) = gauss_legendre(q);
    let h = 1.0 / panels as f64;
    let n = panels * q;
    let mut t = Vec::with_capacity(n);
    let mut wt = Vec::with_capacity(n);
    for p in 0..panels {
        for (xi, wi) in x.iter().zip(&wx) {
            t.push((p as f64 + 0.5 * (xi + 1.0)) * h);
            wt.push(0.5 * h * wi);
        }
    }
    // ∫_{−1}^{x_i} ℓ_k on the reference panel (ℓ_k has degree q − 1: q-point GL is exact)
    let lagrange = |k: usize, y: f64| -> f64 {
        (0..q)
            .filter(|&j| j != k)
            .map(|j| (y - x[j]) / (x[k] - x[j]))
            .product()
    };
    let local: Rows = (0..q)
        .map(|i| {
            let half = 0.5 * (x[i] + 1.0);
            (0..q)
                .map(|k| {
                    half * x
                        .iter()
                        .zip(&wx)
                        .map(|(xm, wm)| wm * lagrange(k, -1.0 + half * (xm + 1.0)))
                        .sum::<f64>()
                })
                .collect()
        })
        .collect();
    // C: θ = C κ (from the clamp); T: ∫ₛ¹ f = T f
    let c: Rows = (0..n)
        .map(|r| {
            let (p, i) = (r / q, r % q);
            (0..n)
                .map(|col| {
                    let (pc, k) = (col / q, col % q);
                    if pc < p {
                        wt[col]
                    } else if pc == p {
                        0.5 * h * local[i][k]
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let tm: Rows = c
        .iter()
        .map(|row| row.iter().zip(&wt).map(|(cij, wj)| wj - cij).collect())
        .collect();
    // Nyström kernel matrices (identity for width 0) and M = K_a K_s
    let kernel = |w: f64| -> Rows {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if w > 0.0 {
                            wt[j] * gauss_kernel(t[i] - t[j], w)
                        } else if i == j {
                            1.0
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect()
    };
    let (ks, ka) = (kernel(ws), kernel(wa));
    let mm = matmul(&ka, &ks);
    // m(x) = e(x)·κ at a point x off the nodes: the outer kernel's sum at x
    let eval_row = |xp: f64| -> Vec<f64> {
        if wa > 0.0 {
            let outer: Vec<f64> = (0..n)
                .map(|l| wt[l] * gauss_kernel(xp - t[l], wa))
                .collect();
            (0..n)
                .map(|j| (0..n).map(|l| outer[l] * ks[l][j]).sum())
                .collect()
        } else {
            (0..n)
                .map(|j| wt[j] * gauss_kernel(xp - t[j], ws))
                .collect()
        }
    };
    let (m0, m1) = (eval_row(0.0), eval_row(1.0));
    let tip = if moment_bc { 0.0 } else { 1.0 };

    let residual = |kappa: &[f64], gk: f64| -> Vec<f64> {
        let theta = matvec(&c, kappa);
        let f: Vec<f64> = theta
            .iter()
            .zip(&t)
            .map(|(th, s)| gk * (1.0 - s) * th.cos())
            .collect();
        let mk = matvec(&mm, kappa);
        let tf = matvec(&tm, &f);
        let at_tip = tip * a * dot(&m1, kappa);
        (0..n)
            .map(|i| kappa[i] + a * mk[i] - at_tip + tf[i])
            .collect()
    };

    let mut kappa = vec![0.0; n];
    let ramp = 4;
    for step in 1..=ramp {
        let gk = g * step as f64 / ramp as f64;
        let mut converged = false;
        for _ in 0..40 {
            let r = residual(&kappa, gk);
            let theta = matvec(&c, &kappa);
            // J = I + A M − tip·A 1 m1ᵀ + T diag(−G(1 − t) sin θ) C
            let dfc: Rows = c
                .iter()
                .enumerate()
                .map(|(l, row)| {
                    let d = -gk * (1.0 - t[l]) * theta[l].sin();
                    row.iter().map(|v| d * v).collect()
                })
                .collect();
            let tdc = matmul(&tm, &dfc);
            let jac: Rows = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            let id = if i == j { 1.0 } else { 0.0 };
                            id + a * mm[i][j] - tip * a * m1[j] + tdc[i][j]
                        })
                        .collect()
                })
                .collect();
            let delta = solve_dense(jac, r);
            let mut step_size = 0.0f64;
            for (k, d) in kappa.iter_mut().zip(&delta) {
                *k -= d;
                step_size = step_size.max(d.abs());
            }
            let size = kappa.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            assert!(step_size.is_finite(), "Nyström Newton diverged at G = {gk}");
            // quadratic convergence: once the update is below 1e-9, one more is at the
            // rounding floor
            if converged {
                break;
            }
            converged = step_size < 1e-9 * size;
        }
        assert!(converged, "Nyström Newton did not converge at G = {gk}");
    }
    let res = residual(&kappa, g)
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let theta = matvec(&c, &kappa);
    let integral_f: f64 = theta
        .iter()
        .zip(&t)
        .zip(&wt)
        .map(|((th, s), w)| w * g * (1.0 - s) * th.cos())
        .sum();
    // the integrated equation at s = 0 (Nyström interpolation of κ to the clamp)
    let kappa0 = -a * dot(&m0, &kappa) + tip * a * dot(&m1, &kappa) - integral_f;
    let tip_y = theta.iter().zip(&wt).map(|(th, w)| w * th.sin()).sum();
    NystromResult {
        kappa0,
        tip_y,
        residual: res,
    }
}
