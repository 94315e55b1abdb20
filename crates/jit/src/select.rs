//! A spatial model's arm at its number of joints: the compiled equations (if compiled) and the
//! runtime's reference chain ([`SpatialChain`]) of the same model, handed to a
//! [`SpatialVisitor`] that is generic over the number of joints `N` (1 to [`MAX_JOINTS`]).

use core::fmt;

use armdyn_model::SpatialModel;
use armdyn_runtime::reference::spatial::{ModelChainError, SpatialChain};

use crate::{ArmError, CompiledArm, CompiledSpatial, MAX_JOINTS};

/// A spatial model's arm in both forms: compiled (when the code was given) and the numeric
/// reference chain.
#[derive(Clone, Copy, Debug)]
pub struct SpatialArms<'a, const N: usize> {
    /// The compiled equations, `None` when only the reference chain is wanted.
    pub compiled: Option<CompiledArm<'a, N>>,
    /// The runtime's reference chain of the same model ([`SpatialChain::from_model`]: fixed
    /// joints merged).
    pub chain: SpatialChain<f64, N>,
}

/// What is done with a spatial model's arms ([`with_spatial_arms`]).
pub trait SpatialVisitor<'a> {
    /// What the visit returns.
    type Output;
    /// Runs on the `N`-joint arms.
    fn visit<const N: usize>(self, arms: SpatialArms<'a, N>) -> Self::Output;
}

/// Why [`with_spatial_arms`] found no arm.
#[derive(Debug)]
#[non_exhaustive]
pub enum SelectError {
    /// The model has no movable joint or more than [`MAX_JOINTS`].
    Joints {
        /// The model's name.
        model: String,
        /// Its movable joints (fixed joints merged).
        joints: usize,
    },
    /// The reference chain refuses a value of the model.
    Chain(ModelChainError),
    /// The compiled code is not the model's (another number of joints).
    Code(ArmError),
}

impl SelectError {
    /// Whether this is an internal error (code or chain of another number of joints) rather
    /// than a model that cannot run.
    pub fn is_internal(&self) -> bool {
        matches!(
            self,
            SelectError::Code(_) | SelectError::Chain(ModelChainError::JointCount { .. })
        )
    }
}

impl fmt::Display for SelectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SelectError::Joints { model, joints } => write!(
                f,
                "spatial model `{model}` has {joints} movable joints; spatial chains of 1 to \
                 {MAX_JOINTS} joints are supported"
            ),
            SelectError::Chain(e) => write!(f, "{e}"),
            SelectError::Code(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SelectError {}

/// The number of movable joints of `model` (fixed joints merged) if [`with_spatial_arms`]
/// runs it, checked before anything is compiled.
///
/// # Errors
/// [`SelectError::Joints`] for no or more than [`MAX_JOINTS`] joints.
pub fn check_joints(model: &SpatialModel) -> Result<usize, SelectError> {
    let joints = model.dof();
    if (1..=MAX_JOINTS).contains(&joints) {
        Ok(joints)
    } else {
        Err(SelectError::Joints {
            model: model.name.clone(),
            joints,
        })
    }
}

fn arms<'a, const N: usize>(
    model: &SpatialModel,
    code: Option<&'a CompiledSpatial>,
) -> Result<SpatialArms<'a, N>, SelectError> {
    Ok(SpatialArms {
        compiled: code
            .map(|c| c.arm::<N>())
            .transpose()
            .map_err(SelectError::Code)?,
        chain: SpatialChain::from_model(model).map_err(SelectError::Chain)?,
    })
}

/// Hands the arms of `model` at its number of movable joints (1 to [`MAX_JOINTS`]) to
/// `visitor`: `code`'s compiled arm when given (compiled from `model`), and the reference
/// chain.
///
/// # Errors
/// [`SelectError::Joints`] for a chain of no or too many joints, [`SelectError::Chain`] when
/// the reference chain refuses a value, [`SelectError::Code`] when `code` is another model's.
pub fn with_spatial_arms<'a, V: SpatialVisitor<'a>>(
    model: &SpatialModel,
    code: Option<&'a CompiledSpatial>,
    visitor: V,
) -> Result<V::Output, SelectError> {
    Ok(match model.dof() {
        1 => visitor.visit(arms::<1>(model, code)?),
        2 => visitor.visit(arms::<2>(model, code)?),
        3 => visitor.visit(arms::<3>(model, code)?),
        4 => visitor.visit(arms::<4>(model, code)?),
        5 => visitor.visit(arms::<5>(model, code)?),
        6 => visitor.visit(arms::<6>(model, code)?),
        7 => visitor.visit(arms::<7>(model, code)?),
        joints => {
            return Err(SelectError::Joints {
                model: model.name.clone(),
                joints,
            });
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmOptions;
    use armdyn_model::Model;
    use armdyn_runtime::ArmDynamics;
    use armdyn_runtime::nalgebra::SVector;

    fn chain(links: usize) -> SpatialModel {
        let link = "[[links]]\nmass = 2.0\nlength = 1.5\ncom = 0.5\ninertia = 0.1\n\
                    damping = 0.3\n";
        SpatialModel::from_planar(&Model::from_toml_str(&link.repeat(links), "c.toml").unwrap())
    }

    /// τ of both arms at a state: (N, compiled, reference).
    struct Torques;

    impl<'a> SpatialVisitor<'a> for Torques {
        type Output = (usize, Vec<f64>, Vec<f64>);
        fn visit<const N: usize>(self, arms: SpatialArms<'a, N>) -> Self::Output {
            let q = SVector::<f64, N>::from_fn(|i, _| 0.3 + 0.2 * i as f64);
            let qd = SVector::<f64, N>::from_fn(|i, _| 0.5 - 0.4 * i as f64);
            let qdd = SVector::<f64, N>::from_fn(|i, _| -1.0 + 0.7 * i as f64);
            let compiled = arms
                .compiled
                .map(|a| a.inverse_dynamics(&q, &qd, &qdd).iter().copied().collect())
                .unwrap_or_default();
            let chain = arms.chain.inverse_dynamics(&q, &qd, &qdd);
            (N, compiled, chain.iter().copied().collect())
        }
    }

    #[test]
    fn both_arms_come_at_the_models_number_of_joints_and_agree() {
        let model = chain(2);
        let code = CompiledSpatial::new(&model, &ArmOptions::default()).unwrap();
        let (n, compiled, reference) = with_spatial_arms(&model, Some(&code), Torques).unwrap();
        assert_eq!(n, 2);
        // The two-link closed form (Spong): τ₁ = (I₁ + I₂ + m₁r₁² + m₂(l₁² + r₂² + 2l₁r₂c₂))q̈₁
        // + (I₂ + m₂(r₂² + l₁r₂c₂))q̈₂ − m₂l₁r₂s₂(2q̇₁q̇₂ + q̇₂²) + G₁ + b q̇₁, with q = 0 hanging
        // down: G₁ = g(m₁r₁ + m₂l₁) sin q₁ + g m₂ r₂ sin(q₁ + q₂).
        let (m, l, r, i, b, g) = (2.0, 1.5, 0.5, 0.1, 0.3, 9.81);
        let (q1, q2, qd1, qd2, qdd1, qdd2) = (0.3f64, 0.5f64, 0.5, 0.1, -1.0, -0.3);
        let c2 = q2.cos();
        let m11 = 2.0 * i + m * r * r + m * (l * l + r * r + 2.0 * l * r * c2);
        let m12 = i + m * (r * r + l * r * c2);
        let h = m * l * r * q2.sin();
        let g1 = g * (m * r + m * l) * q1.sin() + g * m * r * (q1 + q2).sin();
        let g2 = g * m * r * (q1 + q2).sin();
        let tau1 = m11 * qdd1 + m12 * qdd2 - h * (2.0 * qd1 * qd2 + qd2 * qd2) + g1 + b * qd1;
        let tau2 = m12 * qdd1 + (i + m * r * r) * qdd2 + h * qd1 * qd1 + g2 + b * qd2;
        for (k, want) in [tau1, tau2].into_iter().enumerate() {
            assert!(
                (reference[k] - want).abs() < 1e-9,
                "τ{k}: {} vs {want}",
                reference[k]
            );
            assert!(
                (compiled[k] - want).abs() < 1e-9,
                "τ{k}: {} vs {want}",
                compiled[k]
            );
        }
        // Without code, the reference chain alone.
        let (n, compiled, _) = with_spatial_arms(&model, None, Torques).unwrap();
        assert_eq!((n, compiled.len()), (2, 0));
    }

    #[test]
    fn too_many_joints_and_another_models_code_are_refused() {
        let long = chain(MAX_JOINTS + 1);
        let e = check_joints(&long).unwrap_err();
        assert!(matches!(e, SelectError::Joints { joints: 8, .. }), "{e}");
        assert!(!e.is_internal());
        let e = with_spatial_arms(&long, None, Torques).unwrap_err();
        assert!(e.to_string().contains("has 8 movable joints"), "{e}");
        assert_eq!(check_joints(&chain(3)).unwrap(), 3);
        // Code compiled for 2 joints handed with a 3-joint model.
        let code = CompiledSpatial::new(&chain(2), &ArmOptions::default()).unwrap();
        let e = with_spatial_arms(&chain(3), Some(&code), Torques).unwrap_err();
        assert!(e.is_internal(), "{e}");
    }
}
