//! Denavit–Hartenberg tables and their translation into URDF-style joints.
//!
//! Row `i` (1-based) of a table holds `a`, `alpha`, `d`, `theta` and marks
//! the joint variable `qᵢ`: for a revolute row the joint angle is
//! `θᵢ = qᵢ + theta` (`theta` is the offset), for a prismatic row the
//! displacement is `dᵢ = qᵢ + d`. Frame 0 is the base frame.
//!
//! * **Standard** (Denavit–Hartenberg 1955, Spong, Corke's `DHLink`):
//!   `ⁱ⁻¹Tᵢ = Rz(θᵢ) · Tz(dᵢ) · Tx(aᵢ) · Rx(αᵢ)`. Joint `i` moves about or
//!   along `z` of frame `i−1`; frame `i` sits at the distal end of link `i`.
//! * **Modified** (Craig, *Introduction to Robotics*): row `i` holds
//!   `a = aᵢ₋₁`, `alpha = αᵢ₋₁` as Craig's table lays them out, and
//!   `ⁱ⁻¹Tᵢ = Rx(αᵢ₋₁) · Tx(aᵢ₋₁) · Rz(θᵢ) · Tz(dᵢ)`. Joint `i` moves about or
//!   along `z` of frame `i`, which sits at the joint.
//!
//! Each row's link inertials (`mass`, `com`, inertia about the centre of
//! mass) are given in DH frame `i`, the frame attached to link `i`.
//!
//! # Translation into joints
//!
//! Write a row's transform as motion and constant part. Since rotations
//! and translations along the same `z` commute,
//! standard: `ⁱ⁻¹Tᵢ = M(qᵢ) · Cᵢ` with `Cᵢ = Rz(θ⁰ᵢ)·Tz(d⁰ᵢ)·Tx(aᵢ)·Rx(αᵢ)`;
//! modified: `ⁱ⁻¹Tᵢ = Cᵢ · M(qᵢ)` with `Cᵢ = Rx(αᵢ₋₁)·Tx(aᵢ₋₁)·Rz(θ⁰ᵢ)·Tz(d⁰ᵢ)`,
//! where `M(q)` is `Rz(q)` or `Tz(q)` and `θ⁰, d⁰` are the row's values
//! (offsets for the joint variable). URDF joints compose as
//! `Origin₁·M(q₁)·Origin₂·M(q₂)⋯`, so every axis is `z` and
//!
//! * standard: `Origin₁ = identity`, `Originᵢ = Cᵢ₋₁`, tip `= Cₙ`; the URDF
//!   link frame `i` is DH frame `i−1` moved by `M(qᵢ)`, i.e.
//!   `Fᵢ = Lᵢ · Cᵢ`, so the inertials move by `Cᵢ` into the link frame
//!   (`c_L = R c_F + p`, `I_L = R I_F Rᵀ`);
//! * modified: `Originᵢ = Cᵢ`, tip = identity; link frame `i` is DH frame `i`.
//!
//! A user tip (`tip = { xyz, rpy }` in the file) is composed after this.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::spatial::{
    Joint, JointType, Limits, Origin, SpatialLink, SpatialModel, cos_sin, rpy_of,
};

/// Which Denavit–Hartenberg convention a table uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// `Rz(θ)·Tz(d)·Tx(a)·Rx(α)`; written `"standard"`.
    Standard,
    /// Craig's `Rx(α)·Tx(a)·Rz(θ)·Tz(d)`; written `"modified"`.
    Modified,
}

impl DhConvention {
    /// The spelling in model files.
    pub fn as_str(self) -> &'static str {
        match self {
            DhConvention::Standard => "standard",
            DhConvention::Modified => "modified",
        }
    }
}

/// One row of a DH table and the link it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct DhRow {
    /// Joint name.
    pub name: String,
    /// `Revolute`, `Continuous` (both: `θ = q + theta`) or `Prismatic`
    /// (`d = q + d`).
    pub joint: JointType,
    /// Link length `a` in m (`aᵢ₋₁` for the modified convention).
    pub a: f64,
    /// Link twist `α` in rad (`αᵢ₋₁` for the modified convention).
    pub alpha: f64,
    /// Link offset `d` in m (offset of `q` for a prismatic row).
    pub d: f64,
    /// Joint angle `θ` in rad (offset of `q` for a revolute row).
    pub theta: f64,
    /// Viscous damping of the joint.
    pub damping: f64,
    /// Joint limits.
    pub limits: Limits,
    /// The link, its inertials in DH frame `i`.
    pub link: SpatialLink,
}

/// A DH table: convention and rows from the base outwards.
#[derive(Debug, Clone, PartialEq)]
pub struct DhTable {
    /// The convention of every row.
    pub convention: DhConvention,
    /// The rows.
    pub rows: Vec<DhRow>,
}

fn rot_x(a: f64) -> Matrix3<f64> {
    let (c, s) = cos_sin(a);
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn rot_z(a: f64) -> Matrix3<f64> {
    let (c, s) = cos_sin(a);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn isometry(r: Matrix3<f64>, p: Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

impl DhRow {
    /// `(θ, d)` of the row at joint coordinate `q`.
    fn theta_d(&self, q: f64) -> (f64, f64) {
        if self.joint == JointType::Prismatic {
            (self.theta, self.d + q)
        } else {
            (self.theta + q, self.d)
        }
    }

    /// The textbook transform `ⁱ⁻¹Tᵢ(q)` of the row in `convention`.
    pub fn transform(&self, convention: DhConvention, q: f64) -> Isometry3<f64> {
        let (theta, d) = self.theta_d(q);
        let (ct, st) = (theta.cos(), theta.sin());
        let (ca, sa) = (self.alpha.cos(), self.alpha.sin());
        let a = self.a;
        match convention {
            // Rz(θ)Tz(d)Tx(a)Rx(α)
            DhConvention::Standard => isometry(
                Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca),
                Vector3::new(a * ct, a * st, d),
            ),
            // Rx(α)Tx(a)Rz(θ)Tz(d)
            DhConvention::Modified => isometry(
                Matrix3::new(ct, -st, 0.0, st * ca, ct * ca, -sa, st * sa, ct * sa, ca),
                Vector3::new(a, -sa * d, ca * d),
            ),
        }
    }

    /// The constant part `Cᵢ` of the row (see the module documentation) as
    /// an [`Origin`], exact where the angles are quarter turns.
    pub fn constant_part(&self, convention: DhConvention) -> Origin {
        match convention {
            DhConvention::Standard => {
                let (c, s) = cos_sin(self.theta);
                Origin {
                    xyz: [self.a * c, self.a * s, self.d],
                    rpy: [self.alpha, 0.0, self.theta],
                }
            }
            DhConvention::Modified => {
                let (c, s) = cos_sin(self.alpha);
                Origin {
                    xyz: [self.a, -s * self.d, c * self.d],
                    rpy: rpy_of(&(rot_x(self.alpha) * rot_z(self.theta))),
                }
            }
        }
    }
}

impl DhTable {
    /// Poses of DH frames `1 … n` in the base frame by the textbook product
    /// `⁰Tᵢ = ⁰T₁ ⋯ ⁱ⁻¹Tᵢ`.
    ///
    /// # Panics
    ///
    /// When `q` does not have one entry per row.
    pub fn frames(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.rows.len(), "one coordinate per DH row");
        let mut pose = Isometry3::identity();
        self.rows
            .iter()
            .zip(q)
            .map(|(row, &qi)| {
                pose *= row.transform(self.convention, qi);
                pose
            })
            .collect()
    }

    /// The joints of the table (every axis `z`) and the tip origin in the last
    /// link's frame (DH frame `n`).
    pub fn to_joints(&self) -> (Vec<Joint>, Origin) {
        let n = self.rows.len();
        let constants: Vec<Origin> = self
            .rows
            .iter()
            .map(|r| r.constant_part(self.convention))
            .collect();
        let joints = self
            .rows
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let (origin, to_dh_frame) = match self.convention {
                    DhConvention::Standard => (
                        if i == 0 {
                            Origin::IDENTITY
                        } else {
                            constants[i - 1]
                        },
                        constants[i],
                    ),
                    DhConvention::Modified => (constants[i], Origin::IDENTITY),
                };
                let r = to_dh_frame.rotation();
                let link = if row.link.is_massless() {
                    row.link.clone()
                } else {
                    SpatialLink {
                        name: row.link.name.clone(),
                        mass: row.link.mass,
                        com: (Vector3::from(to_dh_frame.xyz) + r * Vector3::from(row.link.com))
                            .into(),
                        inertia: row.link.inertia.rotated(&r),
                    }
                };
                Joint {
                    name: row.name.clone(),
                    kind: row.joint,
                    origin,
                    axis: [0.0, 0.0, 1.0],
                    damping: row.damping,
                    limits: row.limits,
                    link,
                }
            })
            .collect();
        let tip = match self.convention {
            DhConvention::Standard if n > 0 => constants[n - 1],
            _ => Origin::IDENTITY,
        };
        (joints, tip)
    }

    /// The spatial model of the table with the given name, base name,
    /// gravity and user tip (in DH frame `n`).
    pub fn to_model(&self, name: &str, base: &str, gravity: [f64; 3], tip: Origin) -> SpatialModel {
        let (joints, dh_tip) = self.to_joints();
        SpatialModel {
            name: name.to_string(),
            gravity,
            base: base.to_string(),
            joints,
            tip: dh_tip.then(&tip),
        }
    }
}
