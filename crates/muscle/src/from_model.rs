//! Muscles from a model file: the validated `[[muscles]]` of an
//! [`armdyn_model::MuscleModel`] as this crate's musculotendons, paths and activation law.
//!
//! The model crate keeps muscles as plain data ([`MuscleSpec`]); this is where they become
//! [`MusculotendonDeGroote2016`]s on [`Path`]s with one [`Activation`] and one [`Tendon`] for
//! the whole arm (the model's validation has checked that its muscles share them).

use thiserror::Error;

use armdyn_model::{
    ActivationLaw, Model, MuscleFamily, MusclePathSpec, MuscleSpec, SpatialModel, TendonKind,
};

use crate::activation::{DeGroote2016Activation, Thelen2003Activation};
use crate::arm::{Activation, Muscle, MuscleDrivenArm, Tendon};
use crate::geometric::GeometricPath;
use crate::musculotendon::{MusculotendonDeGroote2016, MusculotendonParams};
use crate::paths::{ConstantMomentArms, Path, PolynomialPath};
use crate::spatial_path::SpatialGeometricPath;
use crate::thelen::{Musculotendon, MusculotendonThelen2003};

/// The muscles of a model for an arm of `N` joints and `K` muscles.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelMuscles<const N: usize, const K: usize> {
    /// The musculotendons on their paths, in the file's order.
    pub muscles: [Muscle<Path<N>>; K],
    /// The activation law they share.
    pub activation: Activation,
    /// The tendon kind they share.
    pub tendon: Tendon,
}

impl<const N: usize, const K: usize> ModelMuscles<N, K> {
    /// The muscle-driven arm of these muscles on `skeleton`.
    pub fn on<A>(self, skeleton: A) -> MuscleDrivenArm<A, Path<N>, N, K> {
        MuscleDrivenArm {
            skeleton,
            muscles: self.muscles,
            activation: self.activation,
        }
    }
}

/// Why a model's muscles do not fit the arm asked for.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum FromModelError {
    /// Not `K` muscles.
    #[error("the model has {got} muscles, not {want}")]
    MuscleCount {
        /// How many the model has.
        got: usize,
        /// `K`.
        want: usize,
    },
    /// A path without one value per joint, or muscles that do not share the tendon or the
    /// activation (what the model's validation refuses; here for specs built in code).
    #[error("muscle {name}: {message}")]
    Muscle {
        /// The muscle.
        name: String,
        /// What is wrong.
        message: String,
    },
}

fn array<const N: usize>(name: &str, what: &str, v: &[f64]) -> Result<[f64; N], FromModelError> {
    v.try_into().map_err(|_| FromModelError::Muscle {
        name: name.to_string(),
        message: format!("{what} has {} values, not one per joint ({N})", v.len()),
    })
}

/// One muscle's path on `skeleton` (whose link lengths and angle convention a geometric path
/// needs).
///
/// # Errors
///
/// A path without one value per joint, or a geometric path that does not fit the skeleton.
pub fn path<const N: usize>(
    skeleton: &Model,
    spec: &MuscleSpec,
) -> Result<Path<N>, FromModelError> {
    path_on(Skeleton::Planar(skeleton), spec)
}

/// One muscle's path on a spatial chain (constant and polynomial paths have one value per
/// movable joint, geometric ones points in its links).
///
/// # Errors
///
/// A path without one value per joint, or a geometric path that does not fit the chain.
pub fn spatial_path<const N: usize>(
    skeleton: &SpatialModel,
    spec: &MuscleSpec,
) -> Result<Path<N>, FromModelError> {
    path_on(Skeleton::Spatial(skeleton), spec)
}

/// The skeleton muscles are put on.
#[derive(Clone, Copy)]
enum Skeleton<'a> {
    Planar(&'a Model),
    Spatial(&'a SpatialModel),
}

fn path_on<const N: usize>(
    skeleton: Skeleton<'_>,
    spec: &MuscleSpec,
) -> Result<Path<N>, FromModelError> {
    let n = &spec.name;
    let geometric = |e: crate::GeometricPathError| FromModelError::Muscle {
        name: n.clone(),
        message: e.to_string(),
    };
    let wrong = |what: &str| FromModelError::Muscle {
        name: n.clone(),
        message: format!("its path has points of a {what}, not of this skeleton"),
    };
    Ok(match &spec.path {
        MusclePathSpec::Constant {
            length,
            moment_arms,
        } => Path::Constant(ConstantMomentArms {
            length_at_zero: *length,
            moment_arms: array(n, "moment_arms", moment_arms)?,
        }),
        MusclePathSpec::Polynomial { a0, a1, a2, a3 } => Path::Polynomial(PolynomialPath {
            a0: *a0,
            a1: array(n, "a1", a1)?,
            a2: array(n, "a2", a2)?,
            a3: array(n, "a3", a3)?,
        }),
        MusclePathSpec::Points(points) => match skeleton {
            Skeleton::Planar(m) => {
                Path::Geometric(GeometricPath::on_model(m, points.clone()).map_err(geometric)?)
            }
            Skeleton::Spatial(_) => return Err(wrong("planar arm (two coordinates)")),
        },
        MusclePathSpec::SpatialPoints(points) => match skeleton {
            Skeleton::Spatial(m) => {
                Path::Spatial(SpatialGeometricPath::on_model(m, points.clone()).map_err(geometric)?)
            }
            Skeleton::Planar(_) => return Err(wrong("spatial chain (three coordinates)")),
        },
    })
}

/// One muscle's force model, of its family (De Groote 2016 or Thelen 2003, whose model
/// ignores `fiber_damping`).
///
/// # Errors
///
/// A parameter out of its range (see [`MusculotendonParams::problems`]).
pub fn musculotendon(spec: &MuscleSpec) -> Result<Musculotendon, FromModelError> {
    let params = MusculotendonParams {
        max_isometric_force: spec.max_isometric_force,
        optimal_fiber_length: spec.optimal_fiber_length,
        tendon_slack_length: spec.tendon_slack_length,
        max_contraction_velocity: spec.max_contraction_velocity,
        optimal_pennation_angle: spec.optimal_pennation_angle,
        fiber_damping: spec.fiber_damping,
    };
    if let Some(p) = params.problems().first() {
        return Err(FromModelError::Muscle {
            name: spec.name.clone(),
            message: format!("{} must be {}, got {}", p.name, p.range, p.value),
        });
    }
    Ok(match spec.family {
        MuscleFamily::DeGroote2016 => MusculotendonDeGroote2016::new(params).into(),
        MuscleFamily::Thelen2003 => MusculotendonThelen2003::new(params).into(),
    })
}

/// The `K` muscles of `specs` on the `N` joints of `skeleton`, with their shared activation law (De Groote 2016
/// with smoothing `b = 10`, or Thelen 2003) and tendon kind.
///
/// # Errors
///
/// Not `K` muscles, a path without `N` values, a parameter out of range, or muscles that do
/// not share the tendon kind and activation time constants.
pub fn model_muscles<const N: usize, const K: usize>(
    skeleton: &Model,
    specs: &[MuscleSpec],
) -> Result<ModelMuscles<N, K>, FromModelError> {
    muscles_on(Skeleton::Planar(skeleton), specs)
}

/// [`model_muscles`] on the `N` movable joints of a spatial chain.
///
/// # Errors
///
/// As [`model_muscles`].
pub fn spatial_model_muscles<const N: usize, const K: usize>(
    skeleton: &SpatialModel,
    specs: &[MuscleSpec],
) -> Result<ModelMuscles<N, K>, FromModelError> {
    muscles_on(Skeleton::Spatial(skeleton), specs)
}

fn muscles_on<const N: usize, const K: usize>(
    skeleton: Skeleton<'_>,
    specs: &[MuscleSpec],
) -> Result<ModelMuscles<N, K>, FromModelError> {
    if specs.len() != K || K == 0 {
        return Err(FromModelError::MuscleCount {
            got: specs.len(),
            want: K,
        });
    }
    let first = &specs[0];
    for s in specs {
        if s.tendon != first.tendon
            || s.activation != first.activation
            || s.activation_time_constant != first.activation_time_constant
            || s.deactivation_time_constant != first.deactivation_time_constant
        {
            return Err(FromModelError::Muscle {
                name: s.name.clone(),
                message: format!(
                    "its tendon, activation law or time constants differ from {}'s; the \
                     muscles of one arm share them",
                    first.name
                ),
            });
        }
    }
    let mut built = Vec::with_capacity(K);
    for s in specs {
        built.push(Muscle {
            name: s.name.clone(),
            model: musculotendon(s)?,
            path: path_on::<N>(skeleton, s)?,
        });
    }
    let muscles: [Muscle<Path<N>>; K] =
        built.try_into().map_err(|_| FromModelError::MuscleCount {
            got: specs.len(),
            want: K,
        })?;
    let activation = match first.activation {
        ActivationLaw::DeGroote2016 => Activation::DeGroote2016(DeGroote2016Activation {
            tau_a: first.activation_time_constant,
            tau_d: first.deactivation_time_constant,
            ..DeGroote2016Activation::default()
        }),
        ActivationLaw::Thelen2003 => Activation::Thelen2003(Thelen2003Activation {
            tau_act: first.activation_time_constant,
            tau_deact: first.deactivation_time_constant,
        }),
    };
    let tendon = match first.tendon {
        TendonKind::Rigid => Tendon::Rigid,
        TendonKind::Elastic => Tendon::Elastic,
    };
    Ok(ModelMuscles {
        muscles,
        activation,
        tendon,
    })
}
