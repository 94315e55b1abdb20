//! Spatial serial chains in URDF semantics.
//!
//! A [`SpatialModel`] is a chain of [`Joint`]s from a fixed base link
//! outwards. Joint `i` connects the previous link (the base for `i = 1`) to
//! its child link `joints[i].link`, and the pose of every link frame follows
//! URDF's rules:
//!
//! ```text
//! T_child = T_parent · Origin(xyz, rpy) · Motion(q)
//! Origin(xyz, rpy) = Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)   (rpy = [roll, pitch, yaw])
//! Motion(q) = Rot(axis, q)    revolute, continuous   (q in rad)
//!           = Trans(axis · q) prismatic             (q in m)
//!           = identity        fixed                 (no coordinate)
//! ```
//!
//! The `axis` is a unit vector in the joint frame (the parent frame moved by
//! `origin`), which is also the child link's frame when `q = 0`. A link's
//! centre of mass `com` and its inertia tensor about the centre of mass are
//! given in the link's own frame. The tip (tool) frame is the last link's
//! frame moved by [`SpatialModel::tip`]. Gravity is a vector in the base frame.
//!
//! # Exact rotations
//!
//! Fixed rotations by multiples of π/2 are common (URDFs write
//! `rpy="0 1.5707963267948966 0"`), and a symbolic engine wants their cosines
//! and sines to be exactly 0 and ±1. Every angle within
//! [`QUARTER_TURN_TOLERANCE`] of a multiple of π/2 is taken as that multiple
//! exactly: [`Origin::quarter_turns`] names the multiples, and
//! [`Origin::exact_rotation`] gives the rotation matrix as integers.
//! [`Origin::rotation`] and the numeric forward kinematics use the same exact
//! values, so a model and its symbolic equations agree.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::FieldError;
use crate::ident::check_identifier;
use crate::raw::IssueKind;
use crate::spatial_issue::{
    AssemblyProblem, AxisProblem, InertiaProblem, LimitProblem, NameOf, SpatialIssue,
};
use crate::{AngleConvention, Model};

/// Largest distance, in rad, of an angle from a multiple of π/2 for it to be
/// taken as that multiple exactly (cos and sin in {0, ±1}).
pub const QUARTER_TURN_TOLERANCE: f64 = 1e-6;

/// Tolerance of the inertia checks, relative to the trace of the tensor: an
/// eigenvalue may be as low as `−tol·trace` and a triangle inequality may fail
/// by `tol·trace` (printed tensors are rounded).
pub const INERTIA_TOLERANCE: f64 = 1e-6;

/// Gravity of a spatial model that gives none (and of every URDF), in m/s²:
/// 9.81 along −z of the base frame.
pub const DEFAULT_SPATIAL_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the axis by `q` rad, within optional position limits.
    Revolute,
    /// Rotation about the axis by `q` rad without position limits.
    Continuous,
    /// Translation along the axis by `q` m.
    Prismatic,
    /// No motion and no coordinate: the child link is rigidly attached.
    Fixed,
}

impl JointType {
    /// The spelling in model files and URDF: `"revolute"`, `"continuous"`,
    /// `"prismatic"` or `"fixed"`.
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
        }
    }

    /// Parses the spelling of [`JointType::as_str`].
    pub fn parse(s: &str) -> Option<JointType> {
        match s {
            "revolute" => Some(JointType::Revolute),
            "continuous" => Some(JointType::Continuous),
            "prismatic" => Some(JointType::Prismatic),
            "fixed" => Some(JointType::Fixed),
            _ => None,
        }
    }

    /// Whether the joint has a coordinate (every type but `Fixed`).
    pub fn is_movable(self) -> bool {
        self != JointType::Fixed
    }

    /// Whether the joint rotates (revolute or continuous).
    pub fn is_rotational(self) -> bool {
        matches!(self, JointType::Revolute | JointType::Continuous)
    }
}

/// A rigid transform written as URDF writes it: a translation `xyz` (m) and
/// fixed-axis rotations `rpy = [roll, pitch, yaw]` (rad) about x, then y,
/// then z, i.e. `T = Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Origin {
    /// Translation in m, in the parent frame.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw in rad.
    pub rpy: [f64; 3],
}

/// `k` when `angle` lies within [`QUARTER_TURN_TOLERANCE`] of `k·π/2`,
/// normalised to `k ∈ {0, 1, 2, 3}`.
pub fn quarter_turn(angle: f64) -> Option<u8> {
    if !angle.is_finite() {
        return None;
    }
    let k = (angle / std::f64::consts::FRAC_PI_2).round();
    if (angle - k * std::f64::consts::FRAC_PI_2).abs() <= QUARTER_TURN_TOLERANCE {
        // Exact for every |k| < 2⁵³; the result is in 0..4.
        Some(k.rem_euclid(4.0) as u8)
    } else {
        None
    }
}

/// `(cos a, sin a)`, exact (0, ±1) when `a` is a quarter turn.
pub fn cos_sin(angle: f64) -> (f64, f64) {
    match quarter_turn(angle) {
        Some(0) => (1.0, 0.0),
        Some(1) => (0.0, 1.0),
        Some(2) => (-1.0, 0.0),
        Some(3) => (0.0, -1.0),
        _ => (angle.cos(), angle.sin()),
    }
}

impl Origin {
    /// The identity transform.
    pub const IDENTITY: Origin = Origin {
        xyz: [0.0; 3],
        rpy: [0.0; 3],
    };

    /// A pure translation.
    pub fn translation(xyz: [f64; 3]) -> Origin {
        Origin { xyz, rpy: [0.0; 3] }
    }

    /// For each of roll, pitch and yaw, `Some(k)` when it is `k·π/2`
    /// (within [`QUARTER_TURN_TOLERANCE`], `k ∈ 0..4`), else `None`.
    pub fn quarter_turns(&self) -> [Option<u8>; 3] {
        self.rpy.map(quarter_turn)
    }

    /// Whether all three angles are multiples of π/2, so that the rotation
    /// is a signed permutation matrix with exact entries.
    pub fn is_exact_quarter_turn(&self) -> bool {
        self.quarter_turns().iter().all(Option::is_some)
    }

    /// Whether the rotation is the identity (all angles ≡ 0 mod 2π).
    pub fn is_unrotated(&self) -> bool {
        self.quarter_turns().iter().all(|k| *k == Some(0))
    }

    /// The rotation as an integer matrix (entries 0, ±1) when it is exact.
    pub fn exact_rotation(&self) -> Option<[[i8; 3]; 3]> {
        if !self.is_exact_quarter_turn() {
            return None;
        }
        let r = self.rotation();
        let mut out = [[0i8; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = r[(i, j)] as i8;
            }
        }
        Some(out)
    }

    /// The rotation matrix `Rz(yaw) · Ry(pitch) · Rx(roll)`; entries are
    /// exact where the angles are quarter turns (see [`cos_sin`]).
    pub fn rotation(&self) -> Matrix3<f64> {
        let (cr, sr) = cos_sin(self.rpy[0]);
        let (cp, sp) = cos_sin(self.rpy[1]);
        let (cy, sy) = cos_sin(self.rpy[2]);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
        rz * ry * rx
    }

    /// The transform as an isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            self.rotation(),
        ));
        Isometry3::from_parts(Translation3::from(Vector3::from(self.xyz)), rotation)
    }

    /// `self · other`: first `self`, then `other` in the moved frame. When
    /// both rotations are exact the result's angles are exact multiples of π/2
    /// and its translation is computed without rounding from the rotations.
    /// Composing with the identity returns the other transform unchanged.
    pub fn then(&self, other: &Origin) -> Origin {
        if *self == Origin::IDENTITY {
            return *other;
        }
        if *other == Origin::IDENTITY {
            return *self;
        }
        let ra = self.rotation();
        let r = ra * other.rotation();
        let p = Vector3::from(self.xyz) + ra * Vector3::from(other.xyz);
        Origin {
            xyz: p.into(),
            rpy: rpy_of(&r),
        }
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.xyz.iter().chain(&self.rpy).all(|v| v.is_finite())
    }
}

/// Roll, pitch, yaw of a rotation matrix `R = Rz(y)·Ry(p)·Rx(r)`, with
/// `p ∈ [−π/2, π/2]`. Roll is `atan2(R₂₁, R₂₂)` (0 at gimbal lock, where
/// only `r ∓ y` is defined); pitch and yaw are then read from the
/// well-conditioned entries of `R·Rx(−r) = Rz(y)·Ry(p)`, so the angles
/// rebuild `R` to round-off even next to gimbal lock. A signed permutation
/// matrix gives exact multiples of π/2.
pub fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    let roll = if r[(2, 1)].hypot(r[(2, 2)]) < 1e-12 {
        0.0
    } else {
        r[(2, 1)].atan2(r[(2, 2)])
    };
    let (c, s) = cos_sin(roll);
    let m = r * Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c);
    let pitch = (-m[(2, 0)]).atan2(m[(2, 2)]);
    let yaw = (-m[(0, 1)]).atan2(m[(1, 1)]);
    // −0 is written as 0.
    [roll, pitch, yaw].map(|a| if a == 0.0 { 0.0 } else { a })
}

/// A symmetric inertia tensor in kg·m².
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inertia {
    /// `I_xx`.
    pub ixx: f64,
    /// `I_yy`.
    pub iyy: f64,
    /// `I_zz`.
    pub izz: f64,
    /// `I_xy` (the tensor entry, i.e. −∫xy dm, as in URDF).
    pub ixy: f64,
    /// `I_xz`.
    pub ixz: f64,
    /// `I_yz`.
    pub iyz: f64,
}

impl Inertia {
    /// The zero tensor (a point mass, or a massless link).
    pub const ZERO: Inertia = Inertia {
        ixx: 0.0,
        iyy: 0.0,
        izz: 0.0,
        ixy: 0.0,
        ixz: 0.0,
        iyz: 0.0,
    };

    /// A diagonal tensor.
    pub fn diagonal(ixx: f64, iyy: f64, izz: f64) -> Inertia {
        Inertia {
            ixx,
            iyy,
            izz,
            ..Inertia::ZERO
        }
    }

    /// The tensor as a symmetric matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.ixx, self.ixy, self.ixz, self.ixy, self.iyy, self.iyz, self.ixz, self.iyz,
            self.izz,
        )
    }

    /// The tensor of a symmetric matrix (its upper triangle is read).
    pub fn from_matrix(m: &Matrix3<f64>) -> Inertia {
        Inertia {
            ixx: m[(0, 0)],
            iyy: m[(1, 1)],
            izz: m[(2, 2)],
            ixy: m[(0, 1)],
            ixz: m[(0, 2)],
            iyz: m[(1, 2)],
        }
    }

    /// The same body seen from a frame rotated by `r` (new = r · old):
    /// `I' = R · I · Rᵀ`. Exact when `r` is a signed permutation.
    pub fn rotated(&self, r: &Matrix3<f64>) -> Inertia {
        Inertia::from_matrix(&(r * self.matrix() * r.transpose()))
    }

    /// Steiner's term `m (|d|² E − d dᵀ)`: what moving the reference point of
    /// a point mass `m` by `d` from the centre of mass adds.
    pub fn steiner(mass: f64, d: [f64; 3]) -> Inertia {
        let d = Vector3::from(d);
        Inertia::from_matrix(&(mass * (d.norm_squared() * Matrix3::identity() - d * d.transpose())))
    }

    /// The sum of two tensors about the same point.
    pub fn plus(&self, other: &Inertia) -> Inertia {
        Inertia::from_matrix(&(self.matrix() + other.matrix()))
    }

    /// Principal moments in ascending order (eigenvalues of the tensor).
    pub fn principal_moments(&self) -> [f64; 3] {
        let mut e: [f64; 3] = self.matrix().symmetric_eigenvalues().into();
        e.sort_by(f64::total_cmp);
        e
    }

    /// The values as `[ixx, iyy, izz, ixy, ixz, iyz]`.
    pub fn values(&self) -> [f64; 6] {
        [self.ixx, self.iyy, self.izz, self.ixy, self.ixz, self.iyz]
    }

    /// Checks that the tensor can belong to a rigid body: finite, positive
    /// semi-definite, and its principal moments satisfy the triangle
    /// inequality `A + B ≥ C` (each within [`INERTIA_TOLERANCE`]·trace). The
    /// error completes "the inertia …".
    pub fn check(&self) -> Result<(), InertiaProblem> {
        if let Some(&v) = self.values().iter().find(|v| !v.is_finite()) {
            return Err(InertiaProblem::NotFinite(v));
        }
        let [a, b, c] = self.principal_moments();
        let trace = self.ixx + self.iyy + self.izz;
        let tol = INERTIA_TOLERANCE * trace.abs();
        if a < -tol {
            return Err(InertiaProblem::NotPositiveSemiDefinite([a, b, c]));
        }
        if a + b < c - tol {
            return Err(InertiaProblem::Triangle([a, b, c]));
        }
        Ok(())
    }
}

/// Position limits (m or rad), velocity limit (m/s or rad/s) and effort limit
/// (N or N·m) of a joint; each may be absent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// Lower position limit.
    pub lower: Option<f64>,
    /// Upper position limit, ≥ `lower`.
    pub upper: Option<f64>,
    /// Largest speed, ≥ 0.
    pub velocity: Option<f64>,
    /// Largest force or torque, ≥ 0.
    pub effort: Option<f64>,
}

impl Limits {
    /// Whether no limit is given.
    pub fn is_empty(&self) -> bool {
        *self == Limits::default()
    }
}

/// The rigid body carried by a joint.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialLink {
    /// Identifier-like name, unique within the model (base included).
    pub name: String,
    /// Mass in kg, ≥ 0; 0 for a massless link (a frame), whose `com` and
    /// `inertia` are then zero too.
    pub mass: f64,
    /// Centre of mass in m, in the link frame.
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, axes of the link frame, in
    /// kg·m².
    pub inertia: Inertia,
}

impl SpatialLink {
    /// A massless link (a frame).
    pub fn massless(name: impl Into<String>) -> SpatialLink {
        SpatialLink {
            name: name.into(),
            mass: 0.0,
            com: [0.0; 3],
            inertia: Inertia::ZERO,
        }
    }

    /// Whether the link carries neither mass nor inertia.
    pub fn is_massless(&self) -> bool {
        self.mass == 0.0 && self.inertia == Inertia::ZERO
    }
}

/// One joint and the link it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Identifier-like name, unique among the joints.
    pub name: String,
    /// How the joint moves.
    pub kind: JointType,
    /// The joint frame in the parent link's frame.
    pub origin: Origin,
    /// Unit axis of rotation or translation, in the joint frame; `[1, 0, 0]`
    /// (and unused) for fixed joints.
    pub axis: [f64; 3],
    /// Viscous damping in N·m·s/rad (revolute) or N·s/m (prismatic), ≥ 0:
    /// the joint force is `−damping · q̇`.
    pub damping: f64,
    /// Joint limits; continuous and fixed joints have no position limits.
    pub limits: Limits,
    /// The child link.
    pub link: SpatialLink,
}

/// A spatial serial chain: a fixed base link and the joints outwards from
/// it (see the [module documentation](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialModel {
    /// Identifier-like model name.
    pub name: String,
    /// Gravitational acceleration in the base frame, m/s².
    pub gravity: [f64; 3],
    /// Name of the fixed base link.
    pub base: String,
    /// The joints from the base outwards; at least one movable.
    pub joints: Vec<Joint>,
    /// The tip (tool) frame in the last link's frame.
    pub tip: Origin,
}

impl SpatialModel {
    /// Number of coordinates: one per movable joint.
    pub fn dof(&self) -> usize {
        self.joints.iter().filter(|j| j.kind.is_movable()).count()
    }

    /// Pose in the base frame of every joint's child link, in the order of
    /// [`SpatialModel::joints`], at coordinates `q` (one per movable joint, in
    /// order; rad for rotations, m for translations).
    ///
    /// # Panics
    ///
    /// When `q.len()` differs from [`SpatialModel::dof`].
    pub fn forward_kinematics(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(
            q.len(),
            self.dof(),
            "forward_kinematics: {} coordinates for {} movable joints",
            q.len(),
            self.dof()
        );
        let mut q = q.iter();
        let mut pose = Isometry3::identity();
        self.joints
            .iter()
            .map(|joint| {
                pose *= joint.origin.isometry();
                if joint.kind.is_movable() {
                    let qi = *q.next().expect("counted above");
                    let axis = Vector3::from(joint.axis);
                    pose *= match joint.kind {
                        JointType::Prismatic => Isometry3::from_parts(
                            Translation3::from(axis * qi),
                            UnitQuaternion::identity(),
                        ),
                        _ => Isometry3::from_parts(
                            Translation3::identity(),
                            UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), qi),
                        ),
                    };
                }
                pose
            })
            .collect()
    }

    /// Pose of the tip frame in the base frame at `q`.
    ///
    /// # Panics
    ///
    /// When `q.len()` differs from [`SpatialModel::dof`].
    pub fn tip_pose(&self, q: &[f64]) -> Isometry3<f64> {
        let last = self
            .forward_kinematics(q)
            .pop()
            .unwrap_or_else(Isometry3::identity);
        last * self.tip.isometry()
    }

    /// The same chain with every fixed joint merged into its parent link: the
    /// child's mass is added, the centre of mass becomes the mass-weighted
    /// mean `c = (m₁c₁ + m₂c₂)/(m₁+m₂)`, and the inertia about it is
    /// `Σ Rₖ Iₖ Rₖᵀ + mₖ(|dₖ|² E − dₖdₖᵀ)`, `dₖ = cₖ − c`, with the child's
    /// tensor rotated by the fixed joint's rotation. The next joint's origin
    /// (or the tip, after the last movable joint) is composed with the fixed
    /// transform. Bodies fixed to the base drop out (they never move). The
    /// merged link keeps the parent's name.
    pub fn merge_fixed(&self) -> SpatialModel {
        let mut joints: Vec<Joint> = Vec::new();
        // The fixed transform from the last kept link (or the base) to the
        // frame of the link being merged.
        let mut pending = Origin::IDENTITY;
        for joint in &self.joints {
            if joint.kind.is_movable() {
                let mut j = joint.clone();
                j.origin = pending.then(&joint.origin);
                pending = Origin::IDENTITY;
                joints.push(j);
                continue;
            }
            let to_child = pending.then(&joint.origin);
            if let Some(parent) = joints.last_mut() {
                parent.link = merge_links(&parent.link, &joint.link, &to_child);
            }
            pending = to_child;
        }
        let tip = pending.then(&self.tip);
        SpatialModel {
            name: self.name.clone(),
            gravity: self.gravity,
            base: self.base.clone(),
            joints,
            tip,
        }
    }

    /// Checks a model built in Rust code with the rules of the file loaders,
    /// returning every problem found (fields are named like
    /// `joints[2].link.mass`, 1-based).
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let mut errors = Vec::new();
        // Every problem has its kind; its message is the kind's `Display`.
        let mut push = |field: String, kind: IssueKind| {
            errors.push(FieldError {
                field,
                message: kind.to_string(),
                kind,
            })
        };
        let spatial = |issue: SpatialIssue| IssueKind::Spatial(issue);
        let name = |field: &str, name: &str| {
            check_identifier(name).err().map(|reason| {
                spatial(SpatialIssue::Name {
                    field: field.to_string(),
                    name: name.to_string(),
                    reason,
                })
            })
        };
        // A value that must be finite and non-negative.
        let non_negative = |field: &str, unit: &'static str, value: f64| {
            let field = field.to_string();
            if !value.is_finite() {
                Some(IssueKind::NotFinite { field, value })
            } else if value < 0.0 {
                Some(IssueKind::Negative { field, unit, value })
            } else {
                None
            }
        };
        if let Some(kind) = name("name", &self.name) {
            push("name".into(), kind);
        }
        if let Some(kind) = name("base", &self.base) {
            push("base".into(), kind);
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            let gravity = self.gravity;
            push(
                "gravity".into(),
                spatial(SpatialIssue::GravityNotFinite { gravity }),
            );
        }
        if !self.tip.is_finite() {
            let field = "tip".to_string();
            push(field.clone(), spatial(SpatialIssue::NotFinite { field }));
        }
        // The magnitude bounds of every front end (`check_magnitude`).
        let mut bounded = |field: String, unit: &'static str, values: &[f64]| {
            if let Some(kind) = values
                .iter()
                .filter(|v| v.is_finite())
                .find_map(|&v| crate::raw::check_magnitude(&field, unit, v).err())
            {
                push(field, kind);
            }
        };
        bounded("gravity".into(), "m/s²", &self.gravity);
        bounded("tip.xyz".into(), "m", &self.tip.xyz);
        bounded("tip.rpy".into(), "rad", &self.tip.rpy);
        for (i0, j) in self.joints.iter().enumerate() {
            let p = format!("joints[{}]", i0 + 1);
            bounded(format!("{p}.origin.xyz"), "m", &j.origin.xyz);
            bounded(format!("{p}.origin.rpy"), "rad", &j.origin.rpy);
            let l = &j.limits;
            for (what, v) in [
                ("lower", l.lower),
                ("upper", l.upper),
                ("velocity", l.velocity),
                ("effort", l.effort),
            ] {
                bounded(format!("{p}.limits.{what}"), "", v.as_slice());
            }
            bounded(format!("{p}.damping"), "", &[j.damping]);
            bounded(format!("{p}.link.mass"), "kg", &[j.link.mass]);
            bounded(format!("{p}.link.com"), "m", &j.link.com);
            bounded(
                format!("{p}.link.inertia"),
                "kg·m²",
                &j.link.inertia.values(),
            );
        }
        if self.dof() == 0 {
            push("joints".into(), spatial(SpatialIssue::NoMovableJoint));
        }
        let mut joint_names = std::collections::HashSet::new();
        let mut link_names = std::collections::HashSet::from([self.base.as_str()]);
        for (i0, j) in self.joints.iter().enumerate() {
            let p = format!("joints[{}]", i0 + 1);
            let joint_field = format!("{p}.name");
            if let Some(kind) = name(&joint_field, &j.name) {
                push(joint_field.clone(), kind);
            }
            if !joint_names.insert(j.name.as_str()) {
                let name = j.name.clone();
                let of = NameOf::Joint;
                push(
                    joint_field,
                    spatial(SpatialIssue::DuplicateName { of, name }),
                );
            }
            let link_field = format!("{p}.link.name");
            if let Some(kind) = name(&link_field, &j.link.name) {
                push(link_field.clone(), kind);
            }
            if !link_names.insert(j.link.name.as_str()) {
                let name = j.link.name.clone();
                let of = NameOf::Link;
                push(
                    link_field,
                    spatial(SpatialIssue::DuplicateName { of, name }),
                );
            }
            if !j.origin.is_finite() {
                let field = format!("{p}.origin");
                push(field.clone(), spatial(SpatialIssue::NotFinite { field }));
            }
            if j.kind.is_movable() {
                let problem = match check_axis(j.axis) {
                    Err(problem) => Some(problem),
                    Ok(()) if (norm(j.axis) - 1.0).abs() > 1e-12 => {
                        Some(AxisProblem::NotUnit(j.axis))
                    }
                    Ok(()) => None,
                };
                if let Some(problem) = problem {
                    let field = format!("{p}.axis");
                    push(
                        field.clone(),
                        spatial(SpatialIssue::Axis { field, problem }),
                    );
                }
            }
            let damping = format!("{p}.damping");
            if let Some(kind) = non_negative(&damping, "N·m·s/rad", j.damping) {
                push(damping, kind);
            }
            for (problem, limit) in check_limits(&j.limits, j.kind) {
                let field = format!("{p}.limits.{limit}");
                push(
                    field.clone(),
                    spatial(SpatialIssue::Limit { field, problem }),
                );
            }
            let l = &j.link;
            let mass = format!("{p}.link.mass");
            if let Some(kind) = non_negative(&mass, "kg", l.mass) {
                push(mass, kind);
            }
            if l.com.iter().any(|c| !c.is_finite()) {
                let field = format!("{p}.link.com");
                push(field.clone(), spatial(SpatialIssue::NotFinite { field }));
            }
            if l.mass == 0.0 && (!l.is_massless() || l.com != [0.0; 3]) {
                let field = format!("{p}.link");
                push(
                    field.clone(),
                    spatial(SpatialIssue::MasslessWithInertia { field }),
                );
            }
            if let Err(problem) = l.inertia.check() {
                let field = format!("{p}.link.inertia");
                push(
                    field.clone(),
                    spatial(SpatialIssue::Inertia { field, problem }),
                );
            }
        }
        if errors.is_empty() {
            for (i, problem) in assembly_problems(self) {
                errors.push(FieldError {
                    field: format!("joints[{}]", i + 1),
                    message: problem.to_string(),
                    kind: spatial(SpatialIssue::Assembly(problem)),
                });
            }
        }
        if let Some(k) = first_idle_joint(self) {
            let kind = spatial(SpatialIssue::IdleJoint {
                joint: self.joints[k].name.clone(),
            });
            errors.push(FieldError {
                field: format!("joints[{}]", k + 1),
                message: kind.to_string(),
                kind,
            });
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    /// The planar arm `model` as the spatial chain it is: every axis along
    /// z, gravity `(0, −g, 0)`, link `i`'s frame at its proximal joint with
    /// the link along −y (so `q = 0` hangs straight down), the next joint at
    /// `(0, −lᵢ, 0)`, the centre of mass at `(0, −rᵢ, 0)`, the tip at the end of
    /// the last link, and the planar moment about the centre of mass as `izz`
    /// (with `ixx = Iᵢ`, `iyy = 0`, a thin body along y, which the planar
    /// motion never feels). Joint coordinates are the relative angles: for an
    /// absolute model, `qᵢ = θᵢ − θᵢ₋₁`. A spatial joint's damping acts on its
    /// relative rate, so the damping matches a planar model with
    /// `damping = "relative"` (the default for relative angles); the planar
    /// `damping = "absolute"` (link rates, the default for absolute angles) has no
    /// per-joint equivalent and is carried over as joint damping. Joints are named `joint1`, `joint2`, …, links keep
    /// their names, and the base is named `base` (or `base_link` when a link
    /// is called `base`).
    pub fn from_planar(model: &Model) -> SpatialModel {
        let base = if model.links.iter().any(|l| l.name == "base") {
            "base_link"
        } else {
            "base"
        };
        let mut previous_length = 0.0;
        let joints = model
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let origin = Origin::translation([0.0, -previous_length, 0.0]);
                previous_length = l.length;
                Joint {
                    name: format!("joint{}", i + 1),
                    kind: JointType::Continuous,
                    origin: if i == 0 { Origin::IDENTITY } else { origin },
                    axis: [0.0, 0.0, 1.0],
                    damping: l.damping,
                    limits: Limits::default(),
                    link: SpatialLink {
                        name: l.name.clone(),
                        mass: l.mass,
                        com: [0.0, -l.com, 0.0],
                        inertia: Inertia::diagonal(l.inertia, 0.0, l.inertia),
                    },
                }
            })
            .collect();
        SpatialModel {
            name: model.name.clone(),
            gravity: [0.0, -model.gravity, 0.0],
            base: base.to_string(),
            joints,
            tip: Origin::translation([0.0, -previous_length, 0.0]),
        }
    }

    /// The relative joint coordinates of [`SpatialModel::from_planar`] for the
    /// planar angles `theta` of `model` (differences for absolute angles).
    pub fn planar_coordinates(model: &Model, theta: &[f64]) -> Vec<f64> {
        match model.angles {
            AngleConvention::Relative => theta.to_vec(),
            AngleConvention::Absolute => theta
                .iter()
                .enumerate()
                .map(|(i, t)| if i == 0 { *t } else { t - theta[i - 1] })
                .collect(),
        }
    }
}

/// Problems that only show once the chain is put together, each with the
/// index (in `model.joints`) of the joint to blame: origins whose lengths add
/// up to more than an `f64` holds (so that a pose overflows), and a body that,
/// with the links fixed to it merged ([`SpatialModel::merge_fixed`]), has a
/// mass, centre of mass or inertia that is not finite or not a rigid body's.
pub fn assembly_problems(model: &SpatialModel) -> Vec<(usize, AssemblyProblem)> {
    let mut out = Vec::new();
    let mut reach = 0.0_f64;
    for (i, j) in model.joints.iter().enumerate() {
        reach += norm(j.origin.xyz);
        if !reach.is_finite() {
            out.push((
                i,
                AssemblyProblem::PoseOverflow {
                    joint: j.name.clone(),
                },
            ));
            return out;
        }
    }
    if !(reach + norm(model.tip.xyz)).is_finite() && !model.joints.is_empty() {
        out.push((model.joints.len() - 1, AssemblyProblem::TipOverflow));
        return out;
    }
    let merged = model.merge_fixed();
    let movable: Vec<usize> = (0..model.joints.len())
        .filter(|&i| model.joints[i].kind.is_movable())
        .collect();
    for (k, j) in merged.joints.iter().enumerate() {
        let l = &j.link;
        let finite = l.mass.is_finite()
            && l.com.iter().all(|c| c.is_finite())
            && l.inertia.values().iter().all(|v| v.is_finite());
        let link = l.name.clone();
        let why = if !finite {
            Some(AssemblyProblem::MergedNotFinite { link })
        } else if l.is_massless() {
            None
        } else {
            l.inertia
                .check()
                .err()
                .map(|problem| AssemblyProblem::MergedInertia { link, problem })
        };
        if let Some(why) = why {
            out.push((movable.get(k).copied().unwrap_or(0), why));
        }
    }
    out
}

/// Index of the first movable joint that moves nothing: every link from it
/// to the tip is massless, so its row of the mass matrix vanishes.
pub fn first_idle_joint(model: &SpatialModel) -> Option<usize> {
    let last_body = model.joints.iter().rposition(|j| !j.link.is_massless());
    model
        .joints
        .iter()
        .enumerate()
        .position(|(i, j)| j.kind.is_movable() && last_body.is_none_or(|b| i > b))
}

/// `parent` with `child` (whose frame is `to_child` in the parent's frame)
/// rigidly attached.
fn merge_links(parent: &SpatialLink, child: &SpatialLink, to_child: &Origin) -> SpatialLink {
    merge_body(
        parent,
        child,
        &to_child.rotation(),
        &Vector3::from(to_child.xyz),
    )
}

/// `parent` with `child` rigidly attached, the child's frame at rotation `r`
/// and position `p` in the parent's frame: masses add, the centre of mass is
/// the mass-weighted mean, and the inertia about it is the sum of the rotated
/// tensors `R I Rᵀ` and their Steiner terms.
pub(crate) fn merge_body(
    parent: &SpatialLink,
    child: &SpatialLink,
    r: &Matrix3<f64>,
    p: &Vector3<f64>,
) -> SpatialLink {
    let child_com: [f64; 3] = (p + r * Vector3::from(child.com)).into();
    let child_inertia = child.inertia.rotated(r);
    let mass = parent.mass + child.mass;
    if mass == 0.0 {
        // Two massless frames (a massless body can still carry a tensor only
        // in a hand-built model; add them about the parent's origin).
        return SpatialLink {
            name: parent.name.clone(),
            mass: 0.0,
            com: parent.com,
            inertia: parent.inertia.plus(&child_inertia),
        };
    }
    let com: [f64; 3] =
        ((parent.mass * Vector3::from(parent.com) + child.mass * Vector3::from(child_com)) / mass)
            .into();
    let d = |c: [f64; 3]| -> [f64; 3] { (Vector3::from(c) - Vector3::from(com)).into() };
    let inertia = parent
        .inertia
        .plus(&Inertia::steiner(parent.mass, d(parent.com)))
        .plus(&child_inertia)
        .plus(&Inertia::steiner(child.mass, d(child_com)));
    SpatialLink {
        name: parent.name.clone(),
        mass,
        com,
        inertia,
    }
}

/// Euclidean length, without overflow for large finite components.
pub(crate) fn norm(v: [f64; 3]) -> f64 {
    v[0].hypot(v[1]).hypot(v[2])
}

/// Checks that an axis is finite and nonzero (not that it is unit length).
/// The error completes "the axis …".
pub(crate) fn check_axis(v: [f64; 3]) -> Result<(), AxisProblem> {
    if v.iter().any(|c| !c.is_finite()) {
        return Err(AxisProblem::NotFinite(v));
    }
    let n = norm(v);
    if n < 1e-9 {
        return Err(AxisProblem::Zero(v));
    }
    if !n.is_finite() {
        return Err(AxisProblem::Overflow(v));
    }
    Ok(())
}

/// The unit vector along a checked axis: `v / |v|`, except that a vector whose length is 1 to
/// within rounding (|‖v‖ − 1| ≤ 1e-15) is kept as it is, so that an axis written out after
/// normalisation reads back bit for bit (normalising twice can move the last digit).
pub(crate) fn unit_axis(v: [f64; 3]) -> [f64; 3] {
    let n = norm(v);
    if (n - 1.0).abs() <= 1e-15 {
        v
    } else {
        [v[0] / n, v[1] / n, v[2] / n]
    }
}

/// Problems with a joint's limits: (message completing "the limit …", the
/// limit's name).
pub(crate) fn check_limits(l: &Limits, kind: JointType) -> Vec<(LimitProblem, &'static str)> {
    let mut out = Vec::new();
    for (v, name) in [(l.lower, "lower"), (l.upper, "upper")] {
        if let Some(v) = v {
            if !v.is_finite() {
                out.push((LimitProblem::NotFinite(v), name));
            } else if !matches!(kind, JointType::Revolute | JointType::Prismatic) {
                out.push((LimitProblem::NoPositionLimits(kind), name));
            }
        }
    }
    if let (Some(lo), Some(hi)) = (l.lower, l.upper)
        && lo.is_finite()
        && hi.is_finite()
        && lo > hi
    {
        out.push((
            LimitProblem::BelowLower {
                upper: hi,
                lower: lo,
            },
            "upper",
        ));
    }
    for (v, name, unit) in [
        (l.velocity, "velocity", "m/s or rad/s"),
        (l.effort, "effort", "N or N·m"),
    ] {
        match v {
            Some(v) if !v.is_finite() => out.push((LimitProblem::NotFinite(v), name)),
            Some(v) if v < 0.0 => out.push((LimitProblem::Negative { value: v, unit }, name)),
            _ => {}
        }
    }
    if kind == JointType::Fixed && (l.velocity.is_some() || l.effort.is_some()) {
        out.push((LimitProblem::Fixed, "velocity"));
    }
    out
}
