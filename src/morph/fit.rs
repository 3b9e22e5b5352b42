//! One-dimensional minimisation in a bracket (Brent's parabolic steps with golden-section
//! safeguards) and the power-law fit W* ≈ c (K − K*)^ζ with K* free.

use serde::Serialize;

/// Minimises `f` on [a, b]; returns (x, f(x)). Stops when the bracket is below `tol`.
pub fn minimise_bracketed(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    const GOLD: f64 = 0.381_966_011_250_105_1;
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x = a + GOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let tol1 = tol * 0.5 + 1e-15 * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = if x < m { tol1 } else { -tol1 };
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

/// W* ≈ c (K − K*)^ζ fitted by least squares in log space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerLawFit {
    pub c: f64,
    #[serde(rename = "K_star")]
    pub k_star: f64,
    pub zeta: f64,
    /// Root-mean-square residual of ln W* about the fit.
    pub residual: f64,
    /// Points used.
    pub points: usize,
    /// True when the best K* lies at the edge of the searched interval (the fit would
    /// prefer K* further away: the data do not pin it down).
    pub k_star_at_bound: bool,
}

/// For fixed K*, the linear least-squares fit of ln y = ln c + ζ ln(x − K*); returns
/// (ln c, ζ, sum of squared residuals).
fn log_fit(xs: &[f64], ys: &[f64], k_star: f64) -> (f64, f64, f64) {
    let n = xs.len() as f64;
    let u: Vec<f64> = xs.iter().map(|x| (x - k_star).ln()).collect();
    let v: Vec<f64> = ys.iter().map(|y| y.ln()).collect();
    let (mu, mv) = (u.iter().sum::<f64>() / n, v.iter().sum::<f64>() / n);
    let suu: f64 = u.iter().map(|a| (a - mu) * (a - mu)).sum();
    let suv: f64 = u.iter().zip(&v).map(|(a, b)| (a - mu) * (b - mv)).sum();
    let zeta = suv / suu;
    let lnc = mv - zeta * mu;
    let ssr = u
        .iter()
        .zip(&v)
        .map(|(a, b)| (b - lnc - zeta * a).powi(2))
        .sum();
    (lnc, zeta, ssr)
}

/// Fits y ≈ c (x − K*)^ζ to points with y > 0, searching K* below the smallest x over
/// gaps from 10⁻⁶ to 10 times the span of x (log-spaced scan, then Brent).
/// None with fewer than 3 usable points.
pub fn fit_power_law(xs: &[f64], ys: &[f64]) -> Option<PowerLawFit> {
    let (xs, ys): (Vec<f64>, Vec<f64>) = xs
        .iter()
        .zip(ys)
        .filter(|(x, y)| x.is_finite() && y.is_finite() && **y > 0.0)
        .map(|(x, y)| (*x, *y))
        .unzip();
    if xs.len() < 3 {
        return None;
    }
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (hi - lo).max(1e-12);
    // t = ln(gap), K* = lo − e^t.
    let (t_min, t_max) = ((1e-6 * span).ln(), (10.0 * span).ln());
    let ssr = |t: f64| log_fit(&xs, &ys, lo - t.exp()).2;
    const SCAN: usize = 200;
    let ts: Vec<f64> = (0..=SCAN)
        .map(|i| t_min + (t_max - t_min) * i as f64 / SCAN as f64)
        .collect();
    let best = (0..=SCAN)
        .min_by(|&i, &j| ssr(ts[i]).total_cmp(&ssr(ts[j])))
        .unwrap();
    let (a, b) = (ts[best.saturating_sub(1)], ts[(best + 1).min(SCAN)]);
    let (t, _) = minimise_bracketed(ssr, a, b, 1e-10);
    let k_star = lo - t.exp();
    let (lnc, zeta, s) = log_fit(&xs, &ys, k_star);
    Some(PowerLawFit {
        c: lnc.exp(),
        k_star,
        zeta,
        residual: (s / xs.len() as f64).sqrt(),
        points: xs.len(),
        k_star_at_bound: best == 0 || best == SCAN,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_a_parabola_and_a_cosine_minimum() {
        let (x, fx) = minimise_bracketed(|x| (x - 0.3).powi(2) + 2.0, 0.0, 1.0, 1e-10);
        assert!((x - 0.3).abs() < 1e-8 && (fx - 2.0).abs() < 1e-14);
        let (x, _) = minimise_bracketed(f64::cos, 2.0, 4.5, 1e-10);
        assert!((x - std::f64::consts::PI).abs() < 1e-8);
    }

    #[test]
    fn recovers_exponent_and_offset_from_noisy_data() {
        // W* = 0.21 (K − 0.83)^0.5 with ±1 % deterministic noise.
        let ks: Vec<f64> = (0..30).map(|i| 1.0 + 1.5 * i as f64 / 29.0).collect();
        let ws: Vec<f64> = ks
            .iter()
            .enumerate()
            .map(|(i, k)| {
                0.21 * (k - 0.83f64).sqrt() * (1.0 + 0.01 * ((i * 7919) % 13) as f64 / 6.0 - 0.01)
            })
            .collect();
        let fit = fit_power_law(&ks, &ws).unwrap();
        assert!((fit.zeta - 0.5).abs() < 0.05, "{fit:?}");
        assert!((fit.k_star - 0.83).abs() < 0.05, "{fit:?}");
        assert!((fit.c - 0.21).abs() < 0.02, "{fit:?}");
        assert!(fit.residual < 0.02 && !fit.k_star_at_bound, "{fit:?}");
        // exact data: exact recovery
        let exact: Vec<f64> = ks.iter().map(|k| 0.4 * (k - 0.6f64).powf(0.7)).collect();
        let fit = fit_power_law(&ks, &exact).unwrap();
        assert!(
            (fit.zeta - 0.7).abs() < 1e-6 && (fit.k_star - 0.6).abs() < 1e-6,
            "{fit:?}"
        );
    }
}
