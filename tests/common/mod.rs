//! Independent reference methods used by the integration tests.
#![allow(dead_code)]

pub mod morph_shooting;

/// Runs the `elastica` binary with `args`; fails the test with its stderr unless it succeeds.
pub fn elastica_ok<I, S>(args: I) -> std::process::Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_elastica"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
pub mod nystrom;
pub mod pixels;
pub mod quadrature;

/// Shooting for θ'' = g(1 − s) cos θ, θ(0) = 0, θ'(1) = tip: RK4 on (θ, θ', y, z, z')
/// with the variational equation for z = ∂θ/∂θ'(0), Newton on θ'(0).
/// Returns (κ0, ỹ(1)), continuing in g from 0 so the sagging branch is followed.
pub fn shoot(g: f64, tip: f64) -> (f64, f64) {
    let mut c = -g / 2.0 + tip;
    let ramp = 40;
    for k in 1..=ramp {
        let gk = g * k as f64 / ramp as f64;
        let tk = tip * k as f64 / ramp as f64;
        for _ in 0..50 {
            let (dtheta1, dz1, _) = integrate(gk, c, 8000);
            let f = dtheta1 - tk;
            let dc = f / dz1;
            c -= dc;
            if dc.abs() < 1e-15 * c.abs().max(1.0) {
                break;
            }
        }
    }
    let (_, _, y1) = integrate(g, c, 8000);
    (c, y1)
}

/// Returns (θ'(1), ∂θ'(1)/∂c, y(1)) for θ'(0) = c.
fn integrate(g: f64, c: f64, steps: usize) -> (f64, f64, f64) {
    let f = |s: f64, u: [f64; 5]| -> [f64; 5] {
        let (th, dth, _y, z, dz) = (u[0], u[1], u[2], u[3], u[4]);
        [
            dth,
            g * (1.0 - s) * th.cos(),
            th.sin(),
            dz,
            -g * (1.0 - s) * th.sin() * z,
        ]
    };
    let h = 1.0 / steps as f64;
    let mut u = [0.0, c, 0.0, 0.0, 1.0];
    for i in 0..steps {
        let s = i as f64 * h;
        let k1 = f(s, u);
        let k2 = f(s + h / 2.0, add(u, k1, h / 2.0));
        let k3 = f(s + h / 2.0, add(u, k2, h / 2.0));
        let k4 = f(s + h, add(u, k3, h));
        for j in 0..5 {
            u[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    (u[1], u[4], u[2])
}

fn add(u: [f64; 5], k: [f64; 5], h: f64) -> [f64; 5] {
    let mut r = u;
    for j in 0..5 {
        r[j] += h * k[j];
    }
    r
}

/// The largest |a_i − b_i|.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}
