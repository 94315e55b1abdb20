//! The chain of a spatial model description (`armdyn-model`'s [`SpatialModel`]).

use core::fmt;

use armdyn_model::{JointType, Origin, SpatialModel};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};

use super::{ChainError, ChainPart, JointKind, SpatialChain, SpatialJoint, SpatialLink};

/// The frame `x ↦ R x + p` of a model origin: `R` its roll–pitch–yaw rotation, `p` its `xyz`.
pub fn isometry(origin: &Origin) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::from(Vector3::from(origin.xyz)),
        Rotation3::from_matrix_unchecked(origin.rotation()),
    )
}

/// Why a spatial model does not give an `N`-joint [`SpatialChain`].
#[derive(Debug, Clone, PartialEq)]
pub enum ModelChainError {
    /// The model has `found` movable joints once its fixed joints are merged, not `expected`.
    JointCount {
        /// The model's name.
        model: String,
        /// Its movable joints.
        found: usize,
        /// The chain's `N`.
        expected: usize,
    },
    /// The chain's checks ([`SpatialChain::new`]) refuse a value of the model.
    Chain {
        /// The model's name.
        model: String,
        /// The movable joint that `error.part` refers to (a joint or its child link).
        joint: Option<String>,
        /// What the checks found.
        error: ChainError,
    },
}

impl fmt::Display for ModelChainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelChainError::JointCount {
                model,
                found,
                expected,
            } => write!(
                f,
                "model `{model}` has {found} movable joints, not {expected}"
            ),
            ModelChainError::Chain {
                model,
                joint,
                error,
            } => match (joint, error.part) {
                (Some(name), ChainPart::Joint(i) | ChainPart::Link(i)) => {
                    let what = match error.part {
                        ChainPart::Joint(_) => "joint",
                        _ => "link",
                    };
                    write!(
                        f,
                        "model `{model}`: joint `{name}` ({what} {}) {}",
                        i + 1,
                        error.problem
                    )
                }
                _ => write!(f, "model `{model}`: {error}"),
            },
        }
    }
}

impl std::error::Error for ModelChainError {}

impl<const N: usize> SpatialChain<f64, N> {
    /// The chain of `model`: its fixed joints merged into their parents
    /// ([`SpatialModel::merge_fixed`]), then for movable joint `i` its origin (as
    /// [`isometry`]), axis, damping and kind, and its child link's mass, centre of mass and
    /// inertia tensor about the centre of mass; the model's gravity and tip frame.
    ///
    /// # Errors
    ///
    /// [`ModelChainError::JointCount`] unless the merged model has `N` movable joints, and
    /// [`ModelChainError::Chain`] when [`SpatialChain::new`] refuses a value.
    pub fn from_model(model: &SpatialModel) -> Result<Self, ModelChainError> {
        let m = model.merge_fixed();
        if m.joints.len() != N {
            return Err(ModelChainError::JointCount {
                model: model.name.clone(),
                found: m.joints.len(),
                expected: N,
            });
        }
        let joints = core::array::from_fn(|i| {
            let j = &m.joints[i];
            SpatialJoint {
                kind: match j.kind {
                    JointType::Prismatic => JointKind::Prismatic,
                    _ => JointKind::Revolute,
                },
                origin: isometry(&j.origin),
                axis: Vector3::from(j.axis),
                damping: j.damping,
            }
        });
        let links = core::array::from_fn(|i| {
            let l = &m.joints[i].link;
            SpatialLink {
                mass: l.mass,
                com: Vector3::from(l.com),
                inertia: l.inertia.matrix(),
            }
        });
        SpatialChain::new(joints, links, Vector3::from(m.gravity), isometry(&m.tip)).map_err(
            |error| ModelChainError::Chain {
                model: model.name.clone(),
                joint: match error.part {
                    ChainPart::Joint(i) | ChainPart::Link(i) => Some(m.joints[i].name.clone()),
                    _ => None,
                },
                error,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A revolute joint about z at the base, a fixed flange, a prismatic joint along x.
    const MODEL: &str = r#"
name = "slide"
gravity = [0.0, 0.0, -9.81]
base = "base"
tip = { xyz = [0.0, 0.0, 0.1] }

[[joints]]
name = "turn"
type = "revolute"
origin = { xyz = [0.0, 0.0, 0.5] }
axis = [0.0, 0.0, 1.0]
damping = 0.2
link = { mass = 2.0, com = [0.1, 0.0, 0.0], inertia = { ixx = 0.01, iyy = 0.02, izz = 0.02 } }

[[joints]]
name = "flange"
type = "fixed"
origin = { xyz = [0.3, 0.0, 0.0] }
link = { mass = 0.5, inertia = { ixx = 0.001, iyy = 0.001, izz = 0.001 } }

[[joints]]
name = "slider"
type = "prismatic"
origin = { xyz = [0.0, 0.0, 0.0] }
axis = [1.0, 0.0, 0.0]
limits = { lower = 0.0, upper = 0.2 }
link = { mass = 1.0, inertia = { ixx = 0.001, iyy = 0.001, izz = 0.001 } }
"#;

    fn model() -> SpatialModel {
        SpatialModel::from_toml_str(MODEL, "slide.toml").unwrap()
    }

    #[test]
    fn the_chain_holds_the_merged_model() {
        let chain = SpatialChain::<f64, 2>::from_model(&model()).unwrap();
        let [turn, slider] = chain.joints();
        assert_eq!(turn.kind, JointKind::Revolute);
        assert_eq!(slider.kind, JointKind::Prismatic);
        assert_eq!(turn.origin.translation.vector, Vector3::new(0.0, 0.0, 0.5));
        assert_eq!(turn.damping, 0.2);
        // The fixed flange moves the slider's frame 0.3 m along x and adds its 0.5 kg to the
        // first link: mass 2.5, COM (2·0.1 + 0.5·0.3)/2.5 = 0.14 along x.
        assert_eq!(
            slider.origin.translation.vector,
            Vector3::new(0.3, 0.0, 0.0)
        );
        assert_eq!(slider.axis, Vector3::new(1.0, 0.0, 0.0));
        let first = chain.links()[0];
        assert!((first.mass - 2.5).abs() < 1e-15);
        assert!((first.com - Vector3::new(0.14, 0.0, 0.0)).norm() < 1e-15);
        assert_eq!(chain.gravity_vector(), Vector3::new(0.0, 0.0, -9.81));
        assert_eq!(chain.tip().translation.vector, Vector3::new(0.0, 0.0, 0.1));
    }

    #[test]
    fn a_wrong_joint_count_and_a_refused_value_name_the_model_and_the_joint() {
        let e = SpatialChain::<f64, 3>::from_model(&model()).unwrap_err();
        assert_eq!(e.to_string(), "model `slide` has 2 movable joints, not 3");
        let mut bad = model();
        bad.joints[2].link.mass = -1.0;
        let e = SpatialChain::<f64, 2>::from_model(&bad).unwrap_err();
        assert_eq!(
            e.to_string(),
            "model `slide`: joint `slider` (link 2) `mass` is negative"
        );
        let mut bad = model();
        bad.gravity[0] = f64::NAN;
        let e = SpatialChain::<f64, 2>::from_model(&bad).unwrap_err();
        assert_eq!(
            e.to_string(),
            "model `slide`: gravity `gravity` is not finite"
        );
    }
}
