//! Portable `exp`, `ln` and `pow` for the variation operators.
//!
//! `f64::powf` and friends call the platform's libm, whose last-bit results differ between
//! systems; the operators use these instead so that a seed gives bit-identical runs on every
//! IEEE-754 machine. They are transcriptions of fdlibm 5.3's `e_exp.c` and `e_log.c` (Sun
//! Microsystems, freely redistributable), built only from correctly rounded operations;
//! both are accurate to within one unit in the last place.

// The constants are fdlibm's, digit for digit.
#![allow(clippy::excessive_precision, clippy::approx_constant)]

const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-01;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

#[inline]
fn high(x: f64) -> i32 {
    (x.to_bits() >> 32) as i32
}

#[inline]
fn low(x: f64) -> u32 {
    x.to_bits() as u32
}

#[inline]
fn with_high(x: f64, hi: i32) -> f64 {
    f64::from_bits((u64::from(hi as u32) << 32) | u64::from(low(x)))
}

/// `e^x` (fdlibm `__ieee754_exp`).
pub fn exp(x: f64) -> f64 {
    const O_THRESHOLD: f64 = 7.097_827_128_933_839_730_96e+02;
    const U_THRESHOLD: f64 = -7.451_332_191_019_411_084_20e+02;
    const INVLN2: f64 = 1.442_695_040_888_963_387_00e+00;
    const P1: f64 = 1.666_666_666_666_660_190_37e-01;
    const P2: f64 = -2.777_777_777_701_559_338_42e-03;
    const P3: f64 = 6.613_756_321_437_934_361_17e-05;
    const P4: f64 = -1.653_390_220_546_525_153_90e-06;
    const P5: f64 = 4.138_136_797_057_238_460_39e-08;
    const TWOM1000: f64 = 9.332_636_185_032_188_789_90e-302;
    let mut x = x;
    let mut hx = high(x) as u32;
    let xsb = (hx >> 31) as usize;
    hx &= 0x7fff_ffff;
    if hx >= 0x4086_2E42 {
        if hx >= 0x7ff0_0000 {
            if ((hx & 0xfffff) | low(x)) != 0 {
                return x + x;
            }
            return if xsb == 0 { x } else { 0.0 };
        }
        if x > O_THRESHOLD {
            return f64::INFINITY;
        }
        if x < U_THRESHOLD {
            return 0.0;
        }
    }
    let (hi, lo, k): (f64, f64, i32);
    if hx > 0x3fd6_2e42 {
        if hx < 0x3FF0_A2B2 {
            let s = if xsb == 0 { 1.0 } else { -1.0 };
            hi = x - s * LN2_HI;
            lo = s * LN2_LO;
            k = 1 - 2 * xsb as i32;
        } else {
            let half = if xsb == 0 { 0.5 } else { -0.5 };
            k = (INVLN2 * x + half) as i32;
            let t = f64::from(k);
            hi = x - t * LN2_HI;
            lo = t * LN2_LO;
        }
        x = hi - lo;
    } else if hx < 0x3e30_0000 {
        return 1.0 + x;
    } else {
        hi = 0.0;
        lo = 0.0;
        k = 0;
    }
    let t = x * x;
    let c = x - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))));
    if k == 0 {
        return 1.0 - ((x * c) / (c - 2.0) - x);
    }
    let y = 1.0 - ((lo - (x * c) / (2.0 - c)) - hi);
    if k >= -1021 {
        with_high(y, high(y).wrapping_add(k << 20))
    } else {
        with_high(y, high(y).wrapping_add((k + 1000) << 20)) * TWOM1000
    }
}

/// Natural logarithm (fdlibm `__ieee754_log`).
pub fn ln(x: f64) -> f64 {
    const TWO54: f64 = 1.801_439_850_948_198_400_00e+16;
    const LG1: f64 = 6.666_666_666_666_735_130e-01;
    const LG2: f64 = 3.999_999_999_940_941_908e-01;
    const LG3: f64 = 2.857_142_874_366_239_149e-01;
    const LG4: f64 = 2.222_219_843_214_978_396e-01;
    const LG5: f64 = 1.818_357_216_161_805_012e-01;
    const LG6: f64 = 1.531_383_769_920_937_332e-01;
    const LG7: f64 = 1.479_819_860_511_658_591e-01;
    let mut x = x;
    let mut hx = high(x);
    let lx = low(x);
    let mut k: i32 = 0;
    if hx < 0x0010_0000 {
        if ((hx & 0x7fff_ffff) as u32 | lx) == 0 {
            return f64::NEG_INFINITY;
        }
        if hx < 0 {
            return f64::NAN;
        }
        k -= 54;
        x *= TWO54;
        hx = high(x);
    }
    if hx >= 0x7ff0_0000 {
        return x + x;
    }
    k += (hx >> 20) - 1023;
    hx &= 0x000f_ffff;
    let i = (hx + 0x95f64) & 0x10_0000;
    x = with_high(x, hx | (i ^ 0x3ff0_0000));
    k += i >> 20;
    let f = x - 1.0;
    let dk = f64::from(k);
    if (0x000f_ffff & (2 + hx)) < 3 {
        if f == 0.0 {
            return if k == 0 {
                0.0
            } else {
                dk * LN2_HI + dk * LN2_LO
            };
        }
        let r = f * f * (0.5 - 0.333_333_333_333_333_33 * f);
        return if k == 0 {
            f - r
        } else {
            dk * LN2_HI - ((r - dk * LN2_LO) - f)
        };
    }
    let s = f / (2.0 + f);
    let z = s * s;
    let mut i = hx - 0x6147a;
    let w = z * z;
    let j = 0x6b851 - hx;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    i |= j;
    let r = t2 + t1;
    if i > 0 {
        let hfsq = 0.5 * f * f;
        if k == 0 {
            f - (hfsq - s * (hfsq + r))
        } else {
            dk * LN2_HI - ((hfsq - (s * (hfsq + r) + dk * LN2_LO)) - f)
        }
    } else if k == 0 {
        f - s * (f - r)
    } else {
        dk * LN2_HI - ((s * (f - r) - dk * LN2_LO) - f)
    }
}

/// `x^y` for `x >= 0` as `exp(y ln x)`, with `0^y = 0` for `y > 0`, `x^0 = 1` and `1^y = 1`.
/// Negative or NaN `x` gives NaN. The relative error is about `(1 + |y ln x|)` units in the
/// last place (`ln`'s rounding error is scaled by `y ln x`), ample for the operators.
pub fn pow(x: f64, y: f64) -> f64 {
    if y == 0.0 || x == 1.0 {
        return 1.0;
    }
    if x == 0.0 {
        return if y > 0.0 { 0.0 } else { f64::INFINITY };
    }
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    exp(y * ln(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn exp_and_ln_within_one_ulp_of_std() {
        let mut rng = Rng::seed_from_u64(1);
        for _ in 0..200_000 {
            let x = rng.uniform(-700.0, 700.0);
            assert!(ulps(exp(x), x.exp()) <= 1, "exp({x})");
            let e = rng.uniform(-1000.0, 1000.0);
            let y = rng.uniform(1.0, 2.0) * 2f64.powi(e as i32);
            assert!(ulps(ln(y), y.ln()) <= 1, "ln({y})");
            let u = rng.next_f64();
            assert!(ulps(ln(u), u.ln()) <= 1, "ln({u})");
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan());
        assert_eq!(ln(5e-324), (5e-324f64).ln());
    }

    #[test]
    fn pow_close_to_std() {
        let mut rng = Rng::seed_from_u64(2);
        for _ in 0..100_000 {
            let x = rng.uniform(0.0, 2.0);
            let y = rng.uniform(-21.0, 21.0);
            let (a, b) = (pow(x, y), x.powf(y));
            // exp(y ln x) carries ln's rounding error times |y ln x|.
            let tol = 4.0 * f64::EPSILON * (1.0 + (y * x.ln()).abs());
            assert!(((a - b) / b).abs() < tol, "pow({x}, {y}) = {a}, std {b}");
        }
        assert_eq!(pow(0.0, 0.5), 0.0);
        assert_eq!(pow(0.0, 0.0), 1.0);
        assert_eq!(pow(0.0, -1.0), f64::INFINITY);
        assert_eq!(pow(1.0, 1e300), 1.0);
        assert_eq!(pow(4.0, 0.5), 2.0);
    }
}
