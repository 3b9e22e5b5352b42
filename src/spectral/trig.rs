//! Sine and cosine of whole arrays, four lanes at a time where the CPU has AVX2 + FMA:
//! the residual, the Jacobian's load diagonal and the shape's geometry take cos θ or
//! sin θ of every collocation value, and libm's scalar calls were 7–9 % of a warm solve.
//!
//! Each value is reduced to r = x − k·π/2 with |r| ≤ π/4 (π/2 in three parts, the first
//! two of 31 and 32 significant bits, so k·part is exact for the k allowed here; the
//! three hold π/2 to about 123 bits), then sin r and cos r come
//! from their Taylor series to r¹⁷ and r¹⁶ (truncation below 3·10⁻¹⁸ on |r| ≤ π/4), and
//! k mod 4 picks which one and its sign. Branch-free, so the loops vectorise. Values of
//! magnitude above `FAST_LIMIT` (and NaN, ±∞) go to libm. The results are within 2 ulps
//! of libm's (tested; 1 was the worst seen), not bit for bit.

/// |x| up to which the three-part reduction is used: k < 2¹¹ keeps k·part exact, and the
/// closest a double here comes to a multiple of π/2 (|r| ≈ 6·10⁻¹⁹ near x ≈ 45.55) is
/// far above the ≈ 10⁻³⁵ left of π/2 by the three parts.
pub const FAST_LIMIT: f64 = 2048.0;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// π/2 = P1 + P2 + P3 (P1 and P2 of 31 and 32 significant bits, cut at 33 bits of
/// magnitude; the sum is π/2 to about 123 bits).
const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_795_950_6e-21;
/// 1.5·2⁵²: adding it rounds to an integer, and the sum's low bits hold that integer.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// (−1)^k / (2k)! for k = 1…8.
const COS: [f64; 8] = [
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];
/// (−1)^k / (2k + 1)! for k = 1…8.
const SIN: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5_040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];

use super::kernels::{madd, wide_or_portable};

/// Σ coefficients[k] z^(k+1), by Horner.
#[inline(always)]
fn series<const FMA: bool>(c: &[f64; 8], z: f64) -> f64 {
    let mut p = c[7];
    for &ck in c[..7].iter().rev() {
        p = madd::<FMA>(p, z, ck);
    }
    p * z
}

/// (sin x, cos x) for |x| ≤ `FAST_LIMIT`, branch-free.
#[inline(always)]
fn sin_cos_lane<const FMA: bool>(x: f64) -> (f64, f64) {
    let y = madd::<FMA>(x, FRAC_2_PI, SHIFT);
    let q = y.to_bits();
    let k = y - SHIFT;
    let r = madd::<FMA>(-k, P3, madd::<FMA>(-k, P2, madd::<FMA>(-k, P1, x)));
    let z = r * r;
    // r + r·(…) would turn sin(−0) into +0
    let s = if r == 0.0 {
        r
    } else {
        madd::<FMA>(r, series::<FMA>(&SIN, z), r)
    };
    let c = madd::<FMA>(1.0, series::<FMA>(&COS, z), 1.0);
    // x = r + kπ/2: sin x is s, c, −s, −c and cos x is c, −s, −c, s for k mod 4 = 0…3
    let odd = q & 1 == 1;
    let (sv, cv) = if odd { (c, s) } else { (s, c) };
    let sin_neg = (q >> 1) & 1;
    let cos_neg = ((q + 1) >> 1) & 1;
    (
        f64::from_bits(sv.to_bits() ^ (sin_neg << 63)),
        f64::from_bits(cv.to_bits() ^ (cos_neg << 63)),
    )
}

/// Whether every value takes the fast reduction (NaN fails the comparison).
#[inline(always)]
fn all_fast(x: &[f64]) -> bool {
    x.iter().fold(true, |ok, v| ok & (v.abs() <= FAST_LIMIT))
}

/// `sin_cos_lane` inside its range, libm outside it.
#[inline(always)]
fn sin_cos_any<const FMA: bool>(v: f64) -> (f64, f64) {
    if v.abs() <= FAST_LIMIT {
        sin_cos_lane::<FMA>(v)
    } else {
        (libm::sin(v), libm::cos(v))
    }
}

/// The loop over `x` with `$lane` as the per-value function: a branch-free one when all
/// values are in range, else one that checks each.
macro_rules! lanes {
    ($x:expr, |$f:ident| $body:expr) => {
        if all_fast($x) {
            let $f = sin_cos_lane::<FMA>;
            $body
        } else {
            let $f = sin_cos_any::<FMA>;
            $body
        }
    };
}

#[inline(always)]
fn sin_impl<const FMA: bool>(x: &[f64], out: &mut [f64]) {
    lanes!(x, |f| out.iter_mut().zip(x).for_each(|(o, &v)| *o = f(v).0))
}

#[inline(always)]
fn cos_impl<const FMA: bool>(x: &[f64], out: &mut [f64]) {
    lanes!(x, |f| out.iter_mut().zip(x).for_each(|(o, &v)| *o = f(v).1))
}

#[inline(always)]
fn sin_cos_impl<const FMA: bool>(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    lanes!(x, |f| {
        for ((so, co), &v) in s.iter_mut().zip(c.iter_mut()).zip(x) {
            (*so, *co) = f(v);
        }
    })
}

#[inline(always)]
fn sub_scaled_cos_impl<const FMA: bool>(r: &mut [f64], q: &[f64], x: &[f64]) {
    lanes!(x, |f| {
        for ((ri, &qi), &v) in r.iter_mut().zip(q).zip(x) {
            *ri = madd::<FMA>(-qi, f(v).1, *ri);
        }
    })
}

#[cfg(target_arch = "x86_64")]
mod wide {
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn sin(x: &[f64], out: &mut [f64]) {
        super::sin_impl::<true>(x, out)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn cos(x: &[f64], out: &mut [f64]) {
        super::cos_impl::<true>(x, out)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn sin_cos(x: &[f64], s: &mut [f64], c: &mut [f64]) {
        super::sin_cos_impl::<true>(x, s, c)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) fn sub_scaled_cos(r: &mut [f64], q: &[f64], x: &[f64]) {
        super::sub_scaled_cos_impl::<true>(r, q, x)
    }
}

fn check(what: &str, x: usize, outs: &[usize]) {
    assert!(
        outs.iter().all(|&n| n == x),
        "{what}: x of {x}, outputs of {outs:?}"
    );
}

/// out_i = sin x_i.
pub fn sin_into(x: &[f64], out: &mut [f64]) {
    check("sin_into", x.len(), &[out.len()]);
    wide_or_portable!(wide::sin, sin_impl::<false>, x, out)
}

/// out_i = cos x_i.
pub fn cos_into(x: &[f64], out: &mut [f64]) {
    check("cos_into", x.len(), &[out.len()]);
    wide_or_portable!(wide::cos, cos_impl::<false>, x, out)
}

/// s_i = sin x_i and c_i = cos x_i.
pub fn sin_cos_into(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    check("sin_cos_into", x.len(), &[s.len(), c.len()]);
    wide_or_portable!(wide::sin_cos, sin_cos_impl::<false>, x, s, c)
}

/// (cos x_i, sin x_i) as two new arrays: what the centreline x, y = ∫ (cos θ, sin θ)
/// integrates, wherever the shape is built.
pub fn cos_sin(x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut c, mut s) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    sin_cos_into(x, &mut s, &mut c);
    (c, s)
}

/// r_i −= q_i cos x_i (the residual's load term).
pub fn sub_scaled_cos(r: &mut [f64], q: &[f64], x: &[f64]) {
    check("sub_scaled_cos", x.len(), &[r.len(), q.len()]);
    wide_or_portable!(wide::sub_scaled_cos, sub_scaled_cos_impl::<false>, r, q, x)
}

/// The portable copies, for tests on machines where the wide ones run.
#[cfg(test)]
fn sin_cos_portable(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    sin_cos_impl::<false>(x, s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place (of the larger magnitude) between a and b.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let scale = a.abs().max(b.abs());
        let ulp = f64::from_bits(scale.to_bits() + 1) - scale;
        (a - b).abs() / ulp
    }

    /// The values the branch-free arm takes: a dense sweep of [−60, 60] (coils reach a
    /// few turns), values at and next to multiples of π/4 (where the reduction cancels
    /// and the quadrant switches), x ≈ 45.553 (the double closest to a multiple of π/2
    /// in range: |r| ≈ 6·10⁻¹⁹), tiny and subnormal ones, and the edge of the range.
    fn in_range() -> Vec<f64> {
        let mut x: Vec<f64> = (0..=240_000).map(|i| -60.0 + i as f64 * 5e-4).collect();
        for k in (-2600..=2600).filter(|&k| k != 0) {
            let m = k as f64 * std::f64::consts::FRAC_PI_4;
            x.extend([
                m,
                f64::from_bits(m.to_bits() + 1),
                f64::from_bits(m.to_bits() - 1),
            ]);
        }
        let near = 29.0 * std::f64::consts::FRAC_PI_2;
        for d in -40..=40i64 {
            x.push(f64::from_bits((near.to_bits() as i64 + d) as u64));
        }
        x.extend([
            0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-8, -1e-8, 2047.9, 2048.0, -2048.0,
        ]);
        x
    }

    /// Against libm (correctly rounded or within an ulp of it): at most 2 ulps of the
    /// value apart everywhere (near multiples of π/2 too, where the values are tiny and
    /// a reduction short of P3 would be 10⁵ ulps off) — for both copies, through every
    /// entry point, with every value in range (the branch-free arm, checked to run).
    #[test]
    fn sin_and_cos_agree_with_libm() {
        let x = in_range();
        assert!(all_fast(&x), "the samples must take the branch-free arm");
        let n = x.len();
        let (mut s, mut c) = (vec![0.0; n], vec![0.0; n]);
        let (mut s2, mut c2) = (vec![0.0; n], vec![0.0; n]);
        sin_cos_into(&x, &mut s, &mut c);
        sin_cos_portable(&x, &mut s2, &mut c2);
        let mut worst = [0.0f64; 4];
        for i in 0..n {
            let (es, ec) = (libm::sin(x[i]), libm::cos(x[i]));
            for (k, (got, want)) in [(s[i], es), (c[i], ec), (s2[i], es), (c2[i], ec)]
                .into_iter()
                .enumerate()
            {
                let u = ulps(got, want);
                assert!(
                    u <= 2.0,
                    "x = {:e}: {got:e} against libm's {want:e} ({u} ulps)",
                    x[i]
                );
                worst[k] = worst[k].max(u);
            }
        }
        assert!(worst.iter().all(|&w| w <= 2.0), "worst ulps {worst:?}");
        // the other entry points give the same values
        let (mut so, mut co) = (vec![0.0; n], vec![0.0; n]);
        sin_into(&x, &mut so);
        cos_into(&x, &mut co);
        assert_eq!(so, s);
        assert_eq!(co, c);
        let q: Vec<f64> = (0..n).map(|i| 0.5 + (i % 7) as f64).collect();
        let mut r: Vec<f64> = (0..n).map(|i| (i % 5) as f64 - 2.0).collect();
        let want: Vec<f64> = r
            .iter()
            .zip(&q)
            .zip(&c)
            .map(|((r, q), c)| r - q * c)
            .collect();
        sub_scaled_cos(&mut r, &q, &x);
        for (a, b) in r.iter().zip(&want) {
            assert!((a - b).abs() <= 1e-15 * (1.0 + b.abs()), "{a} against {b}");
        }
    }

    /// Out of range, the values are libm's exactly, and the in-range ones beside them
    /// still agree.
    #[test]
    fn values_out_of_range_are_libms() {
        let x = [2048.5, 1e6, -3.7e9, 1e300, 0.3];
        assert!(!all_fast(&x));
        let (mut s, mut c) = ([0.0; 5], [0.0; 5]);
        sin_cos_into(&x, &mut s, &mut c);
        for i in 0..4 {
            assert_eq!(
                (s[i], c[i]),
                (libm::sin(x[i]), libm::cos(x[i])),
                "x = {}",
                x[i]
            );
        }
        assert!(ulps(s[4], libm::sin(0.3)) <= 2.0 && ulps(c[4], libm::cos(0.3)) <= 2.0);
    }

    /// Exact values where the series and the reduction must give them, and NaN and ±∞
    /// (out of range: libm's answer, NaN).
    #[test]
    fn special_values() {
        let x = [0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        let (mut s, mut c) = ([9.0; 5], [9.0; 5]);
        sin_cos_into(&x, &mut s, &mut c);
        assert!(s[0] == 0.0 && s[0].is_sign_positive() && c[0] == 1.0);
        assert!(s[1] == 0.0 && s[1].is_sign_negative() && c[1] == 1.0);
        assert!(
            s[2..].iter().chain(&c[2..]).all(|v| v.is_nan()),
            "{s:?} {c:?}"
        );
        // a NaN among in-range values leaves the others right
        let x = [0.5, f64::NAN, 1.5];
        let mut c = [0.0; 3];
        cos_into(&x, &mut c);
        assert_eq!(c[0], libm::cos(0.5));
        assert!(c[1].is_nan());
        assert!((c[2] - libm::cos(1.5)).abs() < 1e-16);
    }

    #[test]
    #[should_panic(expected = "cos_into: x of 3, outputs of [2]")]
    fn mismatched_lengths_are_refused() {
        cos_into(&[1.0, 2.0, 3.0], &mut [0.0; 2]);
    }
}
