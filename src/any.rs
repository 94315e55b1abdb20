//! [`AnyArm`]: every model, planar or spatial, on the fastest arm it has, handed to a visitor
//! generic over the arm (feature `arms`).
//!
//! A planar model runs on the arm generated at build time for its structure
//! ([`arms::select`](crate::arms::select): one generated type per structure, filled with the
//! model's values); a spatial model on its equations compiled at run time ([`jit`](crate::jit))
//! with the runtime's reference chain beside them. The two are different types of different
//! sizes, so an arm is not returned but handed to an [`ArmVisitor`], whose methods are generic
//! over the arm type and its number of joints: the caller writes its computation once per kind
//! and every arm runs it monomorphized, with no dynamic dispatch in the equations.
//!
//! # Example
//!
//! The potential energy at rest of a shipped planar arm (generated code) and of a URDF chain
//! (compiled), by one visitor:
//!
//! ```
//! use armdyn::arms::select::GeneratedArm;
//! use armdyn::jit::select::SpatialArms;
//! use armdyn::prelude::*;
//! use armdyn::{ArmVisitor, Engine, LoadOptions, load_any};
//!
//! /// U at q = (0.5, 0.5, …) and the number of joints.
//! struct Energy;
//!
//! impl ArmVisitor<'_> for Energy {
//!     type Output = (f64, usize);
//!     fn planar<A, const N: usize>(self, arm: A) -> (f64, usize)
//!     where
//!         A: GeneratedArm<N>,
//!     {
//!         (arm.potential_energy(&SVector::repeat(0.5)), N)
//!     }
//!     fn spatial<const N: usize>(self, arms: SpatialArms<'_, N>) -> (f64, usize) {
//!         let arm = arms.compiled.expect("compiled by default");
//!         (arm.potential_energy(&SVector::repeat(0.5)), N)
//!     }
//! }
//!
//! // The lecture's two-link arm: U = g (m₁ r₁ (1 − cos q₁) + m₂ (l₁ (1 − cos q₁)
//! // + r₂ (1 − cos(q₁ + q₂)))), zero hanging straight down.
//! let two_link = load_any("two_link", &LoadOptions::default(), Engine::Compiled)?;
//! let (u, n) = two_link.visit(Energy)?;
//! let armdyn::model::AnyModel::Planar(m) = two_link.model() else { unreachable!() };
//! let (l1, l2) = (&m.links[0], &m.links[1]);
//! let want = m.gravity
//!     * (l1.mass * l1.com * (1.0 - 0.5f64.cos())
//!         + l2.mass * (l1.length * (1.0 - 0.5f64.cos()) + l2.com * (1.0 - 1.0f64.cos())));
//! assert_eq!(n, 2);
//! assert!((u - want).abs() < 1e-12 * want.abs(), "{u} vs {want}");
//!
//! let options = LoadOptions { tip: Some("ee_link".into()), ..LoadOptions::default() };
//! let ur5 = load_any("crates/model/tests/data/ur5.urdf", &options, Engine::Compiled)?;
//! let (u, n) = ur5.visit(Energy)?;
//! assert_eq!(n, 6);
//! // The runtime's hand-written chain of the same model agrees.
//! let armdyn::model::AnyModel::Spatial(model) = ur5.model() else { unreachable!() };
//! let chain = armdyn::runtime::reference::SpatialChain::<f64, 6>::from_model(model)?;
//! let want = chain.potential_energy(&SVector::repeat(0.5));
//! assert!((u - want).abs() < 1e-12 * want.abs().max(1.0), "{u} vs {want}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::marker::PhantomData;

use armdyn_generated::select::{self as planar, DerivativeArm, GeneratedArm, PlanarVisitor};
use armdyn_jit::select::{SpatialArms, SpatialVisitor};
use armdyn_jit::{ArmOptions, CompiledSpatial};
use armdyn_model::AnyModel;

use crate::load::{LoadError, LoadOptions, read};

/// Which implementation of a spatial chain's equations [`AnyArm`] hands over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    /// The chain's equations compiled to native code (each function on its first call).
    #[default]
    Compiled,
    /// The runtime's hand-written recursive Newton–Euler chain alone (nothing compiled): the
    /// reference the compiled code is tested against.
    Reference,
}

/// What is done with an [`AnyArm`]: one method per kind of arm, each generic over the arm and
/// its number of joints `N`.
pub trait ArmVisitor<'a> {
    /// What the visit returns.
    type Output;

    /// Runs on a planar model's generated arm with the model's values (`N` links). The arm
    /// can be rebuilt from a model of the same structure with other values
    /// ([`FromModel`](crate::arms::select::FromModel)).
    fn planar<A, const N: usize>(self, arm: A) -> Self::Output
    where
        A: GeneratedArm<N>;

    /// [`ArmVisitor::planar`] for a generated arm that also has the generated derivatives
    /// (`ArmDerivatives`: up to six links); by default it is `planar`.
    fn planar_with_derivatives<A, const N: usize>(self, arm: A) -> Self::Output
    where
        Self: Sized,
        A: DerivativeArm<N>,
    {
        self.planar(arm)
    }

    /// Runs on a spatial chain of `N` movable joints: its compiled arm (with
    /// [`Engine::Compiled`]) and its reference chain.
    fn spatial<const N: usize>(self, arms: SpatialArms<'a, N>) -> Self::Output;
}

/// A model ready to run: a planar model with the generated arm of its structure, or a spatial
/// chain with its compiled equations (unless [`Engine::Reference`] was asked for).
#[derive(Debug)]
pub struct AnyArm {
    model: AnyModel,
    code: Option<CompiledSpatial>,
}

impl AnyArm {
    /// Prepares `model` to run. A spatial chain's number of joints is checked first, then its
    /// equations are derived and their functions prepared for compilation on first use (the
    /// [`LoadOptions::eager`] ones now; the derivatives too with
    /// [`LoadOptions::derivatives`]). A planar model's structure is checked when it is
    /// visited.
    ///
    /// # Errors
    /// [`LoadError::Spatial`] for a chain of no or more than
    /// [`MAX_JOINTS`](crate::jit::MAX_JOINTS) joints, [`LoadError::Compile`] for one the
    /// derivation or the compiler's limits refuse.
    pub fn new(model: AnyModel, options: &LoadOptions, engine: Engine) -> Result<Self, LoadError> {
        let code = match &model {
            AnyModel::Planar(_) => None,
            AnyModel::Spatial(m) => {
                armdyn_jit::select::check_joints(m)?;
                match engine {
                    Engine::Reference => None,
                    Engine::Compiled => Some(CompiledSpatial::new(
                        m,
                        &ArmOptions {
                            derivatives: options.derivatives,
                            compile: options.compile,
                            eager: options.eager,
                        },
                    )?),
                }
            }
        };
        Ok(AnyArm { model, code })
    }

    /// The model.
    pub fn model(&self) -> &AnyModel {
        &self.model
    }

    /// A spatial chain's compiled equations (`None` for a planar model or
    /// [`Engine::Reference`]).
    pub fn compiled(&self) -> Option<&CompiledSpatial> {
        self.code.as_ref()
    }

    /// Hands the arm to `visitor`: [`ArmVisitor::planar_with_derivatives`] or
    /// [`ArmVisitor::planar`] with the generated arm of a planar model's structure,
    /// [`ArmVisitor::spatial`] with a spatial chain's arms, at the model's number of joints.
    ///
    /// # Errors
    /// [`LoadError::Planar`] for a planar structure no generated arm has (absolute angles with
    /// other than 2 links, more than [`MAX_LINKS`](crate::arms::select::MAX_LINKS) links,
    /// damping on other rates); [`LoadError::Spatial`] when the reference chain refuses a
    /// value of the model.
    pub fn visit<'a, V: ArmVisitor<'a>>(&'a self, visitor: V) -> Result<V::Output, LoadError> {
        match &self.model {
            AnyModel::Planar(m) => Ok(planar::with_planar_arm(m, Visit(visitor, PhantomData))?),
            AnyModel::Spatial(m) => Ok(armdyn_jit::select::with_spatial_arms(
                m,
                self.code.as_ref(),
                Visit(visitor, PhantomData),
            )?),
        }
    }
}

/// An [`ArmVisitor`] as the libraries' planar and spatial visitors.
struct Visit<'a, V>(V, PhantomData<&'a ()>);

impl<'a, V: ArmVisitor<'a>> PlanarVisitor for Visit<'a, V> {
    type Output = V::Output;

    fn visit<A, const N: usize>(self, arm: A) -> Self::Output
    where
        A: GeneratedArm<N>,
    {
        self.0.planar::<A, N>(arm)
    }

    fn visit_with_derivatives<A, const N: usize>(self, arm: A) -> Self::Output
    where
        A: DerivativeArm<N>,
    {
        self.0.planar_with_derivatives::<A, N>(arm)
    }
}

impl<'a, V: ArmVisitor<'a>> SpatialVisitor<'a> for Visit<'a, V> {
    type Output = V::Output;

    fn visit<const N: usize>(self, arms: SpatialArms<'a, N>) -> Self::Output {
        self.0.spatial(arms)
    }
}

/// [`read`] then [`AnyArm::new`]: the model `name_or_path` names, ready to run.
///
/// # Errors
/// Those of [`read`] and [`AnyArm::new`].
pub fn load_any(
    name_or_path: &str,
    options: &LoadOptions,
    engine: Engine,
) -> Result<AnyArm, LoadError> {
    AnyArm::new(read(name_or_path, options)?.model, options, engine)
}
