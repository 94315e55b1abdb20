//! Numbers with units on the command line: angles (`180deg`, `1.2rad`, `0.5`), rates
//! (`90deg/s`), accelerations (`90deg/s^2`), lengths (`0.3m`, `30cm`), lists of them
//! (`180deg,1deg`) and sizes (`640x480`).
//!
//! Every error names the option, the entry and the text, so that the message says what to fix.

use std::fmt;

/// What a number on the command line measures, with the units it may carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// An angle: radians (plain, `rad`) or degrees (`deg`, `°`).
    Angle,
    /// An angular rate: rad/s (plain, `rad/s`) or `deg/s`.
    Rate,
    /// An angular acceleration: rad/s² (plain, `rad/s^2`, `rad/s²`) or `deg/s^2`.
    Acceleration,
    /// A length in metres (plain, `m`) or `cm`, `mm`.
    Length,
    /// A speed in m/s (plain, `m/s`).
    Speed,
    /// An acceleration in m/s² (plain, `m/s^2`).
    LinearAcceleration,
    /// A torque in N·m (plain, `Nm`, `N·m`).
    Torque,
    /// A time in seconds (plain, `s`, `ms`).
    Time,
    /// A plain number (gains, tolerances).
    Number,
}

impl Measure {
    /// The accepted unit suffixes with their factors to SI (radians for angles).
    fn units(self) -> &'static [(&'static str, f64)] {
        const DEG: f64 = std::f64::consts::PI / 180.0;
        match self {
            Measure::Angle => &[("", 1.0), ("rad", 1.0), ("deg", DEG), ("°", DEG)],
            Measure::Rate => &[("", 1.0), ("rad/s", 1.0), ("deg/s", DEG), ("°/s", DEG)],
            Measure::Acceleration => &[
                ("", 1.0),
                ("rad/s^2", 1.0),
                ("rad/s²", 1.0),
                ("deg/s^2", DEG),
                ("deg/s²", DEG),
                ("°/s^2", DEG),
                ("°/s²", DEG),
            ],
            Measure::Length => &[("", 1.0), ("m", 1.0), ("cm", 0.01), ("mm", 0.001)],
            Measure::Speed => &[("", 1.0), ("m/s", 1.0)],
            Measure::LinearAcceleration => &[("", 1.0), ("m/s^2", 1.0), ("m/s²", 1.0)],
            Measure::Torque => &[("", 1.0), ("Nm", 1.0), ("N·m", 1.0), ("N*m", 1.0)],
            Measure::Time => &[("", 1.0), ("s", 1.0), ("ms", 0.001)],
            Measure::Number => &[("", 1.0)],
        }
    }

    /// The largest magnitude accepted, in SI units, with the unit's name: beyond it a value is
    /// absurd (an angle of 10⁷ rad has lost its fraction of a turn to rounding; the products
    /// of huge rates, torques or lengths overflow), and refusing it here says so before any
    /// work. `None` for plain numbers (gains, tolerances), which have their own checks.
    pub fn bound(self) -> Option<(f64, &'static str)> {
        match self {
            Measure::Angle => Some((1e6, "rad")),
            Measure::Rate => Some((1e6, "rad/s")),
            Measure::Acceleration => Some((1e9, "rad/s²")),
            Measure::Length => Some((1e6, "m")),
            Measure::Speed => Some((1e6, "m/s")),
            Measure::LinearAcceleration => Some((1e9, "m/s²")),
            Measure::Torque => Some((1e9, "N·m")),
            Measure::Time => Some((1e9, "s")),
            Measure::Number => None,
        }
    }

    /// The quantity's name, for messages.
    fn name(self) -> &'static str {
        match self {
            Measure::Angle => "angle",
            Measure::Rate => "rate",
            Measure::Acceleration => "angular acceleration",
            Measure::Length => "length",
            Measure::Speed => "speed",
            Measure::LinearAcceleration => "acceleration",
            Measure::Torque => "torque",
            Measure::Time => "time",
            Measure::Number => "number",
        }
    }

    /// What the quantity is, with examples, for messages.
    fn expected(self) -> &'static str {
        match self {
            Measure::Angle => "an angle: radians (0.5, 1.2rad) or degrees (180deg)",
            Measure::Rate => "a rate: rad/s (0.5, 0.5rad/s) or deg/s (90deg/s)",
            Measure::Acceleration => {
                "an angular acceleration: rad/s² (2, 2rad/s^2) or deg/s² (90deg/s^2)"
            }
            Measure::Length => "a length: metres (0.3, 0.3m) or 30cm, 300mm",
            Measure::Speed => "a speed in m/s (0.5, 0.5m/s)",
            Measure::LinearAcceleration => "an acceleration in m/s² (2, 2m/s^2)",
            Measure::Torque => "a torque in N·m (1.5, 1.5Nm)",
            Measure::Time => "a time in seconds (2, 2s, 500ms)",
            Measure::Number => "a number (100, 1e-9)",
        }
    }
}

/// A bad value of a command-line option.
#[derive(Debug, Clone, PartialEq)]
pub struct ArgError {
    /// The option, e.g. `--q0`.
    pub option: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ArgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.option, self.message)
    }
}

impl ArgError {
    /// An error of `option`.
    pub fn new(option: &str, message: impl Into<String>) -> ArgError {
        ArgError {
            option: option.to_string(),
            message: message.into(),
        }
    }
}

/// Parses one number with an optional unit suffix into SI units (radians for angles).
pub fn parse_value(text: &str, quantity: Measure) -> Result<f64, String> {
    parse_with_unit(text, quantity).map(|(v, _)| v)
}

/// The warning for an angle written without a unit whose magnitude exceeds 2π: radians are
/// the unit, but `--q0 90` is more likely meant as 90°. `None` for angles with a unit, rates
/// and other quantities, and for bare angles within ±2π.
pub fn bare_angle_warning(option: &str, text: &str, quantity: Measure) -> Option<String> {
    if quantity != Measure::Angle {
        return None;
    }
    let (v, unit) = parse_with_unit(text, quantity).ok()?;
    if !unit.is_empty() || v.abs() <= std::f64::consts::TAU {
        return None;
    }
    let t = text.trim();
    Some(format!(
        "warning: {option}: `{t}` has no unit and is read as {t} rad (= {}°); angles are in \
         radians unless marked — write `{t}deg` for degrees",
        sig(v.to_degrees())
    ))
}

/// Parses one number with an optional unit suffix into SI units, with the unit found (`""`
/// when there is none).
fn parse_with_unit(text: &str, quantity: Measure) -> Result<(f64, &'static str), String> {
    let t = text.trim();
    if t.is_empty() {
        return Err(format!("empty value; expected {}", quantity.expected()));
    }
    // The longest unit that ends the text; "" always matches.
    let mut best: Option<(&str, f64)> = None;
    for &(unit, factor) in quantity.units() {
        if t.len() > unit.len()
            && t.ends_with(unit)
            && best.is_none_or(|(u, _)| unit.len() > u.len())
        {
            best = Some((unit, factor));
        }
    }
    let (unit, factor) = best.unwrap_or(("", 1.0));
    let number = t[..t.len() - unit.len()].trim_end();
    match number.parse::<f64>() {
        Ok(v) if v.is_finite() => {
            let si = v * factor;
            match quantity.bound() {
                Some((bound, si_unit)) if si.abs() > bound => Err(format!(
                    "`{t}` is beyond ±{} {si_unit}, the largest {} accepted",
                    crate::units::bound(bound),
                    quantity.name()
                )),
                _ => Ok((si, unit)),
            }
        }
        Ok(v) => Err(format!("`{t}` is {v}; expected a finite number")),
        Err(_) => {
            // Say which unit was not understood when the text starts like a number.
            let split = number
                .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
                .filter(|&i| i > 0 && number[..i].parse::<f64>().is_ok());
            match split {
                Some(i) => Err(format!(
                    "`{t}`: unknown unit `{}`; expected {}",
                    &t[i..],
                    quantity.expected()
                )),
                None => Err(format!(
                    "`{t}` is not a number; expected {}",
                    quantity.expected()
                )),
            }
        }
    }
}

/// Parses a single value of `option`; a bare angle beyond ±2π is warned about on stderr
/// ([`bare_angle_warning`]).
pub fn scalar(option: &str, text: &str, quantity: Measure) -> Result<f64, ArgError> {
    let v = parse_value(text, quantity).map_err(|m| ArgError::new(option, m))?;
    warn_bare_angle(option, text, quantity);
    Ok(v)
}

fn warn_bare_angle(option: &str, text: &str, quantity: Measure) {
    if let Some(warning) = bare_angle_warning(option, text, quantity) {
        crate::rows::note(&warning);
    }
}

/// Parses a single value of `option` that must be positive.
pub fn positive(option: &str, text: &str, quantity: Measure) -> Result<f64, ArgError> {
    let v = scalar(option, text, quantity)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ArgError::new(option, format!("must be > 0, got `{text}`")))
    }
}

/// Parses a comma-separated list of values of `option`; bare angles beyond ±2π are warned
/// about on stderr ([`bare_angle_warning`]).
pub fn list(option: &str, text: &str, quantity: Measure) -> Result<Vec<f64>, ArgError> {
    let entries: Vec<&str> = text.split(',').collect();
    let values = entries
        .iter()
        .enumerate()
        .map(|(i, entry)| {
            parse_value(entry, quantity).map_err(|m| {
                if entries.len() == 1 {
                    ArgError::new(option, m)
                } else {
                    ArgError::new(option, format!("entry {} of `{text}`: {m}", i + 1))
                }
            })
        })
        .collect::<Result<Vec<f64>, ArgError>>()?;
    for entry in &entries {
        warn_bare_angle(option, entry, quantity);
    }
    Ok(values)
}

/// Parses a list of exactly `n` values (the model's joints), or one value used for every
/// joint when `broadcast` is set.
pub fn vector(
    option: &str,
    text: &str,
    quantity: Measure,
    n: usize,
    what: &str,
    broadcast: bool,
) -> Result<Vec<f64>, ArgError> {
    let values = list(option, text, quantity)?;
    if values.len() == n {
        Ok(values)
    } else if broadcast && values.len() == 1 {
        Ok(vec![values[0]; n])
    } else {
        let given = values.len();
        let plural = |k: usize| if k == 1 { "" } else { "s" };
        let one = if broadcast {
            " (or one for all of them)"
        } else {
            ""
        };
        Err(ArgError::new(
            option,
            format!(
                "`{text}` has {given} value{}, but {what} needs {n}{one}",
                plural(given)
            ),
        ))
    }
}

/// Parses `WIDTHxHEIGHT` in pixels, each 16…10000.
pub fn size(option: &str, text: &str) -> Result<(u32, u32), ArgError> {
    let bad = || {
        ArgError::new(
            option,
            format!("`{text}` is not a size; expected WIDTHxHEIGHT in pixels, e.g. 640x480"),
        )
    };
    let (w, h) = text.trim().split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    for v in [w, h] {
        if !(16..=10_000).contains(&v) {
            return Err(ArgError::new(
                option,
                format!("`{text}`: width and height must be 16 to 10000 pixels"),
            ));
        }
    }
    Ok((w, h))
}

/// `v` with four significant digits, in fixed notation for magnitudes from 10⁻³ to 10⁵ and
/// in scientific notation otherwise (for messages).
pub fn sig(v: f64) -> String {
    // −0 (an empty sum, a product with zero) is written as 0.
    let v = v + 0.0;
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3.0 - a.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// A bound of accepted values, such as 10⁶, in the shortest form that reads back (`1e6`).
pub fn bound(b: f64) -> String {
    if (1e-3..1e5).contains(&b.abs()) {
        armdyn_model::human(b).to_string()
    } else {
        format!("{b:e}")
    }
}

pub use armdyn_model::{TIME_DIGITS, WALL_DIGITS, seconds};

/// A simulated time in seconds: [`seconds`] to [`TIME_DIGITS`].
pub fn time(t: f64) -> String {
    seconds(t, TIME_DIGITS)
}

/// A wall-clock duration in seconds: [`seconds`] to [`WALL_DIGITS`].
pub fn wall(d: f64) -> String {
    seconds(d, WALL_DIGITS)
}

/// A wall-clock duration as a progress bar shows it: [`wall`] with its unit, `12.35 s`.
fn progress_seconds(d: std::time::Duration) -> String {
    format!("{} s", wall(d.as_secs_f64()))
}

/// The progress bar style of `template`, whose `{elapsed}` and `{eta}` are printed as every
/// other time is ([`progress_seconds`]), not in indicatif's own format (`3s`, `1m`); `None` if
/// the template does not parse.
pub fn progress_style(template: &str) -> Option<indicatif::ProgressStyle> {
    use indicatif::ProgressState;
    let style = indicatif::ProgressStyle::with_template(template).ok()?;
    Some(
        style
            .with_key("elapsed", |s: &ProgressState, w: &mut dyn fmt::Write| {
                let _ = w.write_str(&progress_seconds(s.elapsed()));
            })
            .with_key("eta", |s: &ProgressState, w: &mut dyn fmt::Write| {
                let _ = w.write_str(&progress_seconds(s.eta()));
            }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_print_with_their_stated_precision() {
        // Grid times without the rounding noise of k · dt.
        assert_eq!(time(47.0 * 0.01), "0.47");
        assert_eq!(time(0.1 + 0.2), "0.3");
        assert_eq!(time(2.0), "2");
        assert_eq!(time(123.456789012), "123.456789");
        assert_eq!(time(0.001), "0.001");
        // Tiny and huge: scientific, no run of zeros, no `e0`.
        assert_eq!(time(4.46e-301), "4.46e-301");
        assert_eq!(time(1e300), "1e300");
        assert_eq!(time(-2.5e-7), "-2.5e-7");
        assert_eq!(time(1e9), "1e9");
        assert_eq!(time(5e-324), "4.94065646e-324");
        // Signs: −0 is 0; non-finite values as such.
        assert_eq!(time(-0.0), "0");
        assert_eq!(time(-0.0 * 3.0), "0");
        assert_eq!(time(-1.5), "-1.5");
        assert_eq!(time(f64::NAN), "NaN");
        assert_eq!(time(f64::INFINITY), "inf");
        assert_eq!(time(f64::NEG_INFINITY), "-inf");
        // Wall-clock durations to four digits.
        assert_eq!(wall(0.012345678), "0.01235");
        assert_eq!(wall(12.3456), "12.35");
        assert_eq!(wall(2e-5), "2e-5");
        assert_eq!(wall(-0.0), "0");
        for text in [time(3.0e-5), wall(1.0), time(7.0), wall(999_999.9)] {
            assert!(!text.contains("e0") && !text.starts_with('-'), "{text}");
        }
        assert_eq!(seconds(0.999_999_999_9, 4), "1");
    }

    #[test]
    fn progress_bars_print_times_as_every_other_time() {
        use std::time::Duration;
        assert_eq!(progress_seconds(Duration::from_millis(12_345)), "12.35 s");
        assert_eq!(progress_seconds(Duration::ZERO), "0 s");
        assert_eq!(progress_seconds(Duration::from_secs(4_000)), "4000 s");
        assert!(progress_style("{bar} {elapsed} (eta {eta})").is_some());
    }

    #[test]
    fn angles_in_degrees_and_radians() {
        let deg = std::f64::consts::PI / 180.0;
        assert_eq!(parse_value("180deg", Measure::Angle), Ok(180.0 * deg));
        assert_eq!(parse_value("1.2rad", Measure::Angle), Ok(1.2));
        assert_eq!(parse_value(" -0.5 ", Measure::Angle), Ok(-0.5));
        assert_eq!(parse_value("90°", Measure::Angle), Ok(90.0 * deg));
        assert_eq!(parse_value("90deg/s", Measure::Rate), Ok(90.0 * deg));
        assert_eq!(parse_value("30cm", Measure::Length), Ok(0.3));
        assert_eq!(parse_value("500ms", Measure::Time), Ok(0.5));
        assert_eq!(
            parse_value("-45deg/s^2", Measure::Acceleration),
            Ok(-45.0 * deg)
        );
    }

    #[test]
    fn bare_angles_beyond_two_pi_are_warned_about() {
        let w = bare_angle_warning("--q0", "90", Measure::Angle).unwrap();
        assert_eq!(
            w,
            "warning: --q0: `90` has no unit and is read as 90 rad (= 5157°); angles are in \
             radians unless marked — write `90deg` for degrees"
        );
        assert!(bare_angle_warning("--q0", "-7", Measure::Angle).is_some());
        // Within ±2π, with a unit, or not an angle: no warning.
        assert_eq!(bare_angle_warning("--q0", "6.28", Measure::Angle), None);
        assert_eq!(bare_angle_warning("--q0", "-3.14159", Measure::Angle), None);
        assert_eq!(bare_angle_warning("--q0", "90deg", Measure::Angle), None);
        assert_eq!(bare_angle_warning("--q0", "90rad", Measure::Angle), None);
        assert_eq!(bare_angle_warning("--qd0", "90", Measure::Rate), None);
        assert_eq!(bare_angle_warning("--q0", "x", Measure::Angle), None);
    }

    #[test]
    fn bad_values_name_the_problem() {
        assert_eq!(
            parse_value("18dg", Measure::Angle).unwrap_err(),
            "`18dg`: unknown unit `dg`; expected an angle: radians (0.5, 1.2rad) or degrees (180deg)"
        );
        assert!(
            parse_value("90deg", Measure::Rate)
                .unwrap_err()
                .contains("unknown unit `deg`")
        );
        assert!(
            parse_value("abc", Measure::Angle)
                .unwrap_err()
                .contains("not a number")
        );
        assert!(
            parse_value("inf", Measure::Angle)
                .unwrap_err()
                .contains("finite")
        );
        let e = vector("--q0", "1,2,3", Measure::Angle, 2, "the model", false).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--q0: `1,2,3` has 3 values, but the model needs 2"
        );
        let e = list("--q0", "1,x", Measure::Angle).unwrap_err();
        assert!(e.to_string().starts_with("--q0: entry 2 of `1,x`: "), "{e}");
        assert_eq!(
            parse_value("1e308", Measure::Angle).unwrap_err(),
            "`1e308` is beyond ±1e6 rad, the largest angle accepted"
        );
        assert!(
            parse_value("-2e6rad/s", Measure::Rate)
                .unwrap_err()
                .contains("beyond ±1e6 rad/s")
        );
        // The bound is in SI units: 10⁶ rad is about 5.7·10⁷ degrees.
        assert_eq!(parse_value("1e6", Measure::Angle), Ok(1e6));
        assert!(parse_value("5.8e7deg", Measure::Angle).is_err());
        assert!(parse_value("5.7e7deg", Measure::Angle).is_ok());
        assert!(parse_value("2e9", Measure::Time).is_err());
        assert_eq!(parse_value("1e300", Measure::Number), Ok(1e300));
        assert_eq!(size("--size", "320x240"), Ok((320, 240)));
        assert_eq!(sig(0.06631), "0.06631");
        assert_eq!(sig(3.7994), "3.799");
        assert_eq!(sig(4.8e-7), "4.800e-7");
        assert_eq!(time(0.47000000000000003), "0.47");
        assert_eq!(time(10.0), "10");
        assert!(size("--size", "320").is_err());
    }
}
