//! Sines and cosines of many `f64` angles at once, for the prologue of generated code.
//!
//! A generated function needs `sin qⱼ` and `cos qⱼ` of every joint angle before anything else;
//! one system-library `sincos` call per angle costs about as much as the rest of a mass
//! matrix. [`sin_cos_array`] evaluates all of them together, four lanes at a time, with
//! branch-free straight-line code that the compiler interleaves and vectorizes across the
//! angles (chunks of four lanes, a remainder of one or two angles as two lanes):
//!
//! * reduction `x = n·π/2 + r`, `|r| ≲ π/4`, after fdlibm's `__ieee754_rem_pio2` (Sun
//!   Microsystems, 1993; the same constants in musl's `__rem_pio2.c`): `n = round(2x/π)`, and
//!   `r = y₀ + y₁` from fdlibm's first round (π/2 as a 33-bit part, whose product with `n` is
//!   exact for `n < 2²⁰`, and a 53-bit tail: 85 bits), vector code on every lane; a lane whose
//!   difference cancelled more than 14 bits of `x` (next to a multiple of π/2, or any
//!   `|x| > 12 868`) takes the long reduction instead, π/2 in three 33-bit parts and a 53-bit
//!   tail (152 bits) summed as a double-double with error-free two-sums, so that `r` keeps
//!   full relative precision right next to multiples of π/2;
//! * the kernels `__kernel_sin(y₀, y₁)` and `__kernel_cos(y₀, y₁)` of fdlibm (`k_sin.c`,
//!   `k_cos.c`; musl's `__sin.c`, `__cos.c`): minimax polynomials of degree 13 and 14 on
//!   `[−π/4, π/4]` with `|sin x / x − P(x²)| ≤ 2^−58` and `|cos x − (1 − x²/2 + x⁴ Q(x²))| ≤
//!   2^−58`, each within one unit in the last place;
//! * the quadrant `n mod 4` picks `±sin r` or `±cos r`, and `sin(−x) = −sin x`.
//!
//! Arguments with `|x| > 2¹⁹·π/2 ≈ 823 550` (far beyond any joint angle), NaN and ±∞ are
//! handed to the system library (`f64::sin_cos`), so they get exactly what they got before.
//!
//! Accuracy against the system library (glibc 2.x, itself within 1 ulp and almost always
//! correctly rounded), measured by this module's tests in units in the last place of the
//! reference: at most **1 ulp** on 200 000 random arguments in `[−10⁴, 10⁴]`, on arguments
//! within four doubles of `kπ/2` for every `k` with `|kπ/2| ≤ 10⁴` (where the result is tiny),
//! on `[−π/4, π/4]`, on `[−10, 10]` and `[−LIMIT, LIMIT]`, and bit-equal on tiny and subnormal
//! arguments and ±0; the tests assert exactly that. The values therefore differ from
//! the system library's in the last bit for some arguments. (The `wide` crate's `f64x4::sin_cos`,
//! which the lane type `WideF64x4` uses, measured the same way: 2 ulp on `[−10⁴, 10⁴]` but
//! 1 091 ulp next to multiples of π/2, from its three-part π/2 of about 100 bits; hence this
//! reduction.) Code that must match another
//! evaluation bit for bit must use the same routine (the run-time compiler and the expression
//! interpreter do).
//!
//! [`sin_cos_of`] and [`simd_sin_cos_of`] are the generic forms generated code calls: for
//! `f64` they are [`sin_cos_array`], for every other scalar (`f32`, dual numbers, lane types)
//! `T::sin_cos` / `T::simd_sin_cos` angle by angle as before. The choice is made by the type
//! (a `dyn Any` downcast the compiler resolves), not at run time.

// The argument reduction and the kernels are derived from fdlibm (e_rem_pio2.c, k_sin.c,
// k_cos.c), whose notice is kept as it asks:
// ====================================================
// Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//
// Developed at SunPro, a Sun Microsystems, Inc. business.
// Permission to use, copy, modify, and distribute this
// software is freely granted, provided that this notice
// is preserved.
// ====================================================

use core::any::Any;

use nalgebra::{RealField, SimdRealField};

/// The largest `|x|` evaluated here, `2¹⁹·π/2` rounded down: `n = round(2|x|/π) < 2¹⁹ + 1`
/// keeps every product of `n` with a 33-bit part of π/2 exact. Beyond it, the system library.
pub const LIMIT: f64 = 823_549.0;

/// `2/π` (fdlibm's `invpio2`).
const INV_PIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
/// The first 33 bits of π/2 (fdlibm's `pio2_1`).
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
/// π/2 − `PIO2_1` to 53 bits (`pio2_1t`).
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
/// The next 33 bits (`pio2_2`).
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
/// The next 33 bits (`pio2_3`).
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
/// π/2 − `PIO2_1` − `PIO2_2` − `PIO2_3` to 53 bits (`pio2_3t`).
const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
/// `2⁻¹⁴`: a short reduction `y₀` below `x·2⁻¹⁴` has cancelled more than 14 bits.
const CANCELLED: f64 = 1.0 / 16384.0;
/// `1.5·2⁵²`: adding it rounds to an integer, left in the low bits of the sum.
const SHIFTER: f64 = 6_755_399_441_055_744.0;

// fdlibm's `__kernel_sin` coefficients (k_sin.c).
const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
// fdlibm's `__kernel_cos` coefficients (k_cos.c).
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

const SIGN: u64 = 1 << 63;

/// `a + b = s + e` exactly (Knuth's two-sum).
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `x − n·π/2 = y₀ + y₁` to 85 bits, `n = round(2x/π)` (fdlibm's first round: one exact
/// product and difference, the second product to 53 bits), for `0 ≤ x ≤ LIMIT`; with whether
/// the difference cancelled more than 14 bits of `x`, so that 85 bits might not leave 53 and
/// [`reduce_long`] must be used.
#[inline(always)]
fn reduce_short(x: f64) -> (f64, f64, u64, bool) {
    let t = x * INV_PIO2 + SHIFTER;
    let n = t - SHIFTER;
    let r = x - n * PIO2_1;
    let w = n * PIO2_1T;
    let y0 = r - w;
    let y1 = (r - y0) - w;
    (y0, y1, t.to_bits(), y0.abs() < x * CANCELLED)
}

/// `x − n·π/2 = y₀ + y₁` to 152 bits for `0 ≤ x ≤ LIMIT`: the first product and difference are
/// exact (Sterbenz), the next two products exact, their differences carried by two-sums.
#[inline(never)]
fn reduce_long(x: f64) -> (f64, f64, u64) {
    let t = x * INV_PIO2 + SHIFTER;
    let n = t - SHIFTER;
    let r = x - n * PIO2_1;
    let (h, e1) = two_sum(r, -(n * PIO2_2));
    let (h, e2) = two_sum(h, -(n * PIO2_3));
    let tail = (e1 + e2) - n * PIO2_3T;
    let y0 = h + tail;
    (y0, (h - y0) + tail, t.to_bits())
}

/// `(sin x, cos x)` from `x − n·π/2 = y₀ + y₁` (`|y₀| ≲ π/4`) and the low bits of `n`:
/// fdlibm's `__kernel_sin(y₀, y₁, 1)` and `__kernel_cos(y₀, y₁)`, swapped for odd `n` and
/// negated by the quadrant.
#[inline(always)]
fn finish(y0: f64, y1: f64, quadrant: u64) -> (f64, f64) {
    let z = y0 * y0;
    let w = z * z;
    let rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y0;
    let sin = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1);
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + (((1.0 - one_minus) - hz) + (z * rc - y0 * y1));
    let swap = quadrant & 1 == 1;
    let (s, c) = if swap { (cos, sin) } else { (sin, cos) };
    let s_sign = (quadrant & 2) << 62;
    let c_sign = ((quadrant + 1) & 2) << 62;
    (
        f64::from_bits(s.to_bits() ^ s_sign),
        f64::from_bits(c.to_bits() ^ c_sign),
    )
}

/// Whether `x` is in `[−LIMIT, LIMIT]` (not NaN).
#[inline(always)]
fn fast(x: f64) -> bool {
    x.abs() <= LIMIT
}

/// `L` lanes (four, or two for a remainder of one or two angles): the short reduction on every lane (the long one for a lane next to a multiple
/// of π/2), the kernels, then the system library for the lanes outside `[−LIMIT, LIMIT]`
/// (NaN included). Each lane's result depends on its own argument only.
#[inline(always)]
fn sin_cos_lanes<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let mut a = [0.0; L];
    let mut y = [(0.0, 0.0, 0u64); L];
    let mut long = [false; L];
    let mut outside = false;
    let mut any_long = false;
    for k in 0..L {
        let ak = x[k].abs();
        let inside = fast(x[k]);
        outside |= !inside;
        a[k] = if inside { ak } else { 0.0 };
        let (y0, y1, n, cancelled) = reduce_short(a[k]);
        y[k] = (y0, y1, n);
        long[k] = cancelled;
        any_long |= cancelled;
    }
    if any_long {
        for k in 0..L {
            if long[k] {
                y[k] = reduce_long(a[k]);
            }
        }
    }
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    for k in 0..L {
        let (sa, ca) = finish(y[k].0, y[k].1, y[k].2);
        s[k] = f64::from_bits(sa.to_bits() ^ (x[k].to_bits() & SIGN));
        c[k] = ca;
    }
    if outside {
        for k in 0..L {
            if !fast(x[k]) {
                (s[k], c[k]) = x[k].sin_cos();
            }
        }
    }
    (s, c)
}

/// `(sin xₖ, cos xₖ)` of every angle (see the [module docs](self) for the method and its
/// accuracy: within 1 ulp of the system library on `|x| ≤ 10⁴`).
#[inline]
pub fn sin_cos_array<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    // Chunks of four, the last one or two angles as a chunk of two, a chunk padded with zeros
    // element by element (the loops unroll completely for a constant N, with no memcpy).
    let mut i = 0;
    while i < N {
        if N - i > 2 {
            let lanes: [f64; 4] = core::array::from_fn(|k| if i + k < N { x[i + k] } else { 0.0 });
            let (s4, c4) = sin_cos_lanes(lanes);
            for k in 0..4 {
                if i + k < N {
                    s[i + k] = s4[k];
                    c[i + k] = c4[k];
                }
            }
            i += 4;
        } else {
            let lanes: [f64; 2] = core::array::from_fn(|k| if i + k < N { x[i + k] } else { 0.0 });
            let (s2, c2) = sin_cos_lanes(lanes);
            for k in 0..2 {
                if i + k < N {
                    s[i + k] = s2[k];
                    c[i + k] = c2[k];
                }
            }
            i += 2;
        }
    }
    (s, c)
}

/// `(sin x, cos x)` of one angle by the same method as [`sin_cos_array`] (bit for bit).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ([s], [c]) = sin_cos_array([x]);
    (s, c)
}

/// `x` as a `B` when `A` and `B` are the same type.
#[inline(always)]
fn same<A: 'static, B: 'static + Copy>(x: &A) -> Option<B> {
    (x as &dyn Any).downcast_ref::<B>().copied()
}

/// The pairs of [`sin_cos_array`] for `f64`.
#[inline(always)]
fn f64_pairs<T: 'static + Copy, const N: usize>(x: &[T; N]) -> Option<[(T, T); N]> {
    let x: [f64; N] = same(x)?;
    let (s, c) = sin_cos_array(x);
    same(&core::array::from_fn::<(f64, f64), N, _>(|k| (s[k], c[k])))
}

/// `(sin xₖ, cos xₖ)` of every angle: [`sin_cos_array`] for `f64`, `T::sin_cos` otherwise.
#[inline]
pub fn sin_cos_of<T: RealField + Copy, const N: usize>(x: [T; N]) -> [(T, T); N] {
    f64_pairs(&x).unwrap_or_else(|| x.map(|v| v.sin_cos()))
}

/// `(sin xₖ, cos xₖ)` of every angle: [`sin_cos_array`] for `f64`, `T::simd_sin_cos`
/// otherwise (lane types keep their own vector code).
#[inline]
pub fn simd_sin_cos_of<T: SimdRealField + Copy, const N: usize>(x: [T; N]) -> [(T, T); N] {
    f64_pairs(&x).unwrap_or_else(|| x.map(|v| v.simd_sin_cos()))
}

/// `sin x`: [`sin_cos`]'s sine for `f64` (the same bits as [`sin_cos_array`]), `T::sin`
/// otherwise.
#[inline]
pub fn sin_of<T: RealField + Copy>(x: T) -> T {
    match same::<T, f64>(&x) {
        Some(x) => same(&sin_cos(x).0).unwrap_or_else(|| unreachable!("T is f64")),
        None => x.sin(),
    }
}

/// `cos x`: [`sin_cos`]'s cosine for `f64`, `T::cos` otherwise.
#[inline]
pub fn cos_of<T: RealField + Copy>(x: T) -> T {
    match same::<T, f64>(&x) {
        Some(x) => same(&sin_cos(x).1).unwrap_or_else(|| unreachable!("T is f64")),
        None => x.cos(),
    }
}
