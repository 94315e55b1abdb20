//! The cost of a derivation, estimated before it starts, the bound on it, and its progress.
//!
//! The derivation of an `n`-link chain is polynomial in `n`. Measured with `armdyn derive` on
//! chains of `n = 6 … 20` links (user time, peak resident memory), time grows as `n^5.1` over
//! `n = 6 … 14` and as `n^5.8` over `n = 10 … 20`, memory above the process's base as `n^5.5`:
//! the expanded equations themselves grow that fast (the generalized forces sum products of a
//! parameter monomial, a pair of velocities and one sine or cosine over all pairs of links and
//! joints), and every step handles each term a bounded number of times, up to logarithmic
//! factors of the ordered term maps. [`estimate`] extrapolates from the fit; [`derive_with`]
//! refuses a model above [`DeriveOptions::max_links`] before any work is done.
//!
//! [`derive_with`]: crate::derive::derive_with

use std::sync::Arc;

/// Links above which a derivation is refused unless the bound is raised (`--max-links`,
/// `--force`, or `ARMDYN_MAX_LINKS` for the macro and build scripts): 20 links take about
/// 20 s and 1 GB; 50 links would take about an hour and 130 GB.
pub const DEFAULT_MAX_LINKS: usize = 20;

/// The environment variable that raises (or lowers) the bound of [`derive`](crate::derive())
/// for callers without options of their own: the `arm_dynamics!` macro and build scripts.
pub const MAX_LINKS_ENV: &str = "ARMDYN_MAX_LINKS";

/// The estimated cost of deriving an `n`-link arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Time in seconds on one core.
    pub seconds: f64,
    /// Peak memory in bytes.
    pub bytes: f64,
}

/// The estimated cost of deriving (and printing) an `n`-link arm: `t ≈ 5.2e-7 s · n^5.8`,
/// memory `≈ 20 MB + 59 B · n^5.5`, fitted to `armdyn derive` of chains with `n = 10 … 20`
/// (20 links: 17 s, 0.86 GB). Machines differ by a small factor; the exponents are what
/// matter.
pub fn estimate(n: usize) -> Estimate {
    let n = n as f64;
    Estimate {
        seconds: TIME_COEFF * n.powf(TIME_EXP),
        bytes: BASE_BYTES + BYTES_COEFF * n.powf(BYTES_EXP),
    }
}

const TIME_COEFF: f64 = 5.2e-7;
const TIME_EXP: f64 = 5.8;
const BASE_BYTES: f64 = 20.0e6;
const BYTES_COEFF: f64 = 59.0;
const BYTES_EXP: f64 = 5.5;

/// How far a derivation has come: `done` of `total` steps, the current one named by `stage`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Steps finished.
    pub done: usize,
    /// Steps in all.
    pub total: usize,
    /// What is being done, e.g. `"generalized forces"`.
    pub stage: &'static str,
}

/// A callback that receives the derivation's [`Progress`]; it runs on the derivation's threads.
pub type ProgressFn = Arc<dyn Fn(Progress) + Send + Sync>;

/// Options of [`derive_with`](crate::derive::derive_with).
#[derive(Clone, Default)]
pub struct DeriveOptions {
    /// Refuse models with more links than this before starting (`None`: no bound).
    pub max_links: Option<usize>,
    /// Called as the derivation proceeds.
    pub progress: Option<ProgressFn>,
}

impl std::fmt::Debug for DeriveOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DeriveOptions")
            .field("max_links", &self.max_links)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

/// The bound that [`derive`](crate::derive()) applies: `ARMDYN_MAX_LINKS` when it is set (a
/// positive integer, or `none` for no bound), else [`DEFAULT_MAX_LINKS`].
pub fn max_links_from_env() -> Result<Option<usize>, String> {
    match std::env::var(MAX_LINKS_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(Some(DEFAULT_MAX_LINKS)),
        Err(std::env::VarError::NotUnicode(v)) => Err(format!(
            "{MAX_LINKS_ENV}={} is not a number of links",
            v.to_string_lossy()
        )),
        Ok(v) => {
            let t = v.trim();
            if t.eq_ignore_ascii_case("none") {
                return Ok(None);
            }
            match t.parse::<usize>() {
                Ok(k) if k > 0 => Ok(Some(k)),
                _ => Err(format!(
                    "{MAX_LINKS_ENV}={v:?} is not a positive number of links (or `none`)"
                )),
            }
        }
    }
}

/// Seconds or minutes, for a message.
pub fn show_seconds(s: f64) -> String {
    if s < 60.0 {
        format!("{s:.1} s")
    } else if s < 3600.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 86400.0 * 2.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.0} days", s / 86400.0)
    }
}

/// Bytes in MB, GB or TB, for a message.
pub fn show_bytes(b: f64) -> String {
    if b < 1e9 {
        format!("{:.0} MB", b / 1e6)
    } else if b < 1e12 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.1} TB", b / 1e12)
    }
}

/// Reports progress to an optional callback.
#[derive(Clone)]
pub(crate) struct Reporter {
    callback: Option<ProgressFn>,
    total: usize,
}

impl Reporter {
    pub(crate) fn new(callback: Option<ProgressFn>, total: usize) -> Reporter {
        Reporter { callback, total }
    }

    pub(crate) fn report(&self, done: usize, stage: &'static str) {
        if let Some(f) = &self.callback {
            f(Progress {
                done,
                total: self.total,
                stage,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fit reproduces the measurements it came from (within 30 %), and grows polynomially.
    #[test]
    fn the_estimate_matches_the_measurements() {
        // (n, user seconds, peak resident bytes) of `armdyn derive chainN.toml`.
        let measured = [
            (10, 0.32, 38.0e6),
            (14, 2.10, 129.0e6),
            (20, 17.27, 859.0e6),
        ];
        for (n, t, m) in measured {
            let e = estimate(n);
            assert!((e.seconds / t - 1.0).abs() < 0.3, "{n}: {e:?}");
            assert!((e.bytes / m - 1.0).abs() < 0.3, "{n}: {e:?}");
        }
        let ratio = estimate(40).seconds / estimate(20).seconds;
        assert!((ratio - 2f64.powf(TIME_EXP)).abs() < 1e-9);
    }

    #[test]
    fn sizes_read_well() {
        assert_eq!(show_seconds(23.04), "23.0 s");
        assert_eq!(show_seconds(3750.0), "1.0 h");
        assert_eq!(show_bytes(1.1e9), "1.1 GB");
        assert_eq!(show_bytes(1.3e11), "130.0 GB");
        assert_eq!(show_bytes(38e6), "38 MB");
    }
}

#[cfg(test)]
mod bound_tests {
    use armdyn_model::{AngleConvention, Link, Model};

    use crate::DeriveError;

    fn chain(n: usize) -> Model {
        Model {
            name: format!("chain{n}"),
            gravity: 9.81,
            angles: AngleConvention::Relative,
            damping: armdyn_model::DampingConvention::Relative,
            links: (1..=n)
                .map(|i| Link {
                    name: format!("link{i}"),
                    mass: 1.0,
                    length: 0.5,
                    com: 0.25,
                    inertia: 0.02,
                    damping: 0.0,
                })
                .collect(),
        }
    }

    /// The bound of the macro and build-script path (`derive`) refuses a model before any work
    /// (without touching Symbolica), naming the model and the variable that raises the bound.
    #[test]
    fn derive_refuses_a_chain_above_the_bound_before_any_work() {
        if std::env::var_os(super::MAX_LINKS_ENV).is_some() {
            return; // The environment chose its own bound.
        }
        let n = super::DEFAULT_MAX_LINKS + 1;
        let err = crate::derive(&chain(n)).unwrap_err();
        assert!(
            matches!(err, DeriveError::TooManyLinks { links, max, .. } if links == n && max == n - 1),
            "{err:?}"
        );
        let text = err.to_string();
        assert!(
            text.starts_with(&format!(
                "model `chain{n}` has {n} links, more than the bound of {}: its derivation would take about",
                n - 1
            )),
            "{text}"
        );
        assert!(
            text.ends_with(&format!(
                "(estimated); set ARMDYN_MAX_LINKS={n} (or `none`) in the environment to derive it anyway"
            )),
            "{text}"
        );
        // With explicit options the caller words the hint itself.
        let options = super::DeriveOptions {
            max_links: Some(2),
            progress: None,
        };
        let err = crate::derive_with(&chain(3), &options).unwrap_err();
        assert!(err.to_string().ends_with("(estimated)"), "{err}");
    }
}
