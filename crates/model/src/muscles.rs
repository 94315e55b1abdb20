//! Muscles of a planar or spatial model (`[[muscles]]` in a model file): plain typed data,
//! validated with the links.
//!
//! A muscle is a Hill-type musculotendon of a `family` (De Groote et al. 2016, or Thelen 2003
//! as OpenSim's `Thelen2003Muscle`), with a rigid or elastic tendon, its parameters in SI units and a path that gives
//! its length `l(q)` over the joint angles:
//!
//! * `constant`: `l(q) = length − Σⱼ rⱼ qⱼ`, moment arms `rⱼ` per joint (m per rad);
//! * `polynomial` (MotorNet's arm26 form): `l(q) = a₀ + Σⱼ (a₁ⱼ + a₂ⱼ dⱼ) dⱼ`,
//!   `dⱼ = qⱼ − a₃ⱼ`, so the moment arm is `rⱼ = −(a₁ⱼ + 2 a₂ⱼ dⱼ)`;
//! * `points` (OpenSim's `GeometryPath` without wrapping): an origin, via points and an
//!   insertion, each fixed in a link (`at = [x, y]` in m, x along the link from its proximal
//!   joint, y perpendicular to it, counter-clockwise) or in `"ground"` (the fixed frame: x
//!   horizontal, y up, origin at the first joint), joined by straight segments:
//!   `l(q) = Σₛ ‖pₛ₊₁(q) − pₛ(q)‖`.
//!
//! Moment arms follow OpenSim's sign: `r = −∂l/∂q`, positive when the muscle shortens as the
//! joint angle grows, so that a tension `F` adds the joint torque `r F`.
//!
//! ```toml
//! [[muscles]]
//! name = "biceps"
//! family = "degroote2016"          # or "thelen2003"; optional, the default
//! tendon = "rigid"                 # or "elastic"; optional, default "rigid"
//! max_isometric_force = 414.0      # N, > 0
//! optimal_fiber_length = 0.137     # m, > 0
//! tendon_slack_length = 0.204      # m, > 0
//! max_contraction_velocity = 10.0  # optimal fibre lengths per second, > 0; optional, 10
//! optimal_pennation_angle = 0.0    # rad, in [0, π/2); optional, 0
//! fiber_damping = 0.1              # β of the rigid tendon, ≥ 0; optional, 0.1
//! activation = "degroote2016"     # or "thelen2003" (MotorNet's, OpenSim's); optional
//! activation_time_constant = 0.015    # s, > 0; optional, 0.015
//! deactivation_time_constant = 0.060  # s, > 0; optional, 0.060 (Thelen 2003: 0.050)
//! path = { polynomial = { a0 = 0.3329, a1 = [-0.03, -0.016], a2 = [0.0, -5.7e-3], a3 = [3.1416, 0.0] } }
//! # or path = { constant = { length = 0.33, moment_arms = [0.03, 0.02] } }
//! # or path = { points = [ { link = "upper_arm", at = [0.02, 0.01] },
//! #                        { link = "forearm", at = [0.05, 0.0] } ] }
//! ```
//!
//! In a spatial model file (`[[joints]]` or a DH table) the keys are the same; a point is
//! `{ link = "forearm", at = [x, y, z] }`, three coordinates in m in the frame of a link of the
//! chain (the frame its `com` and `inertia` are given in; links of fixed joints included), or
//! in the base (`"ground"` or the base's name); constant and polynomial paths have one value
//! per movable joint ([`validate_spatial_muscles`], [`SpatialPathPoint`]).
//!
//! `a2` and `a3` may be left out (zeros). Every array has one value per joint. The muscles of
//! one model are simulated as one system: they share the tendon kind, the activation law and
//! its time constants (a muscle that differs from the first is reported).

use std::collections::HashMap;

use serde::Serialize;

use crate::ident::check_identifier;
use crate::raw::{Issue, IssueKind, Located, check_magnitude};

/// The musculotendon model of a muscle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MuscleFamily {
    /// De Groote et al. (2016), as `sympy.physics.biomechanics` defines it. Written
    /// `"degroote2016"`.
    DeGroote2016,
    /// Thelen (2003), as OpenSim 4.6's `Thelen2003Muscle` computes it, with its default
    /// constants (`fiber_damping` is not used: the model has none). Written `"thelen2003"`.
    Thelen2003,
}

impl MuscleFamily {
    /// The spelling in model files.
    pub fn as_str(self) -> &'static str {
        match self {
            MuscleFamily::DeGroote2016 => "degroote2016",
            MuscleFamily::Thelen2003 => "thelen2003",
        }
    }
}

/// Rigid or elastic tendon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TendonKind {
    /// The tendon keeps its slack length (no state). Written `"rigid"`.
    Rigid,
    /// The tendon stretches; the normalized fibre length is a state. Written `"elastic"`.
    Elastic,
}

impl TendonKind {
    /// The spelling in model files.
    pub fn as_str(self) -> &'static str {
        match self {
            TendonKind::Rigid => "rigid",
            TendonKind::Elastic => "elastic",
        }
    }
}

/// A muscle's first-order activation law (the excitation `e` drives the activation `a`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ActivationLaw {
    /// De Groote et al. (2016): a `tanh`-smoothed switch between the activation and
    /// deactivation time constants. Written `"degroote2016"`.
    DeGroote2016,
    /// Thelen (2003), as MotorNet and OpenSim use it: `τ = τ_a (½ + 1.5 a)` while activating,
    /// `τ_d / (½ + 1.5 a)` while deactivating. Written `"thelen2003"`.
    Thelen2003,
}

impl ActivationLaw {
    /// The spelling in model files.
    pub fn as_str(self) -> &'static str {
        match self {
            ActivationLaw::DeGroote2016 => "degroote2016",
            ActivationLaw::Thelen2003 => "thelen2003",
        }
    }

    /// The published deactivation time constant, s: 0.060 (De Groote 2016), 0.050 (Thelen
    /// 2003).
    pub fn default_deactivation_time_constant(self) -> f64 {
        match self {
            ActivationLaw::DeGroote2016 => defaults::DEACTIVATION_TIME_CONSTANT,
            ActivationLaw::Thelen2003 => defaults::THELEN_DEACTIVATION_TIME_CONSTANT,
        }
    }
}

/// A muscle's path: its length as a function of the joint angles (one entry per joint).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum MusclePathSpec {
    /// `l(q) = length − Σⱼ moment_armsⱼ qⱼ`.
    Constant {
        /// The length at `q = 0`, m.
        length: f64,
        /// `rⱼ = −∂l/∂qⱼ`, m/rad.
        moment_arms: Vec<f64>,
    },
    /// `l(q) = a0 + Σⱼ (a1ⱼ + a2ⱼ dⱼ) dⱼ`, `dⱼ = qⱼ − a3ⱼ`.
    Polynomial {
        /// m.
        a0: f64,
        /// m/rad.
        a1: Vec<f64>,
        /// m/rad².
        a2: Vec<f64>,
        /// rad.
        a3: Vec<f64>,
    },
    /// Straight segments through at least two points: `l(q) = Σₛ ‖pₛ₊₁(q) − pₛ(q)‖`.
    Points(Vec<PathPoint>),
    /// The same on a spatial chain: points with three coordinates in the links' frames.
    SpatialPoints(Vec<SpatialPathPoint>),
}

/// The frame a path point is fixed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PointFrame {
    /// The fixed frame (x horizontal, y up, origin at the first joint). Written `"ground"`.
    Ground,
    /// Link `i` (0-based, from the base): x along the link from its proximal joint, y
    /// perpendicular to it (x rotated by +90°).
    Link(usize),
}

/// A path point: a point fixed in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathPoint {
    /// The frame it moves with.
    pub frame: PointFrame,
    /// Its coordinates in that frame, m.
    pub at: [f64; 2],
}

/// A path point of a spatial chain: a point fixed in a link of the chain or in its base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpatialPathPoint {
    /// The frame it moves with: [`PointFrame::Ground`] for the base (written with the base's
    /// name or `"ground"`), [`PointFrame::Link`]`(j)` for the child link of joint `j` (0-based
    /// in [`SpatialModel::joints`](crate::SpatialModel::joints), fixed joints included).
    pub frame: PointFrame,
    /// Its coordinates in that link's frame (the frame the link's `com` and `inertia` are
    /// given in), m.
    pub at: [f64; 3],
}

/// The names a spatial chain's path points may use.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialLinks {
    /// The base link's name (a point in it, or in `"ground"`, does not move).
    pub base: String,
    /// The child link of each joint, in joint order (fixed joints included).
    pub links: Vec<String>,
    /// The number of movable joints (the values per joint of constant and polynomial paths).
    pub dof: usize,
}

impl SpatialLinks {
    /// The names of `model`'s links.
    pub fn of(model: &crate::SpatialModel) -> SpatialLinks {
        SpatialLinks {
            base: model.base.clone(),
            links: model.joints.iter().map(|j| j.link.name.clone()).collect(),
            dof: model.dof(),
        }
    }
}

/// One validated muscle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MuscleSpec {
    /// Identifier-like, unique among the model's muscles.
    pub name: String,
    /// The musculotendon model.
    pub family: MuscleFamily,
    /// Rigid or elastic tendon.
    pub tendon: TendonKind,
    /// Fᴹ_max, N, > 0.
    pub max_isometric_force: f64,
    /// lᴹ_opt, m, > 0.
    pub optimal_fiber_length: f64,
    /// lᵀ_slack, m, > 0.
    pub tendon_slack_length: f64,
    /// v_max, optimal fibre lengths per second, > 0 (10).
    pub max_contraction_velocity: f64,
    /// α_opt, rad, in `[0, π/2)` (0).
    pub optimal_pennation_angle: f64,
    /// β, the rigid tendon's fibre damping, ≥ 0 (0.1).
    pub fiber_damping: f64,
    /// The activation law (De Groote 2016).
    pub activation: ActivationLaw,
    /// τ_a, s, > 0 (0.015).
    pub activation_time_constant: f64,
    /// τ_d, s, > 0 (0.060; Thelen 2003: 0.050).
    pub deactivation_time_constant: f64,
    /// Its path over the joints.
    pub path: MusclePathSpec,
}

/// Defaults of the optional muscle parameters (De Groote et al. 2016, as SymPy's
/// `MusculotendonDeGroote2016` and `FirstOrderActivationDeGroote2016` set them).
pub mod defaults {
    /// v_max, optimal fibre lengths per second.
    pub const MAX_CONTRACTION_VELOCITY: f64 = 10.0;
    /// α_opt, rad.
    pub const OPTIMAL_PENNATION_ANGLE: f64 = 0.0;
    /// β.
    pub const FIBER_DAMPING: f64 = 0.1;
    /// τ_a, s.
    pub const ACTIVATION_TIME_CONSTANT: f64 = 0.015;
    /// τ_d, s.
    pub const DEACTIVATION_TIME_CONSTANT: f64 = 0.060;
    /// τ_d of Thelen (2003), s.
    pub const THELEN_DEACTIVATION_TIME_CONSTANT: f64 = 0.050;
}

/// A list of numbers (one per joint) as written, with each number's location.
pub type RawNumbers<L> = Located<Vec<Located<f64, L>>, L>;

/// A path as written.
#[derive(Debug, Clone, PartialEq)]
pub enum RawMusclePath<L> {
    /// `{ constant = { length, moment_arms } }`.
    Constant {
        /// `length`.
        length: Option<Located<f64, L>>,
        /// `moment_arms`.
        moment_arms: Option<RawNumbers<L>>,
    },
    /// `{ polynomial = { a0, a1, a2, a3 } }`.
    Polynomial {
        /// `a0`.
        a0: Option<Located<f64, L>>,
        /// `a1`.
        a1: Option<RawNumbers<L>>,
        /// `a2` (zeros when absent).
        a2: Option<RawNumbers<L>>,
        /// `a3` (zeros when absent).
        a3: Option<RawNumbers<L>>,
    },
    /// `{ points = [ { link, at }, … ] }`.
    Points(Vec<RawPathPoint<L>>),
}

/// A path point as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RawPathPoint<L> {
    /// The whole point table.
    pub at: L,
    /// `link`: a link name or `"ground"`.
    pub link: Option<Located<String, L>>,
    /// `at`: two coordinates.
    pub coordinates: Option<RawNumbers<L>>,
}

/// One muscle as written, before defaults and checks.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMuscle<L> {
    /// The whole muscle table; used for missing fields.
    pub at: L,
    /// Name; defaults to `muscle<i>`.
    pub name: Option<Located<String, L>>,
    /// Family; defaults to `degroote2016`.
    pub family: Option<Located<String, L>>,
    /// Tendon; defaults to `rigid`.
    pub tendon: Option<Located<String, L>>,
    /// Required.
    pub max_isometric_force: Option<Located<f64, L>>,
    /// Required.
    pub optimal_fiber_length: Option<Located<f64, L>>,
    /// Required.
    pub tendon_slack_length: Option<Located<f64, L>>,
    /// Optional.
    pub max_contraction_velocity: Option<Located<f64, L>>,
    /// Optional.
    pub optimal_pennation_angle: Option<Located<f64, L>>,
    /// Optional.
    pub fiber_damping: Option<Located<f64, L>>,
    /// Activation law; defaults to `degroote2016`.
    pub activation: Option<Located<String, L>>,
    /// Optional.
    pub activation_time_constant: Option<Located<f64, L>>,
    /// Optional.
    pub deactivation_time_constant: Option<Located<f64, L>>,
    /// Required.
    pub path: Option<Located<RawMusclePath<L>, L>>,
}

impl<L> RawMuscle<L> {
    /// A muscle table with nothing in it, at `at`.
    pub fn empty(at: L) -> RawMuscle<L> {
        RawMuscle {
            at,
            name: None,
            family: None,
            tendon: None,
            max_isometric_force: None,
            optimal_fiber_length: None,
            tendon_slack_length: None,
            max_contraction_velocity: None,
            optimal_pennation_angle: None,
            fiber_damping: None,
            activation: None,
            activation_time_constant: None,
            deactivation_time_constant: None,
            path: None,
        }
    }
}

/// The chain a model's muscles are checked against.
#[derive(Clone, Copy)]
enum Chain<'a> {
    /// A planar arm's link names, one joint each; points have two coordinates.
    Planar(&'a [String]),
    /// A spatial chain's names (`None` when the skeleton could not be read: link names and
    /// value counts go unchecked); points have three coordinates.
    Spatial(Option<&'a SpatialLinks>),
}

impl Chain<'_> {
    /// The values per joint of constant and polynomial paths, when known.
    fn joints(self) -> Option<usize> {
        match self {
            Chain::Planar(links) => Some(links.len()),
            Chain::Spatial(s) => s.map(|s| s.dof),
        }
    }
}

/// Checks every muscle against a model of `joints` joints; returns the muscles (complete only
/// when no issue was found) and every issue.
pub fn validate_muscles<L: Clone>(
    raw: Vec<RawMuscle<L>>,
    links: &[String],
) -> (Vec<MuscleSpec>, Vec<Issue<L>>) {
    validate_on(raw, Chain::Planar(links))
}

/// [`validate_muscles`] for a spatial chain: geometric paths are
/// [`MusclePathSpec::SpatialPoints`] with three coordinates per point, in the links `chain`
/// names (or its base, or `"ground"`); constant and polynomial paths have one value per
/// movable joint. With `chain` `None` (a skeleton that could not be read) every other check
/// is still made.
pub fn validate_spatial_muscles<L: Clone>(
    raw: Vec<RawMuscle<L>>,
    chain: Option<&SpatialLinks>,
) -> (Vec<MuscleSpec>, Vec<Issue<L>>) {
    validate_on(raw, Chain::Spatial(chain))
}

fn validate_on<L: Clone>(
    raw: Vec<RawMuscle<L>>,
    links: Chain<'_>,
) -> (Vec<MuscleSpec>, Vec<Issue<L>>) {
    let mut issues = Vec::new();
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = Vec::with_capacity(raw.len());
    // The first muscle's tendon and activation constants, with its index.
    let mut shared: Option<(usize, MuscleSpec)> = None;
    for (i0, m) in raw.into_iter().enumerate() {
        let index = i0 + 1;
        let at_tendon = m.tendon.as_ref().map_or(m.at.clone(), |t| t.at.clone());
        let at_activation = m.activation.as_ref().map_or(m.at.clone(), |t| t.at.clone());
        let at_tau_a = m
            .activation_time_constant
            .as_ref()
            .map_or(m.at.clone(), |t| t.at.clone());
        let at_tau_d = m
            .deactivation_time_constant
            .as_ref()
            .map_or(m.at.clone(), |t| t.at.clone());
        let spec = validate_muscle(&mut issues, index, m, links, &mut seen);
        match &shared {
            None => shared = Some((index, spec.clone())),
            Some((first, s)) => {
                let mut differs = |at: L, key: &str, mine: String, theirs: String| {
                    // An invalid value (NaN) was reported already.
                    if mine != theirs && mine != "NaN" && theirs != "NaN" {
                        issues.push(Issue {
                            at,
                            field: format!("muscles[{index}].{key}"),
                            kind: IssueKind::MuscleSettingDiffers {
                                field: format!("muscles[{index}].{key}"),
                                value: mine,
                                first: *first,
                                first_value: theirs,
                            },
                        });
                    }
                };
                differs(
                    at_tendon,
                    "tendon",
                    spec.tendon.as_str().to_string(),
                    s.tendon.as_str().to_string(),
                );
                differs(
                    at_activation,
                    "activation",
                    spec.activation.as_str().to_string(),
                    s.activation.as_str().to_string(),
                );
                // Time constants only compare under the same law (their defaults differ).
                if spec.activation == s.activation {
                    differs(
                        at_tau_a,
                        "activation_time_constant",
                        spec.activation_time_constant.to_string(),
                        s.activation_time_constant.to_string(),
                    );
                    differs(
                        at_tau_d,
                        "deactivation_time_constant",
                        spec.deactivation_time_constant.to_string(),
                        s.deactivation_time_constant.to_string(),
                    );
                }
            }
        }
        out.push(spec);
    }
    (out, issues)
}

/// Which values a muscle number may take.
#[derive(Clone, Copy)]
enum Range {
    Positive,
    NonNegative,
    Any,
    /// `[0, π/2)`.
    Pennation,
}

fn number<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    v: &Located<f64, L>,
    field: &str,
    unit: &'static str,
    range: Range,
) -> Option<f64> {
    let x = v.value;
    let f = field.to_string();
    let kind = if !x.is_finite() {
        Some(IssueKind::NotFinite { field: f, value: x })
    } else {
        match range {
            Range::Positive if x <= 0.0 => Some(IssueKind::NotPositive {
                field: f,
                unit,
                value: x,
            }),
            Range::NonNegative if x < 0.0 => Some(IssueKind::Negative {
                field: f,
                unit,
                value: x,
            }),
            Range::Pennation if !(0.0..std::f64::consts::FRAC_PI_2).contains(&x) => {
                Some(IssueKind::OutOfRange {
                    field: f,
                    value: x,
                    range: "in [0, π/2) rad",
                })
            }
            _ => check_magnitude(field, unit, x).err(),
        }
    };
    match kind {
        None => Some(x),
        Some(kind) => {
            issues.push(Issue {
                at: v.at.clone(),
                field: field.to_string(),
                kind,
            });
            None
        }
    }
}

/// A required or optional number: the value, its default, or `None` after an issue.
#[allow(clippy::too_many_arguments)]
fn field<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    v: &Option<Located<f64, L>>,
    at: &L,
    field: &str,
    unit: &'static str,
    range: Range,
    default: Option<f64>,
) -> Option<f64> {
    match (v, default) {
        (Some(v), _) => number(issues, v, field, unit, range),
        (None, Some(d)) => Some(d),
        (None, None) => {
            issues.push(Issue {
                at: at.clone(),
                field: field.to_string(),
                kind: IssueKind::Missing {
                    field: field.to_string(),
                    without_shape: false,
                },
            });
            None
        }
    }
}

/// One value per joint, each checked.
fn per_joint<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    v: &Option<RawNumbers<L>>,
    at: &L,
    name: &str,
    unit: &'static str,
    joints: Option<usize>,
    default_zeros: bool,
) -> Option<Vec<f64>> {
    let Some(list) = v else {
        if default_zeros {
            return Some(vec![0.0; joints.unwrap_or(0)]);
        }
        issues.push(Issue {
            at: at.clone(),
            field: name.to_string(),
            kind: IssueKind::Missing {
                field: name.to_string(),
                without_shape: false,
            },
        });
        return None;
    };
    let mut ok = true;
    if let Some(joints) = joints
        && list.value.len() != joints
    {
        issues.push(Issue {
            at: list.at.clone(),
            field: name.to_string(),
            kind: IssueKind::PerJoint {
                field: name.to_string(),
                got: list.value.len(),
                joints,
            },
        });
        ok = false;
    }
    let mut out = Vec::with_capacity(list.value.len());
    for (j, x) in list.value.iter().enumerate() {
        match number(issues, x, &format!("{name}[{}]", j + 1), unit, Range::Any) {
            Some(x) => out.push(x),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

fn validate_muscle<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    index: usize,
    m: RawMuscle<L>,
    links: Chain<'_>,
    seen: &mut HashMap<String, usize>,
) -> MuscleSpec {
    let joints = links.joints();
    let p = format!("muscles[{index}]");
    let f = |k: &str| format!("{p}.{k}");
    let at = m.at.clone();
    let (name, name_at) = match m.name {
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
        None => (format!("muscle{index}"), at.clone()),
    };
    match seen.get(&name) {
        Some(first) => issues.push(Issue {
            at: name_at,
            field: f("name"),
            kind: IssueKind::DuplicateMuscleName {
                name: name.clone(),
                first: *first,
            },
        }),
        None => {
            seen.insert(name.clone(), index);
        }
    }
    let family = match &m.family {
        None => MuscleFamily::DeGroote2016,
        Some(v) => match v.value.as_str() {
            "degroote2016" => MuscleFamily::DeGroote2016,
            "thelen2003" => MuscleFamily::Thelen2003,
            other => {
                issues.push(Issue {
                    at: v.at.clone(),
                    field: f("family"),
                    kind: IssueKind::MuscleFamily {
                        field: f("family"),
                        got: other.to_string(),
                    },
                });
                MuscleFamily::DeGroote2016
            }
        },
    };
    let tendon = match &m.tendon {
        None => TendonKind::Rigid,
        Some(v) => match v.value.as_str() {
            "rigid" => TendonKind::Rigid,
            "elastic" => TendonKind::Elastic,
            other => {
                issues.push(Issue {
                    at: v.at.clone(),
                    field: f("tendon"),
                    kind: IssueKind::Tendon {
                        field: f("tendon"),
                        got: other.to_string(),
                    },
                });
                TendonKind::Rigid
            }
        },
    };
    let activation = match &m.activation {
        None => ActivationLaw::DeGroote2016,
        Some(v) => match v.value.as_str() {
            "degroote2016" => ActivationLaw::DeGroote2016,
            "thelen2003" => ActivationLaw::Thelen2003,
            other => {
                issues.push(Issue {
                    at: v.at.clone(),
                    field: f("activation"),
                    kind: IssueKind::ActivationLaw {
                        field: f("activation"),
                        got: other.to_string(),
                    },
                });
                ActivationLaw::DeGroote2016
            }
        },
    };
    use defaults::*;
    let mut num = |v: &Option<Located<f64, L>>, key: &str, unit, range, default| {
        field(issues, v, &at, &f(key), unit, range, default).unwrap_or(f64::NAN)
    };
    let max_isometric_force = num(
        &m.max_isometric_force,
        "max_isometric_force",
        "N",
        Range::Positive,
        None,
    );
    let optimal_fiber_length = num(
        &m.optimal_fiber_length,
        "optimal_fiber_length",
        "m",
        Range::Positive,
        None,
    );
    let tendon_slack_length = num(
        &m.tendon_slack_length,
        "tendon_slack_length",
        "m",
        Range::Positive,
        None,
    );
    let max_contraction_velocity = num(
        &m.max_contraction_velocity,
        "max_contraction_velocity",
        "optimal fibre lengths per second",
        Range::Positive,
        Some(MAX_CONTRACTION_VELOCITY),
    );
    let optimal_pennation_angle = num(
        &m.optimal_pennation_angle,
        "optimal_pennation_angle",
        "rad",
        Range::Pennation,
        Some(OPTIMAL_PENNATION_ANGLE),
    );
    let fiber_damping = num(
        &m.fiber_damping,
        "fiber_damping",
        "",
        Range::NonNegative,
        Some(FIBER_DAMPING),
    );
    let activation_time_constant = num(
        &m.activation_time_constant,
        "activation_time_constant",
        "s",
        Range::Positive,
        Some(ACTIVATION_TIME_CONSTANT),
    );
    let deactivation_time_constant = num(
        &m.deactivation_time_constant,
        "deactivation_time_constant",
        "s",
        Range::Positive,
        Some(activation.default_deactivation_time_constant()),
    );
    let nan = || vec![f64::NAN; joints.unwrap_or(0)];
    let path = match &m.path {
        None => {
            issues.push(Issue {
                at: at.clone(),
                field: f("path"),
                kind: IssueKind::Missing {
                    field: f("path"),
                    without_shape: false,
                },
            });
            MusclePathSpec::Constant {
                length: f64::NAN,
                moment_arms: nan(),
            }
        }
        Some(path) => {
            let pat = path.at.clone();
            match &path.value {
                RawMusclePath::Constant {
                    length,
                    moment_arms,
                } => {
                    let c = f("path.constant");
                    let length = field(
                        issues,
                        length,
                        &pat,
                        &format!("{c}.length"),
                        "m",
                        Range::Positive,
                        None,
                    )
                    .unwrap_or(f64::NAN);
                    let moment_arms = per_joint(
                        issues,
                        moment_arms,
                        &pat,
                        &format!("{c}.moment_arms"),
                        "m",
                        joints,
                        false,
                    )
                    .unwrap_or_else(nan);
                    MusclePathSpec::Constant {
                        length,
                        moment_arms,
                    }
                }
                RawMusclePath::Polynomial { a0, a1, a2, a3 } => {
                    let c = f("path.polynomial");
                    let a0 = field(issues, a0, &pat, &format!("{c}.a0"), "m", Range::Any, None)
                        .unwrap_or(f64::NAN);
                    let mut list = |v, key: &str, unit, zeros| {
                        per_joint(issues, v, &pat, &format!("{c}.{key}"), unit, joints, zeros)
                            .unwrap_or_else(nan)
                    };
                    let a1 = list(a1, "a1", "m", false);
                    let a2 = list(a2, "a2", "m", true);
                    let a3 = list(a3, "a3", "rad", true);
                    MusclePathSpec::Polynomial { a0, a1, a2, a3 }
                }
                RawMusclePath::Points(points) => {
                    let found = path_points(issues, &f("path.points"), &pat, points, links);
                    match links {
                        Chain::Planar(_) => MusclePathSpec::Points(
                            found
                                .into_iter()
                                .map(|(frame, at)| PathPoint {
                                    frame,
                                    at: [at[0], at[1]],
                                })
                                .collect(),
                        ),
                        Chain::Spatial(_) => MusclePathSpec::SpatialPoints(
                            found
                                .into_iter()
                                .map(|(frame, at)| SpatialPathPoint { frame, at })
                                .collect(),
                        ),
                    }
                }
            }
        }
    };
    MuscleSpec {
        name,
        family,
        tendon,
        max_isometric_force,
        optimal_fiber_length,
        tendon_slack_length,
        max_contraction_velocity,
        optimal_pennation_angle,
        fiber_damping,
        activation,
        activation_time_constant,
        deactivation_time_constant,
        path,
    }
}

/// The points of a geometric path: each in a known frame with two (planar) or three
/// (spatial) finite coordinates, at least two of them. A planar point's third coordinate is 0.
fn path_points<L: Clone>(
    issues: &mut Vec<Issue<L>>,
    field: &str,
    at: &L,
    points: &[RawPathPoint<L>],
    chain: Chain<'_>,
) -> Vec<(PointFrame, [f64; 3])> {
    let dims = match chain {
        Chain::Planar(_) => 2,
        Chain::Spatial(_) => 3,
    };
    if points.len() < 2 {
        issues.push(Issue {
            at: at.clone(),
            field: field.to_string(),
            kind: IssueKind::TooFewPathPoints {
                field: field.to_string(),
                got: points.len(),
            },
        });
    }
    let mut out = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let f = format!("{field}[{}]", i + 1);
        let frame = match &p.link {
            None => {
                issues.push(Issue {
                    at: p.at.clone(),
                    field: format!("{f}.link"),
                    kind: IssueKind::Missing {
                        field: format!("{f}.link"),
                        without_shape: false,
                    },
                });
                None
            }
            Some(name) => {
                let (links, base, known): (&[String], Option<&str>, bool) = match chain {
                    Chain::Planar(links) => (links, None, true),
                    Chain::Spatial(Some(s)) => (&s.links, Some(s.base.as_str()), true),
                    Chain::Spatial(None) => (&[], None, false),
                };
                match links.iter().position(|l| *l == name.value) {
                    Some(j) => Some(PointFrame::Link(j)),
                    None if name.value == "ground" || Some(name.value.as_str()) == base => {
                        Some(PointFrame::Ground)
                    }
                    // The skeleton was not read: its names are unknown, and its problems are
                    // reported.
                    None if !known => None,
                    None => {
                        let names: Vec<&str> = base
                            .into_iter()
                            .chain(links.iter().map(String::as_str))
                            .collect();
                        issues.push(Issue {
                            at: name.at.clone(),
                            field: format!("{f}.link"),
                            kind: IssueKind::UnknownPathLink {
                                field: format!("{f}.link"),
                                name: name.value.clone(),
                                links: names.join(", "),
                            },
                        });
                        None
                    }
                }
            }
        };
        let coordinates = match &p.coordinates {
            None => {
                issues.push(Issue {
                    at: p.at.clone(),
                    field: format!("{f}.at"),
                    kind: IssueKind::Missing {
                        field: format!("{f}.at"),
                        without_shape: false,
                    },
                });
                None
            }
            Some(list) => {
                let mut ok = list.value.len() == dims;
                if !ok {
                    let (field, got) = (format!("{f}.at"), list.value.len());
                    issues.push(Issue {
                        at: list.at.clone(),
                        field: field.clone(),
                        kind: if dims == 2 {
                            IssueKind::PointCoordinates { field, got }
                        } else {
                            IssueKind::SpatialPointCoordinates { field, got }
                        },
                    });
                }
                let mut xy = [0.0; 3];
                for (k, x) in list.value.iter().enumerate() {
                    match number(issues, x, &format!("{f}.at[{}]", k + 1), "m", Range::Any) {
                        Some(v) if k < dims => xy[k] = v,
                        Some(_) => {}
                        None => ok = false,
                    }
                }
                ok.then_some(xy)
            }
        };
        if let (Some(frame), Some(at)) = (frame, coordinates) {
            out.push((frame, at));
        }
    }
    // Two consecutive points at the same place of one frame make a segment of length zero at
    // every posture.
    if out.len() == points.len() {
        for (i, w) in out.windows(2).enumerate() {
            if w[0] == w[1] {
                issues.push(Issue {
                    at: points[i + 1].at.clone(),
                    field: format!("{field}[{}]", i + 2),
                    kind: IssueKind::CoincidentPathPoints {
                        field: format!("{field}[{}]", i + 2),
                        previous: i + 1,
                    },
                });
            }
        }
    }
    out
}
