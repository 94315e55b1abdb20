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
    /// A problem of what a model file says, as its reader finds it (before validation).
    #[error(transparent)]
    Read(ReadIssue),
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

/// A problem a reader of spatial model files finds in what was written, before there is a
/// model ([`SpatialIssue::Read`]): the `[[joints]]` and DH files, `arm_dynamics!`'s tokens and
/// URDF files share these. Fields are paths as the reader names them (`joints[2].link.mass`,
/// or ``link `forearm`.inertial.mass`` in a URDF file).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReadIssue {
    /// A key the format does not have.
    #[error("unknown key `{field}`{}", suggestion.as_ref().map_or(String::new(), |s| format!("; did you mean `{s}`?")))]
    UnknownKey {
        /// The key's path.
        field: String,
        /// A known key close to it, if one is.
        suggestion: Option<&'static str>,
    },
    /// A value of the wrong kind (a string where a number belongs).
    #[error("{field} {expected}, got {got}")]
    WrongKind {
        /// The field.
        field: String,
        /// What it must be, e.g. "must be a number".
        expected: String,
        /// The kind of value found, e.g. "a string".
        got: &'static str,
    },
    /// A required value, attribute or element is missing.
    #[error("{field} is missing")]
    Missing {
        /// The field.
        field: String,
    },
    /// Text that must be a number (or an angle expression such as `pi/2`) is not.
    #[error("{field}: {text:?} is not a finite number")]
    NotANumber {
        /// The field.
        field: String,
        /// The text as written.
        text: String,
    },
    /// An integer too large for a 64-bit integer.
    #[error("{field}: the number is out of range")]
    Unrepresentable {
        /// The field.
        field: String,
    },
    /// A list with the wrong number of entries.
    #[error("{field} must hold {expected} numbers, got {got}")]
    Count {
        /// The field.
        field: String,
        /// How many it must hold.
        expected: usize,
        /// How many it holds.
        got: usize,
    },
    /// A joint type the format does not have.
    #[error("{field} {got:?} is not a joint type")]
    UnknownJointType {
        /// The field (`joints[i].type`, `dh[i].joint`, ``joint `j`.type``).
        field: String,
        /// The type as written.
        got: String,
    },
    /// A joint type with more than one coordinate (`floating`, `planar`).
    #[error("{field} {got:?} is not supported: a serial chain has one coordinate per joint")]
    UnsupportedJointType {
        /// The field.
        field: String,
        /// The type as written.
        got: String,
    },
    /// A value only a movable joint has (an axis, damping), given to a fixed one.
    #[error("{field} is not allowed: a fixed joint does not move")]
    OnFixedJoint {
        /// The field.
        field: String,
    },
    /// A `shape` that is none of the known shapes.
    #[error("{field} is not a known shape (point, rod, cylinder, box, sphere)")]
    Shape {
        /// The field.
        field: String,
    },
    /// A box with an edge that is not positive.
    #[error("{field} must be > 0 m in every direction, got {size:?}")]
    BoxSize {
        /// The field.
        field: String,
        /// The edges, m.
        size: [f64; 3],
    },
    /// A DH `convention` that is neither `standard` nor `modified`.
    #[error("convention must be \"standard\" or \"modified\" (Craig), got {got:?}")]
    Convention {
        /// The convention as written.
        got: String,
    },
    /// Both `[[joints]]` and a DH table.
    #[error("a model is either `[[joints]]` or a DH table, not both")]
    JointsAndDh,
    /// A DH table without rows.
    #[error("the DH table has no rows")]
    NoDhRows,
    /// A number given for the gravity vector of a spatial model.
    #[error("gravity of a spatial model is a vector [gx, gy, gz] in m/s²")]
    GravityNotVector,
    /// A problem of a URDF file's structure.
    #[error(transparent)]
    Urdf(UrdfIssue),
}

/// Which end of the chain a URDF import was asked for ([`UrdfIssue::NoSuchLink`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainEnd {
    /// The fixed base.
    Root,
    /// The last link.
    Tip,
}

impl core::fmt::Display for ChainEnd {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ChainEnd::Root => "root",
            ChainEnd::Tip => "tip",
        })
    }
}

/// Why a joint cannot be locked at a given position ([`UrdfIssue::NotLockable`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LockRefusal {
    /// Side branches are dropped, not locked.
    #[error("side branches are dropped, not locked")]
    Dropped,
    /// The joint is no movable joint in a side branch of the chain.
    #[error("it is no movable joint in a side branch of the chain")]
    NotInSideBranch,
    /// The joint is neither revolute, continuous nor prismatic.
    #[error("only revolute, continuous and prismatic joints can be locked at a given position")]
    NotOneCoordinate,
}

/// A problem of a URDF file's elements and of the tree they form
/// ([`ReadIssue::Urdf`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfIssue {
    /// The root element is not `<robot>`.
    #[error("the root element is <{0}>, not <robot>: not a URDF file")]
    NotRobot(String),
    /// A `<link>` or `<joint>` without a `name`.
    #[error("<{of}> has no `name`")]
    Unnamed {
        /// Which element.
        of: NameOf,
    },
    /// Two links, or two joints, of the same name.
    #[error("{of} `{name}` is defined twice")]
    DefinedTwice {
        /// Which elements.
        of: NameOf,
        /// The name.
        name: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("joint `{joint}`: {tag} link `{link}` does not exist")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        tag: &'static str,
        /// The link named.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link `{link}` has two parents: joint `{first}` and joint `{second}`")]
    TwoParents {
        /// The link.
        link: String,
        /// The first joint.
        first: String,
        /// The second joint.
        second: String,
    },
    /// Joints that close a loop.
    #[error("joints {joints:?} form a closed loop")]
    Loop {
        /// The joints in the loop (or one joint that leads back), sorted.
        joints: Vec<String>,
    },
    /// The robot has no `<link>`.
    #[error("the robot has no <link>")]
    NoLinks,
    /// Every link is some joint's child.
    #[error("every link is some joint's child: the joints form a loop")]
    NoRoot,
    /// Several links are no joint's child, and no root was chosen.
    #[error("several links are no joint's child: {links:?}")]
    SeveralRoots {
        /// Those links.
        links: Vec<String>,
    },
    /// The root or tip asked for does not exist.
    #[error("{end} link `{link}` does not exist")]
    NoSuchLink {
        /// Which end.
        end: ChainEnd,
        /// The link asked for.
        link: String,
    },
    /// The tip asked for does not lie below the root.
    #[error("tip link `{tip}` does not lie below the root link `{root}`")]
    TipNotBelowRoot {
        /// The tip.
        tip: String,
        /// The root.
        root: String,
    },
    /// The tree branches and no tip was chosen.
    #[error("the tree branches at link `{link}`; leaves: {leaves:?}")]
    Branches {
        /// The link where it branches.
        link: String,
        /// The leaves below the root.
        leaves: Vec<String>,
    },
    /// A `<mimic>` joint on the chain.
    #[error("joint `{joint}`: mimic joints are not supported")]
    Mimic {
        /// The joint.
        joint: String,
    },
    /// A joint that cannot be locked at the position given for it.
    #[error("joint `{joint}` cannot be locked at a given position: {why}")]
    NotLockable {
        /// The joint.
        joint: String,
        /// Why not.
        why: LockRefusal,
    },
    /// XML elements nested deeper than [`crate::urdf::MAX_XML_DEPTH`].
    #[error("XML elements nest deeper than {0} levels")]
    TooDeep(usize),
}

impl From<ReadIssue> for crate::IssueKind {
    fn from(issue: ReadIssue) -> crate::IssueKind {
        crate::IssueKind::Spatial(SpatialIssue::Read(issue))
    }
}

impl From<UrdfIssue> for crate::IssueKind {
    fn from(issue: UrdfIssue) -> crate::IssueKind {
        ReadIssue::Urdf(issue).into()
    }
}

impl From<SpatialIssue> for crate::IssueKind {
    fn from(issue: SpatialIssue) -> crate::IssueKind {
        crate::IssueKind::Spatial(issue)
    }
}

impl SpatialIssue {
    /// The key under which alike problems are summarised: the kind (to the innermost
    /// variant) and its field with indices removed.
    pub(crate) fn like_key(&self) -> String {
        let field = |f: &str| crate::raw::without_indices(f);
        match self {
            SpatialIssue::Read(r) => {
                let f = match r {
                    ReadIssue::UnknownKey { field: f, .. }
                    | ReadIssue::WrongKind { field: f, .. }
                    | ReadIssue::Missing { field: f }
                    | ReadIssue::NotANumber { field: f, .. }
                    | ReadIssue::Unrepresentable { field: f }
                    | ReadIssue::Count { field: f, .. }
                    | ReadIssue::UnknownJointType { field: f, .. }
                    | ReadIssue::UnsupportedJointType { field: f, .. }
                    | ReadIssue::OnFixedJoint { field: f }
                    | ReadIssue::Shape { field: f }
                    | ReadIssue::BoxSize { field: f, .. } => field(f),
                    ReadIssue::Urdf(u) => format!("{:?}", std::mem::discriminant(u)),
                    _ => String::new(),
                };
                format!("{:?} {f}", std::mem::discriminant(r))
            }
            SpatialIssue::Name { field: f, .. }
            | SpatialIssue::NotFinite { field: f }
            | SpatialIssue::Axis { field: f, .. }
            | SpatialIssue::Limit { field: f, .. }
            | SpatialIssue::MasslessWithInertia { field: f }
            | SpatialIssue::Inertia { field: f, .. } => {
                format!("{:?} {}", std::mem::discriminant(self), field(f))
            }
            _ => format!("{:?}", std::mem::discriminant(self)),
        }
    }
}
