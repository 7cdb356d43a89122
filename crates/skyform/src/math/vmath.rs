//! Lane-wise transcendentals without tables or fused multiply-add, so every lane gives
//! the same bits on every instruction set: `exp`, `ln` and `pow` (x ≥ 0) in double-double
//! where it matters, and `sin_cos` with a three-part Cody–Waite reduction. Coefficients:
//! fdlibm (Sun, 1993: `e_log.c`, `k_sin.c`, `k_cos.c`) and the Taylor series of exp.
//!
//! Maximum errors against glibc 2.41, measured by the tests of this module over ≥ 10⁶
//! inputs each (see docs/performance.md): stated in the tests' bounds.

// fdlibm's coefficients are kept digit for digit as published
#![allow(clippy::excessive_precision)]
// lane loops index several arrays at once, the form the vectoriser takes whole
#![allow(clippy::needless_range_loop)]

use super::lanes::F;

const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1; // 0x3fe62e42_fee00000: 21 trailing zeros
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
const INV_LN2: f64 = std::f64::consts::LOG2_E;
/// 1.5·2⁵²: adding it rounds to an integer, held in the low mantissa bits.
const MAGIC: f64 = 6_755_399_441_055_744.0;
const MAGIC_BITS: u64 = 0x4338_0000_0000_0000;

// Each function is written for one lane, branch-free (conditions are selects), and
// applied to the W lanes by a loop that the compiler vectorises whole.

/// `if c { a } else { b }` written as a select.
#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// (a + b) exactly as hi + lo (Knuth's TwoSum).
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// (a + b) exactly as hi + lo when |a| ≥ |b| (Dekker's Fast2Sum).
#[inline(always)]
fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// Veltkamp split: a = hi + lo with 26-bit halves.
#[inline(always)]
fn split(a: f64) -> (f64, f64) {
    let c = a * 134_217_729.0; // 2^27 + 1
    let hi = c - (c - a);
    (hi, a - hi)
}

/// a·b exactly as hi + lo (Dekker's product, no FMA).
#[inline(always)]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// Round to the nearest integer (ties to even) for |x| < 2⁵¹, and that integer as i64 bits.
#[inline(always)]
fn round_int(x: f64) -> (f64, u64) {
    let t = x + MAGIC;
    (t - MAGIC, t.to_bits().wrapping_sub(MAGIC_BITS))
}

/// 2^k for k in [−1022, 1023] (i64 bits).
#[inline(always)]
fn pow2(k: u64) -> f64 {
    f64::from_bits(k.wrapping_add(1023) << 52)
}

/// e^(hi + lo) for |lo| ≪ |hi|; overflow gives +∞, underflow 0 (subnormal results
/// rounded twice), NaN stays NaN.
#[inline(always)]
fn exp_dd(hi: f64, lo: f64) -> f64 {
    let (k, ki) = round_int((hi * INV_LN2).clamp(-1100.0, 1100.0));
    // Cody–Waite: k·LN2_HI is exact and rh = hi − k·LN2_HI is exact (Sterbenz) for
    // |k| ≥ 1; the rest of the reduced argument is the small rl
    let rh = hi - k * LN2_HI;
    let rl = lo - k * LN2_LO;
    let r = rh + rl;
    // e^r = 1 + r + r²q(r), q the Taylor series from 1/2 to r¹¹/13! (|r| ≤ 0.35: the
    // next term is < 5e-18), summed so that only the last addition rounds at 1
    // Estrin's scheme (pairs, then r², r⁴, r⁸): a quarter of Horner's dependent chain
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p01 = 0.5 + r * (1.0 / 6.0);
    let p23 = 1.0 / 24.0 + r * (1.0 / 120.0);
    let p45 = 1.0 / 720.0 + r * (1.0 / 5_040.0);
    let p67 = 1.0 / 40_320.0 + r * (1.0 / 362_880.0);
    let p89 = 1.0 / 3_628_800.0 + r * (1.0 / 39_916_800.0);
    let p1011 = 1.0 / 479_001_600.0 + r * (1.0 / 6_227_020_800.0);
    let p03 = p01 + r2 * p23;
    let p47 = p45 + r2 * p67;
    let p811 = p89 + r2 * p1011;
    let q = (p03 + r4 * p47) + r8 * p811;
    let (s, e) = fast_two_sum(1.0, rh);
    let y = s + (e + (rl + r2 * q));
    // 2^k in two factors so that neither leaves the normal range
    let k1 = ((ki as i64) >> 1) as u64;
    let k2 = ki.wrapping_sub(k1);
    let y = y * pow2(k1) * pow2(k2);
    let y = sel(hi > 709.782_712_893_384, f64::INFINITY, y);
    let y = sel(hi < -745.2, 0.0, y);
    sel(hi.is_nan(), hi, y)
}

/// ln x as hi + lo (error ≈ 2⁻⁶⁵ relative) for finite x > 0.
#[inline(always)]
fn ln_dd(x: f64) -> (f64, f64) {
    // subnormals: scale by 2⁵⁴ first
    let tiny = x < f64::MIN_POSITIVE;
    let x = sel(tiny, x * 18_014_398_509_481_984.0, x);
    let bits = x.to_bits();
    let mant = bits & 0x000f_ffff_ffff_ffff;
    // m in [√½, √2): mantissas above √2's go to [√½, 1) with the exponent one up
    let big = mant > 0x0006_a09e_667f_3bcd;
    let m = f64::from_bits(
        mant | if big {
            0x3fe0_0000_0000_0000
        } else {
            0x3ff0_0000_0000_0000
        },
    );
    let e = (bits >> 52).wrapping_add(big as u64).wrapping_sub(1023);
    let e = f64::from_bits(MAGIC_BITS.wrapping_add(e)) - MAGIC;
    let e = sel(tiny, e - 54.0, e);
    // ln m = 2 atanh(s), s = (m − 1)/(m + 1); f = m − 1 is exact
    let f = m - 1.0;
    let (vh, vl) = fast_two_sum(1.0, m);
    let sh = f / vh;
    let (p, pe) = two_prod(sh, vh);
    let sl = (((f - p) - pe) - sh * vl) / vh;
    let z = sh * sh;
    // fdlibm e_log.c: R(z) ≈ 2/3 z + 2/5 z² + …, |2s + sR − ln m| < 2^−58.45
    // (Estrin's scheme: pairs, then z², z⁴)
    let z2 = z * z;
    let q12 = 6.666_666_666_666_735_130e-1 + z * 3.999_999_999_940_941_908e-1;
    let q34 = 2.857_142_874_366_239_149e-1 + z * 2.222_219_843_214_978_396e-1;
    let q56 = 1.818_357_216_161_805_012e-1 + z * 1.531_383_769_920_937_332e-1;
    let q57 = q56 + z2 * 1.479_819_860_511_658_591e-1;
    let r = z * ((q12 + z2 * q34) + (z2 * z2) * q57);
    let (h, hl) = two_sum(e * LN2_HI, sh + sh);
    let lo = hl + (e * LN2_LO + ((sl + sl) + sh * r));
    fast_two_sum(h, lo)
}

#[inline(always)]
fn ln1(x: f64) -> f64 {
    let (h, l) = ln_dd(x);
    let y = sel(x == 0.0, f64::NEG_INFINITY, h + l);
    let y = sel(x == f64::INFINITY, x, y);
    sel(x < 0.0 || x.is_nan(), f64::NAN, y)
}

#[inline(always)]
fn pow1(x: f64, y: f64) -> f64 {
    let safe = x > 0.0 && x < f64::INFINITY;
    let (h, l) = ln_dd(sel(safe, x, 1.0));
    let (ph, pl) = two_prod(y, h);
    let r = exp_dd(ph, pl + y * l);
    let at_zero = sel(y > 0.0, 0.0, f64::INFINITY);
    let r = sel(x == 0.0, sel(y == 0.0, 1.0, at_zero), r);
    let r = sel(x == f64::INFINITY, sel(y > 0.0, x, 0.0), r);
    sel(x.is_nan() || x < 0.0, f64::NAN, r)
}

/// e^x.
#[inline(always)]
pub fn exp<const W: usize>(x: F<W>) -> F<W> {
    let mut o = [0.0; W];
    for i in 0..W {
        o[i] = exp_dd(x.0[i], 0.0);
    }
    F(o)
}

/// ln x for x ≥ 0 (ln 0 = −∞, ln ∞ = ∞; negative or NaN give NaN).
#[inline(always)]
pub fn ln<const W: usize>(x: F<W>) -> F<W> {
    let mut o = [0.0; W];
    for i in 0..W {
        o[i] = ln1(x.0[i]);
    }
    F(o)
}

/// x^y for x ≥ 0 and finite y: e^{y ln x} with ln x and the product in double-double.
/// 0^y = 0 for y > 0, ∞ for y < 0, 1 for y = 0 (as `f64::powf`); x = 1 gives 1 exactly.
#[inline(always)]
pub fn pow<const W: usize>(x: F<W>, y: F<W>) -> F<W> {
    let mut o = [0.0; W];
    for i in 0..W {
        o[i] = pow1(x.0[i], y.0[i]);
    }
    F(o)
}

/// x^y for one exponent.
#[inline(always)]
pub fn powf<const W: usize>(x: F<W>, y: f64) -> F<W> {
    let mut o = [0.0; W];
    for i in 0..W {
        o[i] = pow1(x.0[i], y);
    }
    F(o)
}

const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11; // next 33 bits
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21; // next 33 bits
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32; // π/2 − the three above
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// Beyond this |x| the reduction leaves lanes to glibc (k·PIO2_i stops being exact).
pub const SIN_COS_MAX: f64 = 1.0e6;

#[inline(always)]
fn sin_cos1(x: f64) -> (f64, f64) {
    let (k, ki) = round_int(x.clamp(-SIN_COS_MAX, SIN_COS_MAX) * TWO_OVER_PI);
    // x − kπ/2 as hi + lo: k·PIO2_i are exact for |k| < 2²⁰, x − k·PIO2_1 is exact
    let r = x - k * PIO2_1;
    let (t, e1) = two_sum(r, -(k * PIO2_2));
    let (hi, e2) = two_sum(t, -(k * PIO2_3));
    let (hi, lo) = fast_two_sum(hi, (e1 + e2) - k * PIO2_3T);
    let z = hi * hi;
    // fdlibm k_sin.c with the tail lo
    let v = z * hi;
    let rs = 8.333_333_333_322_489_461_24e-3
        + z * (-1.984_126_982_985_794_931_34e-4
            + z * (2.755_731_370_707_006_767_89e-6
                + z * (-2.505_076_025_340_686_341_95e-8 + z * 1.589_690_995_211_550_102_21e-10)));
    let s = hi - ((z * (0.5 * lo - v * rs) - lo) - v * -1.666_666_666_666_663_243_48e-1);
    // fdlibm k_cos.c with the tail lo
    let rc = z
        * (4.166_666_666_666_660_190_37e-2
            + z * (-1.388_888_888_887_410_957_49e-3
                + z * (2.480_158_728_947_672_941_78e-5
                    + z * (-2.755_731_435_139_066_330_35e-7
                        + z * (2.087_572_321_298_174_827_90e-9
                            + z * -1.135_964_755_778_819_482_65e-11)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + (z * rc - hi * lo));
    // quadrant k mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s)
    let q = ki & 3;
    let (sn, cs) = (sel(q & 1 == 1, c, s), sel(q & 1 == 1, s, c));
    (sel(q & 2 == 2, -sn, sn), sel((q + 1) & 2 == 2, -cs, cs))
}

/// (sin x, cos x) for |x| ≤ [`SIN_COS_MAX`]; larger or non-finite lanes are computed by
/// glibc (`f64::sin_cos`) lane by lane.
#[inline(always)]
pub fn sin_cos<const W: usize>(x: F<W>) -> (F<W>, F<W>) {
    let (mut sn, mut cs) = ([0.0; W], [0.0; W]);
    let mut wide = false;
    for i in 0..W {
        (sn[i], cs[i]) = sin_cos1(x.0[i]);
        wide |= x.0[i].abs() > SIN_COS_MAX || x.0[i].is_nan();
    }
    if wide {
        for i in 0..W {
            if x.0[i].abs() > SIN_COS_MAX || x.0[i].is_nan() {
                (sn[i], cs[i]) = x.0[i].sin_cos();
            }
        }
    }
    (F(sn), F(cs))
}

#[cfg(test)]
mod tests {
    use super::super::lanes::L;
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Distance in units in the last place between two finite doubles of one sign.
    fn ulp(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        if !a.is_finite() || !b.is_finite() {
            return f64::INFINITY;
        }
        let (ia, ib) = (a.to_bits() as i64, b.to_bits() as i64);
        if (ia < 0) != (ib < 0) {
            // opposite signs near zero: count through zero
            return ((ia & i64::MAX) + (ib & i64::MAX)) as f64;
        }
        (ia - ib).unsigned_abs() as f64
    }

    /// Largest ulp distance of `ours` from `glibc` over `n` inputs drawn by `draw`.
    fn worst(
        n: usize,
        seed: u64,
        draw: impl Fn(&mut ChaCha8Rng) -> f64,
        ours: impl Fn(F) -> F,
        glibc: impl Fn(f64) -> f64,
    ) -> (f64, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut max, mut at) = (0.0f64, 0.0);
        for _ in 0..n / L {
            let x: F = F(std::array::from_fn(|_| draw(&mut rng)));
            let y = ours(x);
            for i in 0..L {
                let u = ulp(y.0[i], glibc(x.0[i]));
                if u > max {
                    (max, at) = (u, x.0[i]);
                }
            }
        }
        (max, at)
    }

    fn log_uniform(lo: f64, hi: f64) -> impl Fn(&mut ChaCha8Rng) -> f64 {
        move |r| (lo.ln() + r.random::<f64>() * (hi.ln() - lo.ln())).exp()
    }

    const N: usize = 1 << 20;

    #[test]
    fn exp_is_within_one_ulp_of_glibc() {
        let (u, at) = worst(N, 1, |r| r.random_range(-745.0..709.7), exp, f64::exp);
        assert!(u <= 1.0, "exp: {u} ulp at {at}");
        let (u, at) = worst(N, 2, |r| r.random_range(-30.0..5.0), exp, f64::exp);
        assert!(u <= 1.0, "exp: {u} ulp at {at}");
        let x = F([0.0, -0.0, 1.0, -1.0, 710.0, -800.0, f64::NAN, f64::INFINITY]);
        let y = exp(x);
        assert_eq!(
            &y.0[..6],
            &[1.0, 1.0, 1f64.exp(), (-1f64).exp(), f64::INFINITY, 0.0]
        );
        assert!(y.0[6].is_nan());
    }

    #[test]
    fn ln_is_within_one_ulp_of_glibc() {
        let (u, at) = worst(N, 3, log_uniform(1e-300, 1e300), ln, f64::ln);
        assert!(u <= 1.0, "ln: {u} ulp at {at}");
        let (u, at) = worst(N, 4, |r| r.random_range(0.5..2.0), ln, f64::ln);
        assert!(u <= 1.0, "ln: {u} ulp at {at}");
        let y = ln(F([0.0, 1.0, 2.0, f64::INFINITY, -1.0, 5e-324, 1e-310, 0.5]));
        assert_eq!(y.0[0], f64::NEG_INFINITY);
        assert_eq!(&y.0[1..4], &[0.0, 2f64.ln(), f64::INFINITY]);
        assert!(y.0[4].is_nan());
        assert_eq!(&y.0[5..], &[5e-324f64.ln(), 1e-310f64.ln(), 0.5f64.ln()]);
    }

    #[test]
    fn pow_is_within_one_ulp_of_glibc_for_the_laws_exponents() {
        // the exponents of eq 25–35 and 46–53 (η/2, −η/2, 1 + η₂, −η) and random ones
        for (k, y) in [0.175, -0.175, 0.125, 0.075, 1.35, -0.35, 0.35, 2.0 / 1.65]
            .into_iter()
            .enumerate()
        {
            let f = |x| powf(x, y);
            let (u, at) = worst(N / 4, 10 + k as u64, log_uniform(1e-30, 1e6), f, |x| {
                x.powf(y)
            });
            assert!(u <= 1.0, "pow(x, {y}): {u} ulp at {at}");
            let (u, at) = worst(N / 8, 20 + k as u64, log_uniform(1e-300, 1e300), f, |x| {
                x.powf(y)
            });
            assert!(u <= 1.0, "pow(x, {y}): {u} ulp at {at}");
        }
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        let mut max = 0.0f64;
        for _ in 0..N / L {
            let x: F = F(std::array::from_fn(|_| log_uniform(1e-12, 1e3)(&mut rng)));
            let y: F = F(std::array::from_fn(|_| rng.random_range(-3.0..3.0)));
            let r = pow(x, y);
            for i in 0..L {
                max = max.max(ulp(r.0[i], x.0[i].powf(y.0[i])));
            }
        }
        assert!(max <= 1.0, "pow(x, y) random: {max} ulp");
        let r = pow(
            F([0.0, 0.0, 0.0, 1.0, f64::INFINITY, 4.0, -1.0, f64::NAN]),
            F([1.35, -0.35, 0.0, 0.7, 0.5, 0.5, 0.5, 0.5]),
        );
        assert_eq!(
            &r.0[..6],
            &[0.0, f64::INFINITY, 1.0, 1.0, f64::INFINITY, 2.0]
        );
        assert!(r.0[6].is_nan() && r.0[7].is_nan());
    }

    #[test]
    fn sin_cos_are_within_one_ulp_of_glibc() {
        for (seed, lo, hi) in [(40, -1.6, 1.6), (41, -100.0, 100.0), (42, -1e6, 1e6)] {
            let draw = move |r: &mut ChaCha8Rng| r.random_range(lo..hi);
            let (u, at) = worst(N, seed, draw, |x| sin_cos(x).0, f64::sin);
            assert!(u <= 1.0, "sin: {u} ulp at {at}");
            let (u, at) = worst(N, seed, draw, |x| sin_cos(x).1, f64::cos);
            assert!(u <= 1.0, "cos: {u} ulp at {at}");
        }
        // near multiples of π/2, where the reduction cancels
        let draw = |r: &mut ChaCha8Rng| {
            let k = r.random_range(-1000i32..1000) as f64;
            k * std::f64::consts::FRAC_PI_2 + r.random_range(-1e-6..1e-6)
        };
        let (u, at) = worst(N / 4, 43, draw, |x| sin_cos(x).0, f64::sin);
        assert!(u <= 1.0, "sin near kπ/2: {u} ulp at {at}");
        let (u, at) = worst(N / 4, 43, draw, |x| sin_cos(x).1, f64::cos);
        assert!(u <= 1.0, "cos near kπ/2: {u} ulp at {at}");
        let x = F([0.0, -0.0, 1e300, f64::NAN, f64::INFINITY, 1e-300, 3.0, -3.0]);
        let (s, c) = sin_cos(x);
        for i in [0, 1, 2, 5, 6, 7] {
            assert_eq!((s.0[i], c.0[i]), x.0[i].sin_cos(), "lane {i}");
        }
        assert!(s.0[3].is_nan() && c.0[4].is_nan());
    }
}
