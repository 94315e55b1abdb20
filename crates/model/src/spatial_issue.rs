//! What is wrong with a spatial model, as [`SpatialModel::validate`](crate::SpatialModel::validate)
//! finds it: the kinds of its [`FieldError`](crate::FieldError)s (as
//! [`IssueKind`](crate::IssueKind) gives those of planar models), each with the values it is
//! about. The `Display` of each is the problem's message.

use crate::ident::IdentifierError;
use crate::spatial::JointType;

/// A problem of a spatial model ([`IssueKind::Spatial`](crate::IssueKind::Spatial)).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpatialIssue {
    /// A name (the model's, the base's, a joint's or a link's) is not an identifier.
    #[error("{field} `{name}` {reason}")]
    Name {
        /// The field: `name`, `base`, `joints[i].name` or `joints[i].link.name`.
        field: String,
        /// The name as given.
        name: String,
        /// Why it cannot be used.
        reason: IdentifierError,
    },
    /// Two joints, or two links (the base included), have the same name.
    #[error("duplicate {of} name `{name}`")]
    DuplicateName {
        /// Whose names: joints' or links'.
        of: NameOf,
        /// The name.
        name: String,
    },
    /// The gravity vector is not finite.
    #[error("gravity must be finite, got {gravity:?}")]
    GravityNotFinite {
        /// The gravity vector, m/s².
        gravity: [f64; 3],
    },
    /// A pose (`tip`, `joints[i].origin`) or a centre of mass is not finite.
    #[error("{field} must be finite")]
    NotFinite {
        /// The field.
        field: String,
    },
    /// No joint moves.
    #[error("a spatial model needs at least one movable joint (revolute, continuous or prismatic)")]
    NoMovableJoint,
    /// A movable joint's axis is not a usable direction.
    #[error("{field} {problem}")]
    Axis {
        /// The field, `joints[i].axis`.
        field: String,
        /// What is wrong with it.
        problem: AxisProblem,
    },
    /// A joint limit is invalid.
    #[error("{field} {problem}")]
    Limit {
        /// The field, `joints[i].limits.lower` (`upper`, `velocity`, `effort`).
        field: String,
        /// What is wrong with it.
        problem: LimitProblem,
    },
    /// A link without mass has a centre of mass or an inertia.
    #[error("{field} is massless but has a centre of mass or inertia")]
    MasslessWithInertia {
        /// The link, `joints[i].link`.
        field: String,
    },
    /// A link's inertia tensor belongs to no rigid body.
    #[error("{field} {problem}")]
    Inertia {
        /// The field, `joints[i].link.inertia`.
        field: String,
        /// What is wrong with it.
        problem: InertiaProblem,
    },
    /// The chain as assembled (poses composed, fixed joints merged) cannot be computed.
    #[error("{0}")]
    Assembly(AssemblyProblem),
    /// A movable joint moves no mass: every link from it to the tip is massless.
    #[error("joint `{joint}` moves no mass: every link from it to the tip is massless")]
    IdleJoint {
        /// The joint's name.
        joint: String,
    },
}

/// Whose names repeat ([`SpatialIssue::DuplicateName`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NameOf {
    /// The joints'.
    Joint,
    /// The links' (the base included).
    Link,
}

impl core::fmt::Display for NameOf {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            NameOf::Joint => "joint",
            NameOf::Link => "link",
        })
    }
}

/// Why an axis is not a usable direction; the message completes "the axis …".
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AxisProblem {
    /// A component is infinite or NaN.
    #[error("must be finite, got {0:?}")]
    NotFinite([f64; 3]),
    /// Its length is below 10⁻⁹.
    #[error("must be a nonzero direction, got {0:?}")]
    Zero([f64; 3]),
    /// Its length overflows.
    #[error("must have a length a floating-point number holds, got {0:?}")]
    Overflow([f64; 3]),
    /// It is not of unit length (a model built in code must give unit axes).
    #[error("must be a unit vector, got {0:?}")]
    NotUnit([f64; 3]),
}

/// Why a joint limit is invalid; the message completes "the limit …".
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LimitProblem {
    /// The limit is infinite or NaN.
    #[error("must be finite, got {0}")]
    NotFinite(f64),
    /// A position limit on a joint without position limits.
    #[error("is not allowed: a {} joint has no position limits", .0.as_str())]
    NoPositionLimits(JointType),
    /// The upper position limit lies below the lower one.
    #[error("= {upper} lies below the lower limit {lower}")]
    BelowLower {
        /// The upper limit.
        upper: f64,
        /// The lower limit.
        lower: f64,
    },
    /// A velocity or effort limit is negative.
    #[error("must be >= 0 {unit}, got {value}")]
    Negative {
        /// The limit.
        value: f64,
        /// Its unit.
        unit: &'static str,
    },
    /// A velocity or effort limit on a fixed joint.
    #[error("is not allowed: a fixed joint does not move")]
    Fixed,
}

/// Why an inertia tensor belongs to no rigid body; the message completes "the inertia …".
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InertiaProblem {
    /// A component is infinite or NaN.
    #[error("must be finite, got {0}")]
    NotFinite(f64),
    /// A principal moment is negative (beyond the tolerance).
    #[error(
        "is not positive semi-definite: its principal moments are {:.6e}, {:.6e}, {:.6e} kg·m²",
        .0[0], .0[1], .0[2]
    )]
    NotPositiveSemiDefinite([f64; 3]),
    /// The principal moments `A ≤ B ≤ C` break `A + B ≥ C` (beyond the tolerance).
    #[error(
        "violates the triangle inequality: its principal moments {:.6e} + {:.6e} < {:.6e} kg·m², which no rigid body has",
        .0[0], .0[1], .0[2]
    )]
    Triangle([f64; 3]),
}

/// Why the assembled chain cannot be computed ([`SpatialIssue::Assembly`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssemblyProblem {
    /// The origins up to a joint add up to more than a double holds.
    #[error(
        "joint `{joint}`: the origins up to this joint add up to more than a floating-point \
         number holds, so its pose overflows"
    )]
    PoseOverflow {
        /// The joint's name.
        joint: String,
    },
    /// The origins and the tip add up to more than a double holds.
    #[error(
        "the origins and the tip add up to more than a floating-point number holds, so the \
         tip's pose overflows"
    )]
    TipOverflow,
    /// A link with the links fixed to it has a mass, centre of mass or inertia that is not
    /// finite.
    #[error(
        "link `{link}` with the links fixed to it: its mass, centre of mass or inertia is not \
         finite (the values are too large to combine)"
    )]
    MergedNotFinite {
        /// The link's name.
        link: String,
    },
    /// A link with the links fixed to it has an inertia no rigid body has.
    #[error("link `{link}` with the links fixed to it: the inertia {problem}")]
    MergedInertia {
        /// The link's name.
        link: String,
        /// What is wrong with the combined inertia.
        problem: InertiaProblem,
    },
}

impl AssemblyProblem {
    /// Whether the problem is a link's (its combined mass properties), not a pose's.
    pub fn is_link(&self) -> bool {
        matches!(
            self,
            AssemblyProblem::MergedNotFinite { .. } | AssemblyProblem::MergedInertia { .. }
        )
    }
}
