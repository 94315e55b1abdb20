//! Front-end independent model input and its validation.
//!
//! Every front end (the TOML loader in this crate, a proc macro elsewhere)
//! turns its input into a [`RawModel`], tagging each value with a location of
//! its own choosing (a byte span, a token span, `()`), and hands it to
//! [`validate`]. Validation collects *all* problems instead of stopping at the
//! first, and reports each one at the location of the value it is about.

use std::collections::HashMap;
use std::fmt;

use crate::ident::{IdentifierError, check_identifier};
use crate::{AngleConvention, DEFAULT_GRAVITY, DampingConvention, Link, Model};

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
    /// The rates the links' damping acts on, `"relative"` (joint rates) or `"absolute"`
    /// (link rates); defaults to the angle convention's.
    pub damping: Option<Located<String, L>>,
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
#[derive(Debug, Clone, PartialEq)]
pub struct Issue<L> {
    /// Location of the offending value (or of its enclosing table when the
    /// value is missing).
    pub at: L,
    /// Path of the field, e.g. `links[2].mass` (1-based) or `gravity`.
    pub field: String,
    /// What is wrong; its `Display` is the model files' wording, e.g.
    /// `links[2].mass must be > 0 kg, got -1`. Front ends with their own
    /// syntax (the `arm_dynamics!` macro) render some kinds their own way.
    pub kind: IssueKind,
}

impl<L> Issue<L> {
    /// The problem in the model files' wording (the kind's `Display`).
    pub fn message(&self) -> String {
        self.kind.to_string()
    }
}

/// The largest magnitude of a model value (mass, length, com, inertia,
/// damping, gravity, cylinder radius): `1e50`.
///
/// The equations multiply model values: mass-matrix entries are products of
/// up to three (`mᵢ lⱼ lₖ`, `mᵢ rᵢ²`, `Iᵢ`, and `m l²/12` for a rod), gravity
/// terms too (`mᵢ g lⱼ`), and the numerical methods multiply those again
/// (energies, Cholesky factors of `M`, products `M⁻¹ ∂τ/∂q`). With every
/// value in `[MIN_VALUE, MAX_VALUE]`, any product of up to six of them lies in
/// `[1e-300, 1e300]`, inside the normal range of `f64` (`2.2e-308 … 1.8e308`):
/// nothing overflows to infinity or underflows into subnormals. The bounds are
/// far beyond any physical arm (the sun's mass is 2e30 kg).
pub const MAX_VALUE: f64 = 1e50;

/// The smallest magnitude of a non-zero model value: `1e-50` (see
/// [`MAX_VALUE`]). Zero stays allowed where the quantity may be zero (com,
/// inertia, damping, gravity); subnormal values such as `1e-320` are refused.
pub const MIN_VALUE: f64 = 1e-50;

/// What is wrong with a model value; [`Issue::kind`].
///
/// `Display` gives the model files' wording. Numbers are shown as written
/// where they are ordinary, in scientific notation where they are huge or tiny.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IssueKind {
    /// The model's `name` is not an identifier.
    #[error("name {} {reason}", show(name))]
    ModelName {
        /// The name as written.
        name: String,
        /// Why it cannot be used.
        reason: IdentifierError,
    },
    /// There is no `name`, and the default taken from the file name is not an
    /// identifier.
    #[error(
        "the model has no `name` and the default {} (taken from the file name) {reason}; set `name`",
        show(name)
    )]
    DefaultName {
        /// The default name.
        name: String,
        /// Why it cannot be used.
        reason: IdentifierError,
    },
    /// A link's `name` is not an identifier.
    #[error("{field} {} {reason}", show(name))]
    LinkName {
        /// The field, `links[i].name`.
        field: String,
        /// The name as written.
        name: String,
        /// Why it cannot be used.
        reason: IdentifierError,
    },
    /// Two links have the same name.
    #[error("duplicate link name {} (also links[{first}])", show(name))]
    DuplicateLinkName {
        /// The name.
        name: String,
        /// The 1-based index of the link that has it first.
        first: usize,
    },
    /// `angles` is neither `relative` nor `absolute`.
    #[error("angles must be \"relative\" or \"absolute\", got {got:?}")]
    Angles {
        /// The value as written.
        got: String,
    },
    /// `damping` is neither `relative` nor `absolute`.
    #[error("damping must be \"relative\" (joint rates) or \"absolute\" (link rates), got {got:?}")]
    Damping {
        /// The value as written.
        got: String,
    },
    /// The model has no links.
    #[error("a model needs at least one link")]
    NoLinks,
    /// A required value is missing.
    #[error(
        "{field} is missing{}",
        if *without_shape { " (it is required when no `shape` is given)" } else { "" }
    )]
    Missing {
        /// The field.
        field: String,
        /// Whether it is required only because no `shape` is given (`com`).
        without_shape: bool,
    },
    /// A value is infinite or NaN.
    #[error("{field} must be finite, got {value}")]
    NotFinite {
        /// The field.
        field: String,
        /// The value.
        value: f64,
    },
    /// A value that must be positive is not.
    #[error("{field} must be > 0 {unit}, got {}", number(*value))]
    NotPositive {
        /// The field.
        field: String,
        /// Its unit.
        unit: &'static str,
        /// The value.
        value: f64,
    },
    /// A value that must not be negative is.
    #[error("{field} must be >= 0 {unit}, got {}", number(*value))]
    Negative {
        /// The field.
        field: String,
        /// Its unit.
        unit: &'static str,
        /// The value.
        value: f64,
    },
    /// A value's magnitude exceeds [`MAX_VALUE`].
    #[error(
        "{field} = {} is too large: model values must be at most {} \
         (products of larger ones overflow)",
        with_unit(*value, unit),
        number(MAX_VALUE)
    )]
    TooLarge {
        /// The field.
        field: String,
        /// Its unit.
        unit: &'static str,
        /// The value.
        value: f64,
    },
    /// A non-zero value's magnitude is below [`MIN_VALUE`].
    #[error(
        "{field} = {} is too small: non-zero model values must be at least {} \
         (write 0 for none)",
        with_unit(*value, unit),
        number(MIN_VALUE)
    )]
    TooSmall {
        /// The field.
        field: String,
        /// Its unit.
        unit: &'static str,
        /// The value.
        value: f64,
    },
    /// The centre of mass lies beyond the link's end.
    #[error(
        "{field} = {} m lies beyond the link's length {} m",
        number(*com),
        number(*length)
    )]
    ComBeyondLength {
        /// The field, `links[i].com`.
        field: String,
        /// The centre-of-mass distance.
        com: f64,
        /// The link's length.
        length: f64,
    },
    /// A link has both `inertia` and `shape`.
    #[error("{link}: give either `inertia` or `shape`, not both")]
    InertiaAndShape {
        /// The link, `links[i]`.
        link: String,
    },
    /// Two muscles have the same name.
    #[error("duplicate muscle name {} (also muscles[{first}])", show(name))]
    DuplicateMuscleName {
        /// The name.
        name: String,
        /// The 1-based index of the muscle that has it first.
        first: usize,
    },
    /// A muscle's `family` is not one armdyn knows.
    #[error(
        "{field} must be \"degroote2016\" (De Groote et al. 2016) or \"thelen2003\" (Thelen 2003, OpenSim's Thelen2003Muscle), got {got:?}"
    )]
    MuscleFamily {
        /// The field, `muscles[i].family`.
        field: String,
        /// The value as written.
        got: String,
    },
    /// A muscle's `activation` is not a law armdyn knows.
    #[error("{field} must be \"degroote2016\" or \"thelen2003\", got {got:?}")]
    ActivationLaw {
        /// The field, `muscles[i].activation`.
        field: String,
        /// The value as written.
        got: String,
    },
    /// A muscle's `tendon` is neither `rigid` nor `elastic`.
    #[error("{field} must be \"rigid\" or \"elastic\", got {got:?}")]
    Tendon {
        /// The field, `muscles[i].tendon`.
        field: String,
        /// The value as written.
        got: String,
    },
    /// A list that needs one value per joint has another length.
    #[error("{field} needs one value per joint ({joints}), got {got}")]
    PerJoint {
        /// The field.
        field: String,
        /// How many values were given.
        got: usize,
        /// The model's number of joints.
        joints: usize,
    },
    /// A value outside its range.
    #[error("{field} must be {range}, got {}", number(*value))]
    OutOfRange {
        /// The field.
        field: String,
        /// The value.
        value: f64,
        /// The range with its unit.
        range: &'static str,
    },
    /// A muscle's tendon kind, activation law or time constant differs from the first muscle's:
    /// the muscles of one model are simulated as one system and share them.
    #[error(
        "{field} = {value} differs from muscles[{first}]'s {first_value}: the muscles of a \
         model share the tendon kind, the activation law and its time constants"
    )]
    MuscleSettingDiffers {
        /// The field.
        field: String,
        /// Its value.
        value: String,
        /// The 1-based index of the first muscle.
        first: usize,
        /// The first muscle's value.
        first_value: String,
    },
    /// A muscle path point names a frame that is neither a link of the model nor `ground`.
    #[error(
        "{field}: no link named {} (the links: {links}; or \"ground\")",
        show(name)
    )]
    UnknownPathLink {
        /// The field, `muscles[i].path.points[k].link`.
        field: String,
        /// The name as written.
        name: String,
        /// The model's link names, comma-separated.
        links: String,
    },
    /// A geometric muscle path with fewer than two points.
    #[error("{field} needs at least two points (an origin and an insertion), got {got}")]
    TooFewPathPoints {
        /// The field, `muscles[i].path.points`.
        field: String,
        /// How many were given.
        got: usize,
    },
    /// A path point without exactly two coordinates.
    #[error("{field} needs two coordinates [x, y] in m (x along the link, y across it), got {got}")]
    PointCoordinates {
        /// The field, `muscles[i].path.points[k].at`.
        field: String,
        /// How many were given.
        got: usize,
    },
    /// A path point of a spatial chain without exactly three coordinates.
    #[error("{field} needs three coordinates [x, y, z] in m, in its link's frame, got {got}")]
    SpatialPointCoordinates {
        /// The field, `muscles[i].path.points[k].at`.
        field: String,
        /// How many were given.
        got: usize,
    },
    /// A path point at the same place of the same frame as the point before it: a segment of
    /// length zero at every posture, whose direction (and so the moment arm) is undefined.
    #[error("{field} is the same point as point {previous} before it (a segment of length zero)")]
    CoincidentPathPoints {
        /// The field, `muscles[i].path.points[k]`.
        field: String,
        /// The 1-based index of the point before.
        previous: usize,
    },
    /// A link has neither `inertia` nor `shape`.
    #[error("{link}: missing `inertia` (or `shape`)")]
    NoInertia {
        /// The link, `links[i]`.
        link: String,
    },
    /// A problem of a spatial model ([`SpatialModel::validate`](crate::SpatialModel::validate)).
    #[error(transparent)]
    Spatial(crate::spatial_issue::SpatialIssue),
}

impl IssueKind {
    /// Whether two problems are alike for the purpose of shortening a long
    /// report: the same kind, about the same field of possibly different links
    /// (`links[3].mass is missing` is like `links[7].mass is missing`).
    pub fn is_like(&self, other: &IssueKind) -> bool {
        self.like_key() == other.like_key()
    }

    /// The kind and its field with link indices removed.
    pub(crate) fn like_key(&self) -> (std::mem::Discriminant<IssueKind>, String) {
        let field = match self {
            IssueKind::LinkName { field, .. }
            | IssueKind::Missing { field, .. }
            | IssueKind::NotFinite { field, .. }
            | IssueKind::NotPositive { field, .. }
            | IssueKind::Negative { field, .. }
            | IssueKind::TooLarge { field, .. }
            | IssueKind::TooSmall { field, .. }
            | IssueKind::ComBeyondLength { field, .. }
            | IssueKind::MuscleFamily { field, .. }
            | IssueKind::Tendon { field, .. }
            | IssueKind::ActivationLaw { field, .. }
            | IssueKind::PerJoint { field, .. }
            | IssueKind::OutOfRange { field, .. }
            | IssueKind::MuscleSettingDiffers { field, .. }
            | IssueKind::UnknownPathLink { field, .. }
            | IssueKind::TooFewPathPoints { field, .. }
            | IssueKind::PointCoordinates { field, .. }
            | IssueKind::SpatialPointCoordinates { field, .. }
            | IssueKind::CoincidentPathPoints { field, .. } => without_indices(field),
            // One spatial kind of problem is like another of the same kind.
            IssueKind::Spatial(issue) => issue.like_key(),
            _ => String::new(),
        };
        (std::mem::discriminant(self), field)
    }
}

/// `links[12].mass` → `links[].mass`.
pub(crate) fn without_indices(field: &str) -> String {
    let mut out = String::with_capacity(field.len());
    let mut in_index = false;
    for c in field.chars() {
        match c {
            '[' => {
                in_index = true;
                out.push(c);
            }
            ']' => {
                in_index = false;
                out.push(c);
            }
            _ if in_index => {}
            _ => out.push(c),
        }
    }
    out
}

/// A number for a message: as Rust writes it where it is ordinary, in
/// scientific notation (`1e308`, `1e-320`) where it is huge or tiny.
fn number(v: f64) -> String {
    crate::human(v).to_string()
}

/// A value and its unit (`1e308 kg`), or the bare value when the unit is empty.
fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        number(v)
    } else {
        format!("{} {unit}", number(v))
    }
}

/// The magnitude bounds of every model value, planar or spatial, from every
/// front end: a finite `value` must be zero or have a magnitude in
/// [`MIN_VALUE`] … [`MAX_VALUE`]. The error is [`IssueKind::TooLarge`] or
/// [`IssueKind::TooSmall`], naming `field` (and `unit`, when not empty).
///
/// ```
/// use armdyn_model::{check_magnitude, MAX_VALUE};
///
/// assert!(check_magnitude("mass", "kg", MAX_VALUE).is_ok());
/// assert!(check_magnitude("mass", "kg", 0.0).is_ok());
/// assert_eq!(
///     check_magnitude("mass", "kg", 1e308).unwrap_err().to_string(),
///     "mass = 1e308 kg is too large: model values must be at most 1e50 (products of larger ones overflow)"
/// );
/// assert!(check_magnitude("com[1]", "", -1e-320).is_err());
/// ```
pub fn check_magnitude(field: &str, unit: &'static str, value: f64) -> Result<(), IssueKind> {
    let field = field.to_string();
    if value.abs() > MAX_VALUE {
        Err(IssueKind::TooLarge { field, unit, value })
    } else if value != 0.0 && value.abs() < MIN_VALUE {
        Err(IssueKind::TooSmall { field, unit, value })
    } else {
        Ok(())
    }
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
            if let Err(reason) = check_identifier(&name.value) {
                issues.push(Issue {
                    at: name.at,
                    field: "name".into(),
                    kind: IssueKind::ModelName {
                        name: name.value.clone(),
                        reason,
                    },
                });
            }
            name.value
        }
        None => {
            if let Err(reason) = check_identifier(default_name) {
                issues.push(Issue {
                    at: raw.links_at.clone(),
                    field: "name".into(),
                    kind: IssueKind::DefaultName {
                        name: default_name.to_string(),
                        reason,
                    },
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
                    kind: IssueKind::Angles {
                        got: other.to_string(),
                    },
                });
                AngleConvention::Relative
            }
        },
        None => AngleConvention::Relative,
    };

    let damping = match raw.damping {
        Some(d) => match d.value.as_str() {
            "relative" => DampingConvention::Relative,
            "absolute" => DampingConvention::Absolute,
            other => {
                issues.push(Issue {
                    at: d.at,
                    field: "damping".into(),
                    kind: IssueKind::Damping {
                        got: other.to_string(),
                    },
                });
                DampingConvention::of_coordinates(angles)
            }
        },
        None => DampingConvention::of_coordinates(angles),
    };

    if raw.links.is_empty() {
        issues.push(Issue {
            at: raw.links_at.clone(),
            field: "links".into(),
            kind: IssueKind::NoLinks,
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
            damping,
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

/// Checks that a located number is finite, within `bound` and within the
/// magnitudes [`MIN_VALUE`] … [`MAX_VALUE`] (or zero); records an issue and
/// returns `false` otherwise.
fn check_number<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    value: &Located<f64, L>,
    field: &str,
    unit: &'static str,
    bound: Bound,
) -> bool {
    let v = value.value;
    let field = field.to_string();
    let kind = if !v.is_finite() {
        IssueKind::NotFinite { field, value: v }
    } else {
        match bound {
            Bound::Positive if v <= 0.0 => IssueKind::NotPositive {
                field,
                unit,
                value: v,
            },
            Bound::NonNegative if v < 0.0 => IssueKind::Negative {
                field,
                unit,
                value: v,
            },
            _ => match check_magnitude(&field, unit, v) {
                Ok(()) => return true,
                Err(kind) => kind,
            },
        }
    };
    issues.push(Issue {
        at: value.at.clone(),
        field: kind_field(&kind),
        kind,
    });
    false
}

/// The field a number's issue is about.
fn kind_field(kind: &IssueKind) -> String {
    match kind {
        IssueKind::NotFinite { field, .. }
        | IssueKind::NotPositive { field, .. }
        | IssueKind::Negative { field, .. }
        | IssueKind::TooLarge { field, .. }
        | IssueKind::TooSmall { field, .. } => field.clone(),
        _ => String::new(),
    }
}

/// Whether a missing value is a problem.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Required {
    Yes,
    /// Only because the link has no `shape`.
    WithoutShape,
    No,
}

/// Checks an optional number; a missing one is reported as missing when
/// `required`. Returns the value when it is present and valid.
fn check_optional<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    value: &Option<Located<f64, L>>,
    link_at: &L,
    field: &str,
    unit: &'static str,
    bound: Bound,
    required: Required,
) -> Option<f64> {
    match value {
        Some(v) => check_number(issues, v, field, unit, bound).then_some(v.value),
        None => {
            if required != Required::No {
                issues.push(Issue {
                    at: link_at.clone(),
                    field: field.to_string(),
                    kind: IssueKind::Missing {
                        field: field.to_string(),
                        without_shape: required == Required::WithoutShape,
                    },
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
            if let Err(reason) = check_identifier(&n.value) {
                issues.push(Issue {
                    at: n.at.clone(),
                    field: f("name"),
                    kind: IssueKind::LinkName {
                        field: f("name"),
                        name: n.value.clone(),
                        reason,
                    },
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
            kind: IssueKind::DuplicateLinkName {
                name: name.clone(),
                first: *first,
            },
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
        Required::Yes,
    );
    let length = check_optional(
        issues,
        &raw.length,
        &at,
        &f("length"),
        "m",
        Bound::Positive,
        Required::Yes,
    );
    let com_required = raw.shape.is_none();
    let com = check_optional(
        issues,
        &raw.com,
        &at,
        &f("com"),
        "m",
        Bound::NonNegative,
        if com_required {
            Required::WithoutShape
        } else {
            Required::No
        },
    );
    if let (Some(c), Some(l), Some(raw_com)) = (com, length, &raw.com)
        && c > l
    {
        issues.push(Issue {
            at: raw_com.at.clone(),
            field: f("com"),
            kind: IssueKind::ComBeyondLength {
                field: f("com"),
                com: c,
                length: l,
            },
        });
    }
    let damping = check_optional(
        issues,
        &raw.damping,
        &at,
        &f("damping"),
        "N·m·s/rad",
        Bound::NonNegative,
        Required::No,
    );
    let given_inertia = check_optional(
        issues,
        &raw.inertia,
        &at,
        &f("inertia"),
        "kg·m²",
        Bound::NonNegative,
        Required::No,
    );

    let (inertia, com) = match (&raw.inertia, &raw.shape) {
        (Some(_), Some(shape)) => {
            issues.push(Issue {
                at: shape.at.clone(),
                field: p.clone(),
                kind: IssueKind::InertiaAndShape { link: p.clone() },
            });
            (given_inertia, com)
        }
        (None, None) => {
            issues.push(Issue {
                at: at.clone(),
                field: f("inertia"),
                kind: IssueKind::NoInertia { link: p.clone() },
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
