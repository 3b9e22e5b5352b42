//! An independent solution of the morphing problem for the tests: the kernels by
//! composite Gauss–Legendre quadrature on [0, 1] (no Chebyshev grid), θ̃ and the
//! gravity part of the actuation in closed form through the normal CDF, and the
//! equilibrium by RK4 shooting on the first-order form
//! θ′ = −m̃_a − M, M′ = −G(1 − s) cos θ, θ(0) = 0, M(1) = 0 (moment-free tip),
//! with x, y, the target's x_t, y_t and the error E integrated alongside.

use super::quadrature::{gauss_kernel, gauss_legendre};

fn cdf(x: f64) -> f64 {
    0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2))
}

/// Composite Gauss–Legendre nodes and weights on [0, 1].
fn panels(count: usize, q: usize) -> (Vec<f64>, Vec<f64>) {
    let (x, w) = gauss_legendre(q);
    let h = 1.0 / count as f64;
    let mut nodes = Vec::new();
    let mut weights = Vec::new();
    for p in 0..count {
        for (xi, wi) in x.iter().zip(&w) {
            nodes.push((p as f64 + 0.5 * (xi + 1.0)) * h);
            weights.push(0.5 * h * wi);
        }
    }
    (nodes, weights)
}

/// Result of the shooting reference.
pub struct Reference {
    pub error: f64,
    pub x1: f64,
    pub y1: f64,
}

/// E, x(1), y(1) for target curvature `kappa` with antiderivative `theta_t` (θ_t(0) = 0),
/// gravity `g`, gain `k`, sensing width `w > 0` and actuation width `wa > 0`; `pinned`
/// holds θ(1) = θ̃(1) instead of M(1) = 0 (an external tip moment).
pub fn morph_reference(
    kappa: &dyn Fn(f64) -> f64,
    theta_t: &dyn Fn(f64) -> f64,
    g: f64,
    k: f64,
    w: f64,
    wa: f64,
    pinned: bool,
) -> Reference {
    let (u, wu) = panels(160, 10);
    let kt: Vec<f64> = u.iter().map(|&x| kappa(x)).collect();
    // κ̃(u) = ∫ g_w(u − s′) κ_t(s′) ds′ and θ̃(u) = ∫ κ_t(s′)[Φ((u − s′)/w) − Φ(−s′/w)] ds′
    let sensed: Vec<f64> = u
        .iter()
        .map(|&x| {
            (0..u.len())
                .map(|j| wu[j] * gauss_kernel(x - u[j], w) * kt[j])
                .sum()
        })
        .collect();
    let theta_s: Vec<f64> = u
        .iter()
        .map(|&x| {
            (0..u.len())
                .map(|j| wu[j] * kt[j] * (cdf((x - u[j]) / w) - cdf(-u[j] / w)))
                .sum()
        })
        .collect();
    let p: Vec<f64> = u
        .iter()
        .zip(&theta_s)
        .map(|(&x, &t)| g * (1.0 - x) * t.cos())
        .collect();
    // m̃_a(s) = −K ∫ [P(u)(Φ(s/w_a) − Φ((s − u)/w_a)) + g_{w_a}(s − u) κ̃(u)] du
    let moment = |s: f64| -> f64 {
        let cs = cdf(s / wa);
        -k * (0..u.len())
            .map(|j| {
                wu[j]
                    * (p[j] * (cs - cdf((s - u[j]) / wa)) + gauss_kernel(s - u[j], wa) * sensed[j])
            })
            .sum::<f64>()
    };
    const STEPS: usize = 2000;
    let h = 1.0 / STEPS as f64;
    let m: Vec<f64> = (0..=2 * STEPS)
        .map(|i| moment(0.5 * h * i as f64))
        .collect();
    // state: θ, M, x, y, x_t, y_t, e
    let rhs = |s: f64, mi: usize, v: &[f64; 7]| -> [f64; 7] {
        let tt = theta_t(s);
        let (dx, dy) = (v[2] - v[4], v[3] - v[5]);
        [
            -m[mi] - v[1],
            -g * (1.0 - s) * v[0].cos(),
            v[0].cos(),
            v[0].sin(),
            tt.cos(),
            tt.sin(),
            dx * dx + dy * dy,
        ]
    };
    let run = |mu: f64| -> [f64; 7] {
        let mut v = [0.0, mu, 0.0, 0.0, 0.0, 0.0, 0.0];
        for i in 0..STEPS {
            let s = i as f64 * h;
            let add = |a: &[f64; 7], b: &[f64; 7], c: f64| -> [f64; 7] {
                std::array::from_fn(|q| a[q] + c * b[q])
            };
            let k1 = rhs(s, 2 * i, &v);
            let k2 = rhs(s + 0.5 * h, 2 * i + 1, &add(&v, &k1, 0.5 * h));
            let k3 = rhs(s + 0.5 * h, 2 * i + 1, &add(&v, &k2, 0.5 * h));
            let k4 = rhs(s + h, 2 * i + 2, &add(&v, &k3, h));
            v = std::array::from_fn(|q| {
                v[q] + h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
            });
        }
        v
    };
    // θ̃(1) for the pinned tip
    let theta_s1: f64 = (0..u.len())
        .map(|j| wu[j] * kt[j] * (cdf((1.0 - u[j]) / w) - cdf(-u[j] / w)))
        .sum();
    let miss = |v: [f64; 7]| if pinned { v[0] - theta_s1 } else { v[1] };
    // secant on the tip condition, starting from the sensed shape's gravity moment
    let mut a = (0..u.len()).map(|j| wu[j] * p[j]).sum::<f64>();
    let mut b = a + 0.01;
    let (mut fa, mut fb) = (miss(run(a)), miss(run(b)));
    for _ in 0..60 {
        if fb.abs() < 1e-14 || fb == fa {
            break;
        }
        let c = b - fb * (b - a) / (fb - fa);
        (a, fa) = (b, fb);
        b = c;
        fb = miss(run(b));
    }
    assert!(fb.abs() < 1e-12, "shooting did not converge: tip miss {fb}");
    let v = run(b);
    Reference {
        error: v[6],
        x1: v[2],
        y1: v[3],
    }
}
