//! Quadrature written for the tests, independent of the crate's Chebyshev machinery:
//! adaptive Gauss–Kronrod (G7/K15) and Gauss–Legendre rules, and the kernel g_w.

use std::f64::consts::PI;

/// Full-line-normalised Gaussian g_w(d) = exp(−d²/(2w²)) / (√(2π) w).
pub fn gauss_kernel(d: f64, w: f64) -> f64 {
    (-(d * d) / (2.0 * w * w)).exp() / ((2.0 * PI).sqrt() * w)
}

/// Kronrod abscissae on [−1, 1] (non-negative half, QUADPACK's qk15 rounded to f64); the odd
/// entries (1, 3, 5, 7) are the 7-point Gauss nodes.
const XGK: [f64; 8] = [
    0.9914553711208126,
    0.9491079123427585,
    0.8648644233597691,
    0.7415311855993945,
    0.5860872354676911,
    0.4058451513773972,
    0.20778495500789848,
    0.0,
];
const WGK: [f64; 8] = [
    0.022935322010529224,
    0.06309209262997856,
    0.10479001032225019,
    0.14065325971552592,
    0.1690047266392679,
    0.19035057806478542,
    0.20443294007529889,
    0.20948214108472782,
];
/// Gauss weights for XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.1294849661688697,
    0.27970539148927664,
    0.3818300505051189,
    0.4179591836734694,
];

/// (K15, |K15 − G7|) on [a, b].
fn gk15(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    for i in 0..7 {
        let s = f(c - h * XGK[i]) + f(c + h * XGK[i]);
        k += WGK[i] * s;
        if i % 2 == 1 {
            g += WG[i / 2] * s;
        }
    }
    (k * h, ((k - g) * h).abs())
}

/// ∫_a^b f by adaptive bisection of G7/K15 panels until |K15 − G7| is below the
/// panel's share of `tol` (absolute). Panics if 60 levels do not suffice.
pub fn adaptive_gk(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    fn rec(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64, depth: u32) -> f64 {
        let (k, err) = gk15(f, a, b);
        if err <= tol {
            return k;
        }
        assert!(
            depth < 60,
            "adaptive Gauss–Kronrod did not converge on [{a}, {b}]"
        );
        let m = 0.5 * (a + b);
        rec(f, a, m, 0.5 * tol, depth + 1) + rec(f, m, b, 0.5 * tol, depth + 1)
    }
    rec(f, a, b, tol, 0)
}

/// ∫_a^b f with a break point at `at` (where a kernel peaks) when it lies inside.
pub fn adaptive_gk_split(f: &dyn Fn(f64) -> f64, a: f64, b: f64, at: f64, tol: f64) -> f64 {
    if at > a && at < b {
        adaptive_gk(f, a, at, 0.5 * tol) + adaptive_gk(f, at, b, 0.5 * tol)
    } else {
        adaptive_gk(f, a, b, tol)
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_q from Chebyshev guesses).
pub fn gauss_legendre(q: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; q];
    let mut w = vec![0.0; q];
    for i in 0..q {
        let mut z = (PI * (i as f64 + 0.75) / (q as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(q, z);
            let dz = p / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        let (_, dp) = legendre(q, z);
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// (P_q(z), P_q'(z)).
fn legendre(q: usize, z: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, z);
    for k in 2..=q {
        let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, q as f64 * (z * p1 - p0) / (z * z - 1.0))
}

/// Solves A x = b by Gaussian elimination with partial pivoting (A row-major, n × n).
pub fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let piv = (k..n)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap();
        assert!(a[piv][k] != 0.0, "singular matrix");
        a.swap(k, piv);
        b.swap(k, piv);
        let pivot_row = a[k].clone();
        for i in k + 1..n {
            let f = a[i][k] / pivot_row[k];
            if f == 0.0 {
                continue;
            }
            for (aij, pj) in a[i][k..].iter_mut().zip(&pivot_row[k..]) {
                *aij -= f * pj;
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * b[j]).sum();
        b[k] = (b[k] - s) / a[k][k];
    }
    b
}
