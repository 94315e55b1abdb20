//! Front-end independent model input and its validation.
//!
//! Every front end (the TOML loader in this crate, a proc macro elsewhere)
//! turns its input into a [`RawModel`], tagging each value with a location of
//! its own choosing (a byte span, a token span, `()`), and hands it to
//! [`validate`]. Validation collects *all* problems instead of stopping at the
//! first, and reports each one at the location of the value it is about.

use std::collections::HashMap;
use std::fmt;

use crate::{AngleConvention, DEFAULT_GRAVITY, Link, Model};

/// A value together with the place in the input it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Located<T, L> {
    /// The value as written by the user.
    pub value: T,
    /// Where the value was written.
    pub at: L,
}

impl<T, L> Located<T, L> {
    /// Tags `value` with its location `at`.
    pub fn new(value: T, at: L) -> Located<T, L> {
        Located { value, at }
    }
}

/// A model as written by the user, before defaults and checks.
///
/// Every field is optional so that a missing value can be reported together
/// with all other problems rather than as a first, fatal error.
#[derive(Debug, Clone, PartialEq)]
pub struct RawModel<L> {
    /// Model name; defaults to the `default_name` passed to [`validate`].
    pub name: Option<Located<String, L>>,
    /// Gravitational acceleration in m/s² (acting along −y); defaults to 9.81.
    pub gravity: Option<Located<f64, L>>,
    /// Angle convention, `"relative"` (the default) or `"absolute"`.
    pub angles: Option<Located<String, L>>,
    /// The links from the base outwards.
    pub links: Vec<RawLink<L>>,
    /// Location of the links list (or of the whole model when there is no
    /// list); used for problems about the model as a whole, such as
    /// "a model needs at least one link".
    pub links_at: L,
}

/// One link as written by the user, before defaults and checks.
#[derive(Debug, Clone, PartialEq)]
pub struct RawLink<L> {
    /// Location of the whole link (its table); used for missing fields.
    pub at: L,
    /// Link name; defaults to `link<i>` with `i` the 1-based position.
    pub name: Option<Located<String, L>>,
    /// Mass in kg, required, > 0.
    pub mass: Option<Located<f64, L>>,
    /// Length in m (proximal joint to distal joint), required, > 0.
    pub length: Option<Located<f64, L>>,
    /// Distance of the centre of mass from the proximal joint, in m,
    /// 0 ≤ com ≤ length; required unless a `shape` supplies a default.
    pub com: Option<Located<f64, L>>,
    /// Moment of inertia about the centre of mass, in kg·m², ≥ 0; exactly one
    /// of `inertia` and `shape` must be given.
    pub inertia: Option<Located<f64, L>>,
    /// Joint viscous damping in N·m·s/rad, ≥ 0; defaults to 0.
    pub damping: Option<Located<f64, L>>,
    /// A body shape from which the inertia (and the default com) follow.
    pub shape: Option<Located<RawShape, L>>,
}

/// A standard body shape for a link of mass m and length l.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RawShape {
    /// Uniform thin rod: I = m l²/12, com defaults to l/2.
    Rod,
    /// Point mass: I = 0, com defaults to l (the link's distal end).
    Point,
    /// Solid cylinder of the given radius (in m, > 0) whose axis lies along
    /// the link, rotating about a transverse axis through its centre of mass:
    /// I = m (3 radius² + l²)/12, com defaults to l/2.
    Cylinder {
        /// Cylinder radius in m.
        radius: f64,
    },
}

/// One validation problem, located where the offending value was written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue<L> {
    /// Location of the offending value (or of its enclosing table when the
    /// value is missing).
    pub at: L,
    /// Path of the field, e.g. `links[2].mass` (1-based) or `gravity`.
    pub field: String,
    /// Description naming the problem and the value, e.g.
    /// `links[2].mass must be > 0 kg, got -1`.
    pub message: String,
}

/// Applies defaults and checks every constraint on a raw model.
///
/// Returns the finished [`Model`], or every problem found (never an empty
/// list). `default_name` is used when the model has no `name` (front ends pass
/// e.g. the file stem); it must itself be identifier-like, otherwise that is
/// reported as a problem at `links_at`.
pub fn validate<L: Clone>(raw: RawModel<L>, default_name: &str) -> Result<Model, Vec<Issue<L>>> {
    let mut issues: Vec<Issue<L>> = Vec::new();

    let name = match raw.name {
        Some(name) => {
            if let Err(why) = check_identifier(&name.value) {
                issues.push(Issue {
                    at: name.at,
                    field: "name".into(),
                    message: format!("name {} {why}", show(&name.value)),
                });
            }
            name.value
        }
        None => {
            if let Err(why) = check_identifier(default_name) {
                issues.push(Issue {
                    at: raw.links_at.clone(),
                    field: "name".into(),
                    message: format!(
                        "the model has no `name` and the default {} (taken from the file name) {why}; set `name`",
                        show(default_name)
                    ),
                });
            }
            default_name.to_string()
        }
    };

    let gravity = match raw.gravity {
        Some(g) => {
            check_number(&mut issues, &g, "gravity", "m/s²", Bound::NonNegative);
            g.value
        }
        None => DEFAULT_GRAVITY,
    };

    let angles = match raw.angles {
        Some(a) => match a.value.as_str() {
            "relative" => AngleConvention::Relative,
            "absolute" => AngleConvention::Absolute,
            other => {
                issues.push(Issue {
                    at: a.at,
                    field: "angles".into(),
                    message: format!("angles must be \"relative\" or \"absolute\", got {other:?}"),
                });
                AngleConvention::Relative
            }
        },
        None => AngleConvention::Relative,
    };

    if raw.links.is_empty() {
        issues.push(Issue {
            at: raw.links_at.clone(),
            field: "links".into(),
            message: "a model needs at least one link".into(),
        });
    }

    let mut links = Vec::with_capacity(raw.links.len());
    // First occurrence (1-based index) of every link name seen so far.
    let mut seen: HashMap<String, usize> = HashMap::new();
    for (i0, link) in raw.links.into_iter().enumerate() {
        let index = i0 + 1;
        let link = validate_link(&mut issues, index, link, &mut seen);
        links.push(link);
    }

    if issues.is_empty() {
        Ok(Model {
            name,
            gravity,
            angles,
            links,
        })
    } else {
        Err(issues)
    }
}

/// Which values a number may take besides being finite.
#[derive(Clone, Copy)]
enum Bound {
    Positive,
    NonNegative,
}

/// Checks that a located number is finite and within `bound`; records an
/// issue and returns `false` otherwise.
fn check_number<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    value: &Located<f64, L>,
    field: &str,
    unit: &str,
    bound: Bound,
) -> bool {
    let v = value.value;
    let message = if !v.is_finite() {
        format!("{field} must be finite, got {v}")
    } else {
        match bound {
            Bound::Positive if v <= 0.0 => format!("{field} must be > 0 {unit}, got {v}"),
            Bound::NonNegative if v < 0.0 => format!("{field} must be >= 0 {unit}, got {v}"),
            _ => return true,
        }
    };
    issues.push(Issue {
        at: value.at.clone(),
        field: field.to_string(),
        message,
    });
    false
}

/// Checks an optional number; a missing one is reported as missing when
/// `required`. Returns the value when it is present and valid.
fn check_optional<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    value: &Option<Located<f64, L>>,
    link_at: &L,
    field: &str,
    unit: &str,
    bound: Bound,
    required: Option<&str>,
) -> Option<f64> {
    match value {
        Some(v) => check_number(issues, v, field, unit, bound).then_some(v.value),
        None => {
            if let Some(hint) = required {
                issues.push(Issue {
                    at: link_at.clone(),
                    field: field.to_string(),
                    message: format!("{field} is missing{hint}"),
                });
            }
            None
        }
    }
}

fn validate_link<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    index: usize,
    raw: RawLink<L>,
    seen: &mut HashMap<String, usize>,
) -> Link {
    let p = format!("links[{index}]");
    let f = |name: &str| format!("{p}.{name}");
    let at = raw.at;

    // Name: default, identifier check, uniqueness.
    let (name, name_at) = match raw.name {
        Some(n) => {
            if let Err(why) = check_identifier(&n.value) {
                issues.push(Issue {
                    at: n.at.clone(),
                    field: f("name"),
                    message: format!("{} {} {why}", f("name"), show(&n.value)),
                });
            }
            (n.value, n.at)
        }
        None => (format!("link{index}"), at.clone()),
    };
    match seen.get(&name) {
        Some(first) => issues.push(Issue {
            at: name_at,
            field: f("name"),
            message: format!("duplicate link name {} (also links[{first}])", show(&name)),
        }),
        None => {
            seen.insert(name.clone(), index);
        }
    }

    let mass = check_optional(
        issues,
        &raw.mass,
        &at,
        &f("mass"),
        "kg",
        Bound::Positive,
        Some(""),
    );
    let length = check_optional(
        issues,
        &raw.length,
        &at,
        &f("length"),
        "m",
        Bound::Positive,
        Some(""),
    );
    let com_required = raw.shape.is_none();
    let com = check_optional(
        issues,
        &raw.com,
        &at,
        &f("com"),
        "m",
        Bound::NonNegative,
        com_required.then_some(" (it is required when no `shape` is given)"),
    );
    if let (Some(c), Some(l), Some(raw_com)) = (com, length, &raw.com)
        && c > l
    {
        issues.push(Issue {
            at: raw_com.at.clone(),
            field: f("com"),
            message: format!("{} = {c} m lies beyond the link's length {l} m", f("com")),
        });
    }
    let damping = check_optional(
        issues,
        &raw.damping,
        &at,
        &f("damping"),
        "N·m·s/rad",
        Bound::NonNegative,
        None,
    );
    let given_inertia = check_optional(
        issues,
        &raw.inertia,
        &at,
        &f("inertia"),
        "kg·m²",
        Bound::NonNegative,
        None,
    );

    let (inertia, com) = match (&raw.inertia, &raw.shape) {
        (Some(_), Some(shape)) => {
            issues.push(Issue {
                at: shape.at.clone(),
                field: p.clone(),
                message: format!("{p}: give either `inertia` or `shape`, not both"),
            });
            (given_inertia, com)
        }
        (None, None) => {
            issues.push(Issue {
                at: at.clone(),
                field: f("inertia"),
                message: format!("{p}: missing `inertia` (or `shape`)"),
            });
            (None, com)
        }
        (Some(_), None) => (given_inertia, com),
        (None, Some(shape)) => {
            let (m, l) = (mass.unwrap_or(0.0), length.unwrap_or(0.0));
            match shape.value {
                RawShape::Rod => (Some(m * l * l / 12.0), com.or(Some(l / 2.0))),
                RawShape::Point => (Some(0.0), com.or(Some(l))),
                RawShape::Cylinder { radius } => {
                    let located = Located::new(radius, shape.at.clone());
                    let ok = check_number(
                        issues,
                        &located,
                        &f("shape.cylinder.radius"),
                        "m",
                        Bound::Positive,
                    );
                    let inertia = ok.then(|| m * (3.0 * radius * radius + l * l) / 12.0);
                    (inertia, com.or(Some(l / 2.0)))
                }
            }
        }
    };

    Link {
        name,
        mass: mass.unwrap_or(0.0),
        length: length.unwrap_or(0.0),
        com: com.unwrap_or(0.0),
        inertia: inertia.unwrap_or(0.0),
        damping: damping.unwrap_or(0.0),
    }
}

/// Words that cannot be used as Rust identifiers (strict and reserved
/// keywords of the 2015–2024 editions, plus the lone underscore).
const RUST_KEYWORDS: &[&str] = &[
    "_", "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
    "extern", "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod",
    "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait",
    "true", "try", "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do",
    "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield",
];

/// Checks that `s` matches `[A-Za-z_][A-Za-z0-9_]*` and is not a Rust
/// keyword; the error completes a sentence starting with the name.
pub(crate) fn check_identifier(s: &str) -> Result<(), String> {
    let mut chars = s.chars();
    let Some(first) = chars.next() else {
        return Err("is empty; a name must be an identifier such as `upper_arm`".into());
    };
    let valid = (first.is_ascii_alphabetic() || first == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(
            "is not a valid identifier (use ASCII letters, digits and `_`, not starting with a digit)"
                .into(),
        );
    }
    if RUST_KEYWORDS.contains(&s) {
        return Err("is a Rust keyword and cannot be used as a name".into());
    }
    Ok(())
}

/// Quotes a user-supplied string for a one-line message.
fn show(s: &str) -> impl fmt::Display + '_ {
    struct Show<'a>(&'a str);
    impl fmt::Display for Show<'_> {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            if !self.0.is_empty() && !self.0.chars().any(|c| c.is_control() || c == '`') {
                write!(f, "`{}`", self.0)
            } else {
                write!(f, "{:?}", self.0)
            }
        }
    }
    Show(s)
}
