//! Numbers in messages for people: plain decimals for ordinary magnitudes, scientific
//! notation for very large and very small ones (so that `1e308` is not printed as 309 digits).

use std::fmt;

/// Magnitudes from this value up are written in scientific notation.
pub const SCIENTIFIC_ABOVE: f64 = 1e15;
/// Non-zero magnitudes below this value are written in scientific notation.
pub const SCIENTIFIC_BELOW: f64 = 1e-5;

/// A number formatted for messages; see [`human`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Human(pub f64);

/// `x` for a message: without a precision the shortest decimal that reads back exactly
/// (`0.1`, `2.5`, `1e308`, `3e-7`); with one (`{:.3}`) that many decimals (`2.500`,
/// `1.000e308`). Decimal notation is used for `0` and for magnitudes in
/// [`SCIENTIFIC_BELOW`]`..`[`SCIENTIFIC_ABOVE`], scientific notation otherwise; `inf`, `-inf`
/// and `NaN` are written as such.
///
/// ```
/// use armdyn_model::human;
///
/// assert_eq!(human(1e308).to_string(), "1e308");
/// assert_eq!(human(-2.5e-9).to_string(), "-2.5e-9");
/// assert_eq!(human(9.81).to_string(), "9.81");
/// assert_eq!(format!("{:.3}", human(0.5)), "0.500");
/// assert_eq!(format!("{:.3}", human(1.5e20)), "1.500e20");
/// ```
pub fn human(x: f64) -> Human {
    Human(x)
}

/// `x` rounded to `digits` significant digits (at least 1), shown as [`human`] shows it: the
/// computed `m l²/12 = 0.013333333333333336` of a rod reads `0.0133333` with 6 digits, a value
/// as written (`0.1692`) is unchanged. Non-finite values and `0` pass through.
///
/// ```
/// use armdyn_model::rounded;
///
/// assert_eq!(rounded(0.4 * 0.4 / 12.0, 6).to_string(), "0.0133333");
/// assert_eq!(rounded(0.1692, 6).to_string(), "0.1692");
/// assert_eq!(rounded(1.0e-7 / 3.0, 3).to_string(), "3.33e-8");
/// ```
pub fn rounded(x: f64, digits: usize) -> Human {
    if !x.is_finite() || x == 0.0 {
        return Human(x);
    }
    let p = digits.max(1) - 1;
    Human(format!("{x:.p$e}").parse().unwrap_or(x))
}

impl fmt::Display for Human {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let magnitude = x.abs();
        let scientific =
            x.is_finite() && x != 0.0 && !(SCIENTIFIC_BELOW..SCIENTIFIC_ABOVE).contains(&magnitude);
        match (scientific, f.precision()) {
            (true, Some(p)) => write!(f, "{x:.p$e}"),
            (true, None) => write!(f, "{x:e}"),
            (false, Some(p)) => write!(f, "{x:.p$}"),
            (false, None) => write!(f, "{x}"),
        }
    }
}

/// Significant digits of a simulated time (a row's `t`, a span, a step, a period): 9, so that
/// times on an output grid read as written (`0.47`, not the `0.47000000000000003` of `k · dt`).
pub const TIME_DIGITS: usize = 9;

/// Significant digits of a wall-clock duration (how long a command took): 4.
pub const WALL_DIGITS: usize = 4;

/// Two times `a` and `b` for a message that compares them (a time that does not come after
/// the previous one): [`seconds`] to [`TIME_DIGITS`], or to more digits (up to 17) where
/// those would print two different times alike.
///
/// ```
/// use armdyn_model::seconds_apart;
///
/// assert_eq!(seconds_apart(0.5, 0.75), ["0.5".to_string(), "0.75".to_string()]);
/// assert_eq!(
///     seconds_apart(1.0000000001, 1.0000000002),
///     ["1.0000000001".to_string(), "1.0000000002".to_string()]
/// );
/// assert_eq!(seconds_apart(2.0, 2.0), ["2".to_string(), "2".to_string()]);
/// ```
pub fn seconds_apart(a: f64, b: f64) -> [String; 2] {
    let mut digits = TIME_DIGITS;
    loop {
        let shown = [seconds(a, digits), seconds(b, digits)];
        if a == b || shown[0] != shown[1] || digits >= 17 {
            return shown;
        }
        digits += 1;
    }
}

/// A time or duration in seconds, the one format of every printed time: `digits` significant
/// digits (at least 1), in fixed notation from 1 ms up to 10⁹ s and in scientific notation
/// outside (`4.46e-301`, `1e300`, never `e0`), trailing zeros dropped; `−0` prints as `0`, and
/// NaN and infinities as `NaN`, `inf`, `-inf`.
///
/// ```
/// use armdyn_model::{WALL_DIGITS, seconds};
///
/// assert_eq!(seconds(47.0 * 0.01, 9), "0.47");
/// assert_eq!(seconds(4.46e-301, 9), "4.46e-301");
/// assert_eq!(seconds(-0.0, 9), "0");
/// assert_eq!(seconds(12.3456, WALL_DIGITS), "12.35");
/// ```
pub fn seconds(t: f64, digits: usize) -> String {
    let digits = digits.max(1);
    // −0 (an empty sum, a product with zero) is written as 0.
    let t = t + 0.0;
    if t == 0.0 || !t.is_finite() {
        return format!("{t}");
    }
    let trim = |text: &str| {
        if text.contains('.') {
            let text = text.trim_end_matches('0');
            text.strip_suffix('.').unwrap_or(text).to_string()
        } else {
            text.to_string()
        }
    };
    let a = t.abs();
    if (1e-3..1e9).contains(&a) {
        let decimals = (digits as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        trim(&format!("{t:.decimals$}"))
    } else {
        let text = format!("{t:.p$e}", p = digits - 1);
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        format!("{}e{exponent}", trim(mantissa))
    }
}

#[cfg(test)]
mod tests {
    use super::human;

    #[test]
    fn large_and_small_magnitudes_are_scientific() {
        assert_eq!(human(1e308).to_string(), "1e308");
        assert_eq!(human(f64::MAX).to_string(), "1.7976931348623157e308");
        assert_eq!(human(-1e15).to_string(), "-1e15");
        assert_eq!(human(999_999_999_999_999.0).to_string(), "999999999999999");
        assert_eq!(human(1e-5).to_string(), "0.00001");
        assert_eq!(human(9e-6).to_string(), "9e-6");
        assert_eq!(human(5e-324).to_string(), "5e-324");
        assert_eq!(human(0.0).to_string(), "0");
        assert_eq!(human(-0.0).to_string(), "-0");
        assert_eq!(human(f64::INFINITY).to_string(), "inf");
        assert_eq!(human(f64::NEG_INFINITY).to_string(), "-inf");
        assert_eq!(human(f64::NAN).to_string(), "NaN");
    }

    #[test]
    fn precision_is_kept_in_both_notations() {
        assert_eq!(format!("{:.6}", human(0.43461719649999997)), "0.434617");
        assert_eq!(format!("{:.2}", human(-1e200)), "-1.00e200");
        assert_eq!(format!("{:.1}", human(1.24e-7)), "1.2e-7");
        assert_eq!(format!("{:.3}", human(0.0)), "0.000");
    }

    #[test]
    fn every_output_reads_back() {
        for x in [1e308, 3.3e-300, 0.1, 123.456, 1e14, 2e15, 1e-5, 7e-6] {
            let text = human(x).to_string();
            assert_eq!(text.parse::<f64>().unwrap(), x, "{text}");
            assert!(text.len() <= 24, "{text}");
        }
    }
}
