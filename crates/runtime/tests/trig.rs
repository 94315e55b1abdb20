//! `armdyn_runtime::trig` against the system library's `sin` and `cos` (glibc: within 1 ulp,
//! almost always correctly rounded): ulp distances on random arguments, next to multiples of
//! π/2 (where the results are tiny and a short reduction of π/2 loses digits), on tiny and
//! subnormal arguments, and the system library's own results beyond the fast range and for
//! NaN and ±∞.

use armdyn_runtime::nalgebra::SimdComplexField;
use armdyn_runtime::trig::{LIMIT, simd_sin_cos_of, sin_cos, sin_cos_array, sin_cos_of};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The distance of `a` from `b` in units in the last place (steps between adjacent doubles,
/// across zero too); `u64::MAX` if one is NaN.
fn ulps(a: f64, b: f64) -> u64 {
    if a.is_nan() || b.is_nan() {
        return u64::MAX;
    }
    let ordered = |x: f64| {
        let bits = x.to_bits() as i64;
        if bits < 0 { i64::MIN - bits } else { bits }
    };
    ordered(a).abs_diff(ordered(b))
}

/// The largest ulp distance of sine and cosine over `xs`, evaluated `N` at a time.
fn worst(xs: &[f64]) -> (u64, u64) {
    let mut w = (0, 0);
    for chunk in xs.chunks(7) {
        let mut x = [0.0; 7];
        x[..chunk.len()].copy_from_slice(chunk);
        let (s, c) = sin_cos_array(x);
        for k in 0..chunk.len() {
            w.0 = w.0.max(ulps(s[k], x[k].sin()));
            w.1 = w.1.max(ulps(c[k], x[k].cos()));
        }
    }
    w
}

fn uniform(seed: u64, n: usize, r: f64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-r..r)).collect()
}

#[test]
fn within_one_ulp_of_the_system_library_on_random_arguments() {
    for (seed, n, r) in [
        (1, 200_000, 1e4),
        (2, 50_000, 10.0),
        (3, 50_000, core::f64::consts::FRAC_PI_4),
        (4, 20_000, LIMIT),
    ] {
        let (s, c) = worst(&uniform(seed, n, r));
        assert!(s <= 1 && c <= 1, "on [-{r}, {r}]: sin {s} ulp, cos {c} ulp");
    }
}

#[test]
fn within_one_ulp_next_to_multiples_of_a_quarter_turn() {
    // Every k·π/2 (rounded) up to 10⁴ and up to 4 doubles either side; the largest |k| near
    // 2²⁰ too. cos(π/2 rounded) = 6.1e-17: a two-part π/2 of ~100 bits gets it 60 ulp wrong.
    let mut xs = Vec::new();
    let ks = (-6366i64..=6366).chain([524_287, 524_288, -524_287]);
    for k in ks {
        let x = k as f64 * core::f64::consts::FRAC_PI_2;
        if x.abs() > LIMIT {
            continue;
        }
        let mut y = x;
        for _ in 0..4 {
            y = y.next_down();
        }
        for _ in 0..9 {
            xs.push(y);
            y = y.next_up();
        }
    }
    // Around the switch between the short and the long reduction (a difference below 2⁻¹⁴ x).
    for k in 1..=64 {
        let x = k as f64 * core::f64::consts::FRAC_PI_2;
        for d in [1e-2, 1e-3, 1e-4, 1e-5, 1e-7, 1e-10] {
            for f in [0.5, 0.99, 1.0, 1.01, 2.0] {
                let off = d * f * x / 16384.0 / 1e-4;
                xs.extend([x + off, x - off]);
            }
        }
    }
    let (s, c) = worst(&xs);
    assert!(s <= 1 && c <= 1, "sin {s} ulp, cos {c} ulp");
    // The tiny results themselves, against their Taylor values: cos(x) = π/2 − x to 1e-32.
    let x = core::f64::consts::FRAC_PI_2;
    let (_, c) = sin_cos(x);
    assert!((c - 6.123_233_995_736_766e-17).abs() < 1e-31, "{c:e}");
}

#[test]
fn tiny_subnormal_and_signed_zero_arguments_are_exact() {
    for x in [
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        1e-300,
        -1e-200,
        1e-9,
        -3e-8,
    ] {
        let (s, c) = sin_cos(x);
        assert_eq!(s.to_bits(), x.sin().to_bits(), "sin {x:e}");
        assert_eq!(c.to_bits(), x.cos().to_bits(), "cos {x:e}");
    }
}

#[test]
fn beyond_the_fast_range_and_non_finite_arguments_are_the_system_library() {
    let xs = [
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        LIMIT.next_up(),
        -1e6,
        1e22,
        f64::MAX,
        -f64::MAX,
        3.0,
    ];
    let (s, c) = sin_cos_array(xs);
    for k in 0..xs.len() {
        let (rs, rc) = xs[k].sin_cos();
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        assert!(
            same(s[k], rs) && same(c[k], rc),
            "{}: {} {}",
            xs[k],
            s[k],
            c[k]
        );
    }
    // A NaN in one lane leaves the other lanes' values as they are.
    let ([_, s1, _, _, s4], _) = sin_cos_array([f64::NAN, 1.0, 2.0, 3.0, 4.0]);
    assert_eq!(s1.to_bits(), sin_cos(1.0).0.to_bits());
    assert_eq!(s4.to_bits(), sin_cos(4.0).0.to_bits());
}

#[test]
fn every_length_gives_the_bits_of_one_angle_at_a_time() {
    let xs = uniform(5, 9, 7.0);
    let one: Vec<(f64, f64)> = xs.iter().map(|&x| sin_cos(x)).collect();
    let check = |got: &[(f64, f64)]| {
        for (g, o) in got.iter().zip(&one) {
            assert_eq!(
                (g.0.to_bits(), g.1.to_bits()),
                (o.0.to_bits(), o.1.to_bits())
            );
        }
    };
    check(&sin_cos_of([xs[0]]));
    check(&sin_cos_of([xs[0], xs[1], xs[2]]));
    check(&sin_cos_of([xs[0], xs[1], xs[2], xs[3], xs[4]]));
    check(&simd_sin_cos_of([
        xs[0], xs[1], xs[2], xs[3], xs[4], xs[5], xs[6], xs[7], xs[8],
    ]));
}

#[test]
fn other_scalars_keep_their_own_functions() {
    // f32 and dual numbers: exactly `sin_cos` / `simd_sin_cos` of the type itself.
    let x = [0.3f32, -2.0, 1e3];
    for (got, &x) in sin_cos_of(x).iter().zip(&x) {
        assert_eq!(
            (got.0.to_bits(), got.1.to_bits()),
            (x.sin().to_bits(), x.cos().to_bits())
        );
    }
    let d = num_dual::Dual64::new(0.7, 1.0);
    let [(s, c)] = simd_sin_cos_of([d]);
    let (rs, rc) = d.simd_sin_cos();
    assert_eq!((s.re, s.eps, c.re, c.eps), (rs.re, rs.eps, rc.re, rc.eps));
    assert!((s.eps - 0.7f64.cos()).abs() < 1e-15);
}
