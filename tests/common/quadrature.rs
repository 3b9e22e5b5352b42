//! Quadrature written for the tests, independent of the crate's Chebyshev machinery:
//! adaptive Gauss–Kronrod (G7/K15) and Gauss–Legendre rules, and the kernel g_w.

use std::f64::consts::PI;

/// Full-line-normalised Gaussian g_w(d) = exp(−d²/(2w²)) / (√(2π) w).
pub fn gauss_kernel(d: f64, w: f64) -> f64 {
    (-(d * d) / (2.0 * w * w)).exp() / ((2.0 * PI).sqrt() * w)
}

/// Kronrod abscissae on [−1, 1] (non-negative half, QUADPACK's qk15); the odd entries
/// (1, 3, 5, 7) are the 7-point Gauss nodes.
const XGK: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
/// Gauss weights for XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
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
