//! `sin x` and `cos x` together, inlinable: the constitutive relations take
//! one `sin_cos(ψ)` per evaluation point (issue 12: the library call was
//! ≈ 114 instructions of a ≈ 370-instruction strain evaluation).
//!
//! The argument reduction (Cody–Waite with π/2 in three 33-bit parts,
//! rounds added only under cancellation) and the polynomial kernels on
//! `|r| ≤ π/4` are those of FreeBSD's msun (`e_rem_pio2.c`, `k_sin.c`,
//! `k_cos.c`, as in musl), whose error is below 1 ulp; against the
//! platform's `f64::sin_cos` the results differ by at most 1 ulp (tested
//! below). `|x| ≥ 1e6` (where three parts no longer suffice) and
//! non-finite `x` go to `f64::sin_cos`.
//!
//! Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//! Developed at SunPro, a Sun Microsystems, Inc. business.
//! Permission to use, copy, modify, and distribute this software is freely
//! granted, provided that this notice is preserved.

// the kernels' coefficients as published
#![allow(clippy::excessive_precision)]

use std::f64::consts::FRAC_PI_4;

/// `2/π` (msun's `invpio2`, the same double).
const INVPIO2: f64 = std::f64::consts::FRAC_2_PI;
/// First 33 bits of `π/2`.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
/// `π/2 − PIO2_1`.
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
/// Second 33 bits of `π/2`.
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
/// `π/2 − (PIO2_1 + PIO2_2)`.
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
/// Third 33 bits of `π/2`.
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
/// `π/2 − (PIO2_1 + PIO2_2 + PIO2_3)`.
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
/// `1.5·2⁵²`: `(y + TOINT) − TOINT` rounds `|y| < 2⁵¹` to an integer.
const TOINT: f64 = 1.5 / f64::EPSILON;
/// Largest `|x|` of the inline path (`n = round(2x/π) < 2²⁰`: the products
/// `n·PIO2_k` stay exact).
const FAST_MAX: f64 = 1e6;

/// `(sin x, cos x)`, within 1 ulp (see the module notes).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= FRAC_PI_4 {
        // no reduction (the section angles of most links stay here)
        return (k_sin0(x), k_cos0(x));
    }
    reduced(x)
}

/// [`sin_cos`] for `|x| > π/4`.
#[inline(never)]
fn reduced(x: f64) -> (f64, f64) {
    if x.abs() >= FAST_MAX || x.is_nan() {
        return x.sin_cos();
    }
    let (n, y0, y1) = rem_pio2(x);
    let s = k_sin(y0, y1);
    let c = k_cos(y0, y1);
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `x = n·π/2 + y0 + y1` with `|y0 + y1| ≲ π/4` (`|x| < FAST_MAX`); `n`
/// modulo 4.
#[inline]
fn rem_pio2(x: f64) -> (u64, f64, f64) {
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    // the integer n sits in the low mantissa bits of `t` (two's complement)
    let t = x * INVPIO2 + TOINT;
    let fnum = t - TOINT;
    // exact: |fnum| < 2²⁰ and x − fnum·PIO2_1 is exact (Sterbenz)
    let mut r = x - fnum * PIO2_1;
    let mut w = fnum * PIO2_1T;
    let mut y0 = r - w;
    let ex = exponent(x);
    if ex - exponent(y0) > 16 {
        // cancellation: second round, good to 118 bits
        let t = r;
        w = fnum * PIO2_2;
        r = t - w;
        w = fnum * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if ex - exponent(y0) > 49 {
            // third round, good to 151 bits
            let t = r;
            w = fnum * PIO2_3;
            r = t - w;
            w = fnum * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (t.to_bits() & 3, y0, y1)
}

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `sin x` for `|x| ≤ π/4` (`k_sin.c` with `iy = 0`).
#[inline(always)]
fn k_sin0(x: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x + v * (S1 + z * r)
}

/// `cos x` for `|x| ≤ π/4` (`k_cos.c` with `y = 0`).
#[inline(always)]
fn k_cos0(x: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + z * r)
}

/// `sin(x + y)` for `|x| ≤ π/4`, `|y|` below half an ulp of `x`.
#[inline]
fn k_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// `cos(x + y)` for `|x| ≤ π/4`, `|y|` below half an ulp of `x`.
#[inline]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place (ordered bit patterns; `±0`
    /// are one value).
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |v: f64| {
            let b = v.to_bits() as i64;
            if b < 0 {
                -(b & i64::MAX)
            } else {
                b
            }
        };
        key(a).abs_diff(key(b))
    }

    fn check(x: f64) -> u64 {
        let (s, c) = sin_cos(x);
        let (s0, c0) = x.sin_cos();
        let d = ulps(s, s0).max(ulps(c, c0));
        assert!(d <= 1, "x = {x:e}: ({s:e}, {c:e}) against ({s0:e}, {c0:e})");
        d
    }

    #[test]
    fn sin_cos_is_within_one_ulp_of_the_library() {
        let mut off = 0;
        let mut count = 0;
        // a deterministic sweep of |x| ≤ 40 (several turns of a crank) and
        // of decades up to the inline limit, both signs
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200_000 {
            let x = 80.0 * uniform() - 40.0;
            off += check(x);
            // the unreduced path, and its edge at π/4
            off += check(2.0 * uniform() - 1.0);
            count += 2;
        }
        let pi4 = std::f64::consts::FRAC_PI_4;
        let mut x = f64::from_bits(pi4.to_bits() - 8);
        for _ in 0..16 {
            off += check(x) + check(-x);
            count += 2;
            x = f64::from_bits(x.to_bits() + 1);
        }
        for k in -300..=5 {
            for _ in 0..200 {
                let x = (1.0 + uniform()) * 10f64.powi(k);
                off += check(x) + check(-x);
                count += 2;
            }
        }
        // next to multiples of π/2, where the reduction cancels (the
        // second and third rounds), up to n ≈ 6e5
        for n in (1..600_000).step_by(997) {
            let m = n as f64 * std::f64::consts::FRAC_PI_2;
            let mut x = m;
            for _ in 0..4 {
                off += check(x) + check(-x);
                count += 2;
                x = f64::from_bits(x.to_bits() + 1);
            }
        }
        // exact values and the library path
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for x in [1e6, -3e7, 1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(s.to_bits() == s0.to_bits() && c.to_bits() == c0.to_bits());
        }
        // measured: 26 767 of the 527 248 results differ from glibc's (by one
        // ulp), the others are bit-identical
        assert!(off <= count);
    }
}
