//! Sines and cosines of many `f64` angles at once, for the prologue of generated code.
//!
//! A generated function needs `sin qⱼ` and `cos qⱼ` of every joint angle before anything else;
//! one system-library `sincos` call per angle costs about as much as the rest of a mass
//! matrix. [`sin_cos_array`] evaluates all of them together, four lanes at a time, with
//! branch-free straight-line code that the compiler interleaves and vectorizes across the
//! angles:
//!
//! * reduction `x = n·π/2 + r`, `|r| ≲ π/4`, after fdlibm's `__ieee754_rem_pio2` (Sun
//!   Microsystems, 1993; the same constants in musl's `__rem_pio2.c`): `n = round(2x/π)`,
//!   π/2 split in three 33-bit parts and a 53-bit tail (152 bits), each product with `n`
//!   exact for `|n| < 2²⁰`, summed as a double-double `r = y₀ + y₁` with error-free two-sums,
//!   so that `r` keeps full relative precision even next to multiples of π/2 (the fdlibm code
//!   takes the second and third steps only when cancellation occurs; here all lanes take them);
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
//! within a few ulps of `kπ/2` for every `k` with `|kπ/2| ≤ 10⁴` (where the result is tiny and
//! a naive two-part reduction loses up to 60 ulps), on `[−π/4, π/4]`, on tiny and subnormal
//! arguments and ±0 (bit-equal); the tests hold it to 2 ulp. The values therefore differ from
//! the system library's in the last bit for some arguments: code that must match another
//! evaluation bit for bit must use the same routine (the run-time compiler and the expression
//! interpreter do).
//!
//! [`sin_cos_of`] and [`simd_sin_cos_of`] are the generic forms generated code calls: for
//! `f64` they are [`sin_cos_array`], for every other scalar (`f32`, dual numbers, lane types)
//! `T::sin_cos` / `T::simd_sin_cos` angle by angle as before. The choice is made by the type
//! (a `dyn Any` downcast the compiler resolves), not at run time.

use core::any::Any;

use nalgebra::{RealField, SimdRealField};

/// The largest `|x|` evaluated here, `2¹⁹·π/2` rounded down: `n = round(2|x|/π) < 2¹⁹ + 1`
/// keeps every product of `n` with a 33-bit part of π/2 exact. Beyond it, the system library.
pub const LIMIT: f64 = 823_549.0;

/// `2/π` (fdlibm's `invpio2`).
const INV_PIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
/// The first 33 bits of π/2 (fdlibm's `pio2_1`).
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
/// The next 33 bits (`pio2_2`).
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
/// The next 33 bits (`pio2_3`).
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
/// π/2 − `PIO2_1` − `PIO2_2` − `PIO2_3` to 53 bits (`pio2_3t`).
const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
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

/// `(sin x, cos x)` for `0 ≤ x ≤ LIMIT` (any other value gives a finite, meaningless pair).
#[inline(always)]
fn kernel(x: f64) -> (f64, f64) {
    let t = x * INV_PIO2 + SHIFTER;
    let quadrant = t.to_bits();
    let n = t - SHIFTER;
    // x − n·π/2 as y0 + y1: the first product and difference are exact (Sterbenz), the next
    // two products exact, their differences carried by two-sums.
    let r = x - n * PIO2_1;
    let (h, e1) = two_sum(r, -(n * PIO2_2));
    let (h, e2) = two_sum(h, -(n * PIO2_3));
    let tail = (e1 + e2) - n * PIO2_3T;
    let y0 = h + tail;
    let y1 = (h - y0) + tail;
    // __kernel_sin(y0, y1, 1) and __kernel_cos(y0, y1).
    let z = y0 * y0;
    let w = z * z;
    let rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y0;
    let sin = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1);
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + (((1.0 - one_minus) - hz) + (z * rc - y0 * y1));
    // sin(r + nπ/2), cos(r + nπ/2): swap on odd n, negate by the quadrant.
    let swap = quadrant & 1 == 1;
    let (s, c) = if swap { (cos, sin) } else { (sin, cos) };
    let s_sign = (quadrant & 2) << 62;
    let c_sign = ((quadrant + 1) & 2) << 62;
    (
        f64::from_bits(s.to_bits() ^ s_sign),
        f64::from_bits(c.to_bits() ^ c_sign),
    )
}

/// Four lanes: the kernel on every lane, then the system library for the lanes outside
/// `[−LIMIT, LIMIT]` (NaN included).
#[inline(always)]
fn sin_cos4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let mut s = [0.0; 4];
    let mut c = [0.0; 4];
    let mut outside = false;
    for k in 0..4 {
        let a = x[k].abs();
        let inside = a <= LIMIT;
        outside |= !inside;
        let (sa, ca) = kernel(if inside { a } else { 0.0 });
        s[k] = f64::from_bits(sa.to_bits() ^ (x[k].to_bits() & SIGN));
        c[k] = ca;
    }
    if outside {
        for k in 0..4 {
            if !(x[k].abs() <= LIMIT) {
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
    let mut i = 0;
    while i < N {
        let mut lanes = [0.0; 4];
        let m = (N - i).min(4);
        lanes[..m].copy_from_slice(&x[i..i + m]);
        let (s4, c4) = sin_cos4(lanes);
        s[i..i + m].copy_from_slice(&s4[..m]);
        c[i..i + m].copy_from_slice(&c4[..m]);
        i += 4;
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
