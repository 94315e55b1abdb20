//! Muscle-driven arms: the `[[muscles]]` of a model file on its skeleton, for
//! `armdyn simulate MODEL --excitation E`, `armdyn muscles MODEL` and
//! `armdyn inverse --muscles`. A planar model runs on the generated skeleton of its structure;
//! a spatial chain on its equations compiled when the command starts (`armdyn::AnyArm`, with
//! the compiled `∂τ/∂q`, `∂τ/∂q̇` for radau5's Jacobian), or with `--engine reference` on the
//! runtime's reference chain (`SpatialChain`, recursive Newton–Euler, derivatives by dual
//! numbers), both behind one type ([`SpatialSkeleton`]).
//!
//! The muscle crate's arm is generic over the number of joints `N` and muscles `K` (and the
//! stacked state's size `M`, which stable Rust cannot compute from them), so a model's sizes
//! pick one of the instantiations listed in [`with_muscle_arm`], and every pair of sizes is one
//! more copy of the commands' code in the binary and its build time. Planar relative chains of
//! 1 to 3 links and spatial chains of 1 to 4 movable joints run 1 to 8 muscles at their own
//! count; the larger skeletons (planar up to [`MAX_JOINTS`] links, spatial up to
//! [`MAX_SPATIAL_JOINTS`] joints) and 9 to [`MAX_MUSCLES`] muscles run with the muscles padded
//! to 4, 8 or 16 ([`padded_specs`]: padding muscles exert no torque and keep constant states,
//! and no output shows them), three copies per skeleton size instead of sixteen.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use armdyn::jit::{CompiledArm, CompiledSpatial};
use armdyn_generated::chains::{Chain3, Chain4, Chain5, Chain6};
use armdyn_generated::{OneLinkArm, TwoLinkArm};
use armdyn_model::{
    AngleConvention, AnyModel, Model, MuscleModel, MuscleSpec, SpatialModel, SpatialMuscleModel,
};
use armdyn_muscle::simulate::{
    ConstantExcitation, ExcitationInput, ExcitationTable, Integrator, MuscleRunOptions,
    MuscleSample, simulate_muscles,
};
use armdyn_muscle::{
    MuscleDrivenArm, Path as MusclePath, Tendon, model_muscles, spatial_model_muscles,
};
use armdyn_runtime::dual::DualDerivatives;
use armdyn_runtime::nalgebra::SVector;
use armdyn_runtime::reference::spatial::{ModelChainError, SpatialChain};
use armdyn_runtime::{ArmDerivatives, HandKinematics};
use armdyn_sim::{Method, Sample, header_in};

use crate::arms::ArmInfo;
use crate::compiled::Engine;
use crate::failure::Failure;
use crate::output;
use crate::shipped;
use crate::simulate::{SimulateArgs, joint_vector};
use crate::units::{self, Measure};
use armdyn_generated::select::FromModel;

/// Most links of a planar muscle-driven arm: the generated planar arms that have their
/// derivatives (`ArmDerivatives`, for radau5's Jacobian), `Chain6` the largest.
pub const MAX_JOINTS: usize = 6;
/// Most movable joints of a spatial muscle-driven chain: those of a compiled arm.
pub const MAX_SPATIAL_JOINTS: usize = armdyn::jit::MAX_JOINTS;
/// Most muscles of such an arm.
pub const MAX_MUSCLES: usize = 16;
/// Planar arms of up to this many links and spatial chains of up to
/// [`EXACT_SPATIAL_JOINTS`] joints run 1 to 8 muscles at their own count (no padding).
const EXACT_JOINTS: usize = 3;
/// See [`EXACT_JOINTS`].
const EXACT_SPATIAL_JOINTS: usize = 4;

/// The excitation, and so the constant activation, of a padding muscle: a full activation
/// that stays put (`ȧ = 0` at `a = e`), and that an elastic tendon's explicit fibre
/// formulation, which divides by the activation, accepts.
const PADDING_EXCITATION: f64 = 1.0;

/// `specs` padded to `capacity` muscles for a skeleton of `dof` joints. A padding muscle is a
/// copy of the last one (so it shares its tendon and activation law) on a constant path with
/// no moment arms, as long as its tendon at slack plus its fibre at optimal length: it
/// exerts no joint torque (`τ = Σ rᵢ Fᵢ` with `rᵢ = 0`), and at the constant excitation
/// [`PADDING_EXCITATION`] its activation and (elastic) fibre length are constant, so it does
/// not change the model's motion. Its states are zero-error components for the integrators'
/// step control, whose RMS norms count them: a padded run takes slightly different steps from
/// an unpadded one, at the same tolerances.
fn padded_specs(specs: &[MuscleSpec], capacity: usize, dof: usize) -> Vec<MuscleSpec> {
    let mut out = specs.to_vec();
    let Some(last) = specs.last() else {
        return out;
    };
    for i in specs.len()..capacity {
        let mut pad = last.clone();
        pad.name = format!("padding{}", i + 1);
        pad.path = armdyn_model::MusclePathSpec::Constant {
            length: last.tendon_slack_length
                + last.optimal_fiber_length * last.optimal_pennation_angle.cos(),
            moment_arms: vec![0.0; dof],
        };
        out.push(pad);
    }
    out
}

/// The skeleton of a muscle-driven model.
pub enum Skeleton {
    /// A planar arm.
    Planar(Model),
    /// A spatial chain.
    Spatial(SpatialModel),
}

impl Skeleton {
    /// The model's name.
    pub fn name(&self) -> &str {
        match self {
            Skeleton::Planar(m) => &m.name,
            Skeleton::Spatial(m) => &m.name,
        }
    }
}

/// A model with at least one muscle, and where it came from.
pub struct Loaded {
    /// The skeleton.
    pub skeleton: Skeleton,
    /// Its muscles.
    pub muscles: Vec<MuscleSpec>,
    /// The origin used in messages (the path, or `models/<name>.toml`).
    pub origin: String,
}

/// Reads the model a `MODEL` argument names (a path wins over a shipped name) with its
/// muscles.
///
/// # Errors
/// An input error for a URDF file, a model without muscles, and every problem of the file.
pub fn load(arg: &str, why: &str) -> Result<Loaded, Failure> {
    let path = Path::new(arg);
    let (skeleton, muscles, origin) = if path.exists() {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            return Err(Failure::input(format!(
                "`{arg}` is a URDF file, which has no muscles; {why} takes the [[muscles]] of a \
                 model file (`armdyn import` writes a URDF chain as one)"
            )));
        }
        if let AnyModel::Spatial(_) = AnyModel::from_file(path).map_err(Failure::model)? {
            let m = SpatialMuscleModel::from_file(path).map_err(Failure::model)?;
            (Skeleton::Spatial(m.model), m.muscles, arg.to_string())
        } else {
            let m = MuscleModel::from_file(path).map_err(Failure::model)?;
            (Skeleton::Planar(m.model), m.muscles, arg.to_string())
        }
    } else {
        let Some(found) = shipped::find(arg) else {
            return Err(Failure::input(format!(
                "`{arg}` is neither a model file nor a shipped model; shipped models: {}",
                shipped::names()
            )));
        };
        let origin = found.origin();
        if let AnyModel::Spatial(_) = found.any_model()? {
            let m =
                SpatialMuscleModel::from_toml_str(found.source, &origin).map_err(Failure::model)?;
            (Skeleton::Spatial(m.model), m.muscles, origin)
        } else {
            let m = MuscleModel::from_toml_str(found.source, &origin).map_err(Failure::model)?;
            (Skeleton::Planar(m.model), m.muscles, origin)
        }
    };
    if muscles.is_empty() {
        return Err(Failure::input(format!(
            "{origin}: model `{}` has no [[muscles]]; {why} needs a model with muscles (the \
             shipped arm26 and human_arm have six)",
            skeleton.name()
        )));
    }
    Ok(Loaded {
        skeleton,
        muscles,
        origin,
    })
}

/// The `[[muscles]]` of the planar model a `MODEL` argument names, as [`load`] finds it;
/// none for a model that is not a TOML file (its skeleton was read and checked already).
pub fn specs_of(arg: &str) -> Vec<MuscleSpec> {
    let path = Path::new(arg);
    let read = if path.exists() {
        MuscleModel::from_file(path).ok()
    } else {
        shipped::find(arg).and_then(|f| MuscleModel::from_toml_str(f.source, &f.origin()).ok())
    };
    read.map(|m| m.muscles).unwrap_or_default()
}

/// The `[[muscles]]` of the spatial model a `MODEL` argument names (none for a model that is
/// not a spatial TOML file or does not read).
pub fn spatial_specs_of(arg: &str) -> Vec<MuscleSpec> {
    let path = Path::new(arg);
    let read = if path.exists() {
        SpatialMuscleModel::from_file(path).ok()
    } else {
        shipped::find(arg)
            .and_then(|f| SpatialMuscleModel::from_toml_str(f.source, &f.origin()).ok())
    };
    read.map(|m| m.muscles).unwrap_or_default()
}

/// Every muscle's length `l(q)` and moment arms `rⱼ = −∂l/∂qⱼ` on the spatial chain `model`, as
/// nodes of one expression graph whose symbols are `q1 … qn` ([`armdyn_muscle::path_graph`]).
///
/// # Errors
///
/// A path that does not fit the chain (a point in a link it does not have, a table without
/// one value per joint), named by its muscle.
pub fn spatial_path_equations(
    model: &armdyn_model::SpatialModel,
    specs: &[MuscleSpec],
) -> Result<armdyn_spatial::MusclePaths, String> {
    let paths = armdyn_muscle::path_graph(model, specs)?;
    Ok(armdyn_spatial::MusclePaths {
        graph: paths.graph,
        dof: paths.dof,
        muscles: paths
            .muscles
            .into_iter()
            .map(|m| armdyn_spatial::MusclePathNodes {
                name: m.name,
                length: m.length,
                moment_arms: m.moment_arms,
            })
            .collect(),
    })
}

/// A command run on a muscle-driven arm of any supported size.
pub trait MuscleTask {
    /// What the command returns.
    type Output;
    /// The implementation of a spatial chain's equations the command runs on (the compiled
    /// one unless it says otherwise; planar skeletons are generated either way).
    fn engine(&self) -> Engine {
        Engine::Compiled
    }
    /// Runs on `arm` (`N` joints, `K` muscles, the skeleton with the model's values, its hand
    /// in `D` dimensions: 2 planar, 3 spatial) whose muscles share `tendon`; `MR = 2N + K` and
    /// `ME = 2N + 2K` are the sizes of its rigid- and elastic-tendon states.
    fn run<A, const D: usize, const N: usize, const K: usize, const MR: usize, const ME: usize>(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
    ) -> Result<Self::Output, Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy;

    /// [`run`](MuscleTask::run) on an arm whose first `count` muscles are the model's and
    /// whose others pad it to `K` ([`padded_specs`]: no torque; to be driven at
    /// [`PADDING_EXCITATION`] and left out of every output). Commands that handle the padding
    /// override this; by default an unpadded arm (`count == K`) goes to `run` and a padded
    /// one is refused, naming the sizes that run unpadded.
    ///
    /// # Errors
    /// An input error for a padded arm, else the command's.
    fn run_padded<
        A,
        const D: usize,
        const N: usize,
        const K: usize,
        const MR: usize,
        const ME: usize,
    >(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
        count: usize,
    ) -> Result<Self::Output, Failure>
    where
        Self: Sized,
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy,
    {
        if count == K {
            return self.run::<A, D, N, K, MR, ME>(arm, tendon, info);
        }
        Err(Failure::input(format!(
            "model `{}` has {N} joints and {count} muscles; this command runs muscle-driven \
             arms of up to 8 muscles on planar arms of up to {EXACT_JOINTS} links and spatial \
             chains of up to {EXACT_SPATIAL_JOINTS} joints, and of 4 or 8 muscles on larger \
             ones",
            info.name
        )))
    }
}

fn build<A: FromModel, const N: usize, const K: usize>(
    model: &Model,
    muscles: &[MuscleSpec],
) -> Result<(MuscleDrivenArm<A, MusclePath<N>, N, K>, Tendon), Failure> {
    let skeleton = A::from_model(model).map_err(|e| Failure::failed(e.to_string()))?;
    let set = model_muscles::<N, K>(model, muscles)
        .map_err(|e| Failure::input(format!("model `{}`: {e}", model.name)))?;
    let tendon = set.tendon;
    Ok((set.on(skeleton), tendon))
}

use armdyn_runtime::dual::Dual64;
use armdyn_runtime::nalgebra::{IsometryMatrix3, SMatrix};
use armdyn_runtime::{ArmDynamics, DynamicsError, InverseDerivatives, TipPose};

/// The reference chain with dual-number derivatives.
type ReferenceSkeleton<const N: usize> =
    DualDerivatives<SpatialChain<f64, N>, SpatialChain<Dual64, N>>;

/// The skeleton of a spatial muscle-driven chain: the model's equations compiled to native
/// code (with their compiled `∂τ/∂q`, `∂τ/∂q̇`), or with `--engine reference` the runtime's
/// reference chain with dual-number derivatives. One type for both, so that each pair of sizes
/// is one copy of the commands' code whichever engine runs it.
///
/// The reference variant holds its two chains by value (the runtime's arms are `Copy`, which a
/// box would not be); the skeleton is built once per command, so its size costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum SpatialSkeleton<const N: usize> {
    /// The compiled equations.
    Compiled(CompiledArm<'static, N>),
    /// The reference chain.
    Reference(ReferenceSkeleton<N>),
}

/// `$body` with `$a` bound to the skeleton's arm, whichever it is.
macro_rules! on_skeleton {
    ($s:expr, $a:ident => $body:expr) => {
        match $s {
            SpatialSkeleton::Compiled($a) => $body,
            SpatialSkeleton::Reference($a) => $body,
        }
    };
}

impl<const N: usize> ArmDynamics<f64, N> for SpatialSkeleton<N> {
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        on_skeleton!(self, a => a.mass_matrix(q))
    }
    fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        on_skeleton!(self, a => a.coriolis(q, qd))
    }
    fn coriolis_matrix(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        on_skeleton!(self, a => a.coriolis_matrix(q, qd))
    }
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        on_skeleton!(self, a => a.gravity(q))
    }
    fn damping(&self, qd: &SVector<f64, N>) -> SVector<f64, N> {
        on_skeleton!(self, a => a.damping(qd))
    }
    fn kinetic_energy(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> f64 {
        on_skeleton!(self, a => a.kinetic_energy(q, qd))
    }
    fn potential_energy(&self, q: &SVector<f64, N>) -> f64 {
        on_skeleton!(self, a => a.potential_energy(q))
    }
    fn inverse_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        on_skeleton!(self, a => a.inverse_dynamics(q, qd, qdd))
    }
    fn bias_forces(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        on_skeleton!(self, a => a.bias_forces(q, qd))
    }
    fn mass_matrix_and_bias_forces(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
        on_skeleton!(self, a => a.mass_matrix_and_bias_forces(q, qd))
    }
    fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        on_skeleton!(self, a => a.forward_dynamics(q, qd, tau))
    }
    fn try_forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, DynamicsError> {
        on_skeleton!(self, a => a.try_forward_dynamics(q, qd, tau))
    }
    fn total_energy(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> f64 {
        on_skeleton!(self, a => a.total_energy(q, qd))
    }
}

impl<const N: usize> ArmDerivatives<f64, N> for SpatialSkeleton<N> {
    fn inverse_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> InverseDerivatives<f64, N> {
        on_skeleton!(self, a => a.inverse_dynamics_derivatives(q, qd, qdd))
    }
    fn forward_dynamics_derivatives(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<armdyn_runtime::ForwardDerivatives<f64, N>, DynamicsError> {
        on_skeleton!(self, a => a.forward_dynamics_derivatives(q, qd, tau))
    }
}

impl<const N: usize> HandKinematics<f64, N, 3> for SpatialSkeleton<N> {
    fn hand_position(&self, q: &SVector<f64, N>) -> SVector<f64, 3> {
        on_skeleton!(self, a => a.hand_position(q))
    }
    fn hand_jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, 3, N> {
        on_skeleton!(self, a => a.hand_jacobian(q))
    }
    fn hand_jacobian_dot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, 3, N> {
        on_skeleton!(self, a => a.hand_jacobian_dot(q, qd))
    }
    fn com_positions(&self, q: &SVector<f64, N>) -> [SVector<f64, 3>; N] {
        on_skeleton!(self, a => a.com_positions(q))
    }
    fn joint_positions(&self, q: &SVector<f64, N>) -> [SVector<f64, 3>; N] {
        on_skeleton!(self, a => a.joint_positions(q))
    }
}

impl<const N: usize> TipPose<f64, N> for SpatialSkeleton<N> {
    fn tip_pose(&self, q: &SVector<f64, N>) -> IsometryMatrix3<f64> {
        on_skeleton!(self, a => a.tip_pose(q))
    }
    fn tip_jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        on_skeleton!(self, a => a.tip_jacobian(q))
    }
    fn tip_jacobian_dot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        on_skeleton!(self, a => a.tip_jacobian_dot(q, qd))
    }
}

/// A spatial model's compiled equations, with their derivatives, kept for the rest of the
/// process (a command runs one model); `None` for the reference engine.
///
/// # Errors
/// The library's refusal of the model (too many joints, too large to compile), located.
fn compile_spatial(
    model: &SpatialModel,
    origin: &str,
    engine: Engine,
) -> Result<Option<&'static CompiledSpatial>, Failure> {
    if engine == Engine::Reference {
        return Ok(None);
    }
    Ok(crate::arms::load_spatial(model, origin, true, engine)?.compiled())
}

fn build_spatial<const N: usize, const K: usize>(
    model: &SpatialModel,
    muscles: &[MuscleSpec],
    origin: &str,
    compiled: Option<&'static CompiledSpatial>,
) -> Result<
    (
        MuscleDrivenArm<SpatialSkeleton<N>, MusclePath<N>, N, K>,
        Tendon,
    ),
    Failure,
> {
    let skeleton = match compiled {
        Some(code) => SpatialSkeleton::Compiled(
            code.arm::<N>()
                .map_err(|e| Failure::failed(format!("internal error: {e}")))?,
        ),
        None => {
            let chain = SpatialChain::<f64, N>::from_model(model).map_err(|e| match e {
                ModelChainError::JointCount { .. } => {
                    Failure::failed(format!("internal error: {e}"))
                }
                ModelChainError::Chain { .. } => Failure::input(format!("{origin}: {e}")),
            })?;
            SpatialSkeleton::Reference(DualDerivatives::spatial(chain))
        }
    };
    let set = spatial_model_muscles::<N, K>(model, muscles)
        .map_err(|e| Failure::input(format!("model `{}`: {e}", model.name)))?;
    let tendon = set.tendon;
    Ok((set.on(skeleton), tendon))
}

/// Runs `$go!($($pre)* N, K)` for the model's `k` muscles: `K = k` for 1 to 8, the padded
/// `K = 16` for 9 to [`MAX_MUSCLES`] (16).
macro_rules! over_muscles {
    ($go:ident ($($pre:tt)*) $nn:literal, $k:expr) => {
        match $k {
            1 => $go!($($pre)* $nn, 1),
            2 => $go!($($pre)* $nn, 2),
            3 => $go!($($pre)* $nn, 3),
            4 => $go!($($pre)* $nn, 4),
            5 => $go!($($pre)* $nn, 5),
            6 => $go!($($pre)* $nn, 6),
            7 => $go!($($pre)* $nn, 7),
            8 => $go!($($pre)* $nn, 8),
            9..=16 => $go!($($pre)* $nn, 16),
            _ => unreachable!("sizes checked before"),
        }
    };
}

/// [`over_muscles!`] for the larger skeletons, with three sizes: `k` padded to `K = 4`, 8 or
/// 16, so that each skeleton size is three copies of the commands' code, not sixteen.
macro_rules! over_padded_muscles {
    ($go:ident ($($pre:tt)*) $nn:literal, $k:expr) => {
        match $k {
            1..=4 => $go!($($pre)* $nn, 4),
            5..=8 => $go!($($pre)* $nn, 8),
            9..=16 => $go!($($pre)* $nn, 16),
            _ => unreachable!("sizes checked before"),
        }
    };
}

/// Runs `task` on the muscle-driven arm of `loaded`.
///
/// # Errors
/// An input error for absolute angles, damping on other rates than the joints', or sizes
/// beyond [`MAX_JOINTS`] (planar), [`MAX_SPATIAL_JOINTS`] (spatial) and [`MAX_MUSCLES`]; else
/// the task's error.
pub fn with_muscle_arm<T: MuscleTask>(loaded: &Loaded, task: T) -> Result<T::Output, Failure> {
    match &loaded.skeleton {
        Skeleton::Planar(model) => with_planar(model, &loaded.muscles, &loaded.origin, task),
        Skeleton::Spatial(model) => with_spatial(model, &loaded.muscles, &loaded.origin, task),
    }
}

fn with_planar<T: MuscleTask>(
    model: &Model,
    muscles: &[MuscleSpec],
    origin: &str,
    task: T,
) -> Result<T::Output, Failure> {
    let (n, k) = (model.dof(), muscles.len());
    if model.angles != AngleConvention::Relative {
        return Err(Failure::input(format!(
            "{origin}: muscle-driven arms run with relative angles (angles = \"relative\"); \
             model `{}` has absolute angles",
            model.name
        )));
    }
    if model.damping != armdyn_model::DampingConvention::Relative
        && model.links.iter().any(|l| l.damping != 0.0)
    {
        return Err(Failure::input(format!(
            "{origin}: model `{}` damps link rates (damping = \"absolute\"); muscle-driven \
             arms run with joint damping (damping = \"relative\") or none",
            model.name
        )));
    }
    if n > MAX_JOINTS || k > MAX_MUSCLES {
        return Err(Failure::input(format!(
            "{origin}: model `{}` has {n} links and {k} muscle{}; planar muscle-driven arms \
             run on the generated arms with derivatives, for up to {MAX_JOINTS} links and \
             {MAX_MUSCLES} muscles",
            model.name,
            if k == 1 { "" } else { "s" }
        )));
    }
    let info = ArmInfo {
        name: model.name.clone(),
        joints: Vec::new(),
    };
    macro_rules! planar {
        ($arm:ident $nn:literal, $kk:literal) => {{
            let specs = padded_specs(muscles, $kk, n);
            let (arm, tendon) = build::<$arm<f64>, $nn, $kk>(model, &specs)?;
            task.run_padded::<_, 2, $nn, $kk, { 2 * $nn + $kk }, { 2 * $nn + 2 * $kk }>(
                arm, tendon, &info, k,
            )
        }};
    }
    const _: () = assert!(EXACT_JOINTS == 3 && MAX_JOINTS == 6);
    match n {
        1 => over_muscles!(planar(OneLinkArm) 1, k),
        2 => over_muscles!(planar(TwoLinkArm) 2, k),
        3 => over_muscles!(planar(Chain3) 3, k),
        4 => over_padded_muscles!(planar(Chain4) 4, k),
        5 => over_padded_muscles!(planar(Chain5) 5, k),
        6 => over_padded_muscles!(planar(Chain6) 6, k),
        _ => unreachable!("sizes checked before"),
    }
}

fn with_spatial<T: MuscleTask>(
    model: &SpatialModel,
    muscles: &[MuscleSpec],
    origin: &str,
    task: T,
) -> Result<T::Output, Failure> {
    let (n, k) = (model.dof(), muscles.len());
    if n == 0 || n > MAX_SPATIAL_JOINTS || k > MAX_MUSCLES {
        return Err(Failure::input(format!(
            "{origin}: model `{}` has {n} movable joints and {k} muscles; spatial \
             muscle-driven chains run for 1 to {MAX_SPATIAL_JOINTS} movable joints (the \
             compiled arms' limit) and up to {MAX_MUSCLES} muscles",
            model.name
        )));
    }
    let info = ArmInfo::spatial(model);
    let compiled = compile_spatial(model, origin, task.engine())?;
    macro_rules! spatial {
        ($nn:literal, $kk:literal) => {{
            let specs = padded_specs(muscles, $kk, n);
            let (arm, tendon) = build_spatial::<$nn, $kk>(model, &specs, origin, compiled)?;
            task.run_padded::<_, 3, $nn, $kk, { 2 * $nn + $kk }, { 2 * $nn + 2 * $kk }>(
                arm, tendon, &info, k,
            )
        }};
    }
    const _: () = assert!(EXACT_SPATIAL_JOINTS == 4 && MAX_SPATIAL_JOINTS == 7);
    match n {
        1 => over_muscles!(spatial() 1, k),
        2 => over_muscles!(spatial() 2, k),
        3 => over_muscles!(spatial() 3, k),
        4 => over_muscles!(spatial() 4, k),
        5 => over_padded_muscles!(spatial() 5, k),
        6 => over_padded_muscles!(spatial() 6, k),
        7 => over_padded_muscles!(spatial() 7, k),
        _ => unreachable!("sizes checked before"),
    }
}

/// The excitations of a run.
enum Excitation<const K: usize> {
    Constant(ConstantExcitation<K>),
    Recorded(ExcitationTable<K>),
}

impl<const K: usize> ExcitationInput<K> for Excitation<K> {
    fn at(&self, t: f64) -> SVector<f64, K> {
        match self {
            Excitation::Constant(e) => e.at(t),
            Excitation::Recorded(e) => e.at(t),
        }
    }
}

/// One value per muscle of the model (`values`), then [`PADDING_EXCITATION`] for each padding
/// muscle up to `K`.
fn padded_values<const K: usize>(values: &[f64]) -> SVector<f64, K> {
    SVector::from_fn(|i, _| values.get(i).copied().unwrap_or(PADDING_EXCITATION))
}

/// `--excitation E`: an existing file is a CSV of `t, e1 … ek` (`k = names.len()`, the
/// model's muscles); anything else one value for every muscle or one per muscle. Padding
/// muscles up to `K` get [`PADDING_EXCITATION`].
fn excitation<const K: usize>(text: &str, names: &[&str]) -> Result<Excitation<K>, Failure> {
    let path = Path::new(text);
    if path.is_file() {
        return excitation_file(path, names).map(Excitation::Recorded);
    }
    let values = units::list("--excitation", text, Measure::Number).map_err(|_| {
        Failure::input(format!(
            "--excitation: `{text}` is neither a file nor excitations (a number in [0, 1] for \
             every muscle, or one per muscle separated by commas: {})",
            names.join(", ")
        ))
    })?;
    let k = names.len();
    let e: SVector<f64, K> = match values.len() {
        1 => padded_values(&vec![values[0]; k]),
        n if n == k => padded_values(&values),
        n => {
            return Err(Failure::input(format!(
                "--excitation: {n} values for {k} muscles ({}); give one for all or one per \
                 muscle",
                names.join(", ")
            )));
        }
    };
    if let Some(i) = e.iter().position(|x| !(0.0..=1.0).contains(x)) {
        return Err(Failure::input(format!(
            "--excitation: the excitation of muscle {} ({}) is {}, outside [0, 1]",
            i + 1,
            names[i],
            e[i]
        )));
    }
    Ok(Excitation::Constant(ConstantExcitation(e)))
}

/// `--a0`: one activation for every muscle or one per muscle, each in `[0, 1]`.
fn activations<const K: usize>(text: &str, names: &[&str]) -> Result<SVector<f64, K>, Failure> {
    let values =
        units::list("--a0", text, Measure::Number).map_err(|e| Failure::input(e.to_string()))?;
    let k = names.len();
    let a: SVector<f64, K> = match values.len() {
        1 => padded_values(&vec![values[0]; k]),
        n if n == k => padded_values(&values),
        n => {
            return Err(Failure::input(format!(
                "--a0: {n} values for {k} muscles ({}); give one for all or one per muscle",
                names.join(", ")
            )));
        }
    };
    if let Some(i) = a.iter().position(|x| !(0.0..=1.0).contains(x)) {
        return Err(Failure::input(format!(
            "--a0: the activation of muscle {} ({}) is {}, outside [0, 1]",
            i + 1,
            names[i],
            a[i]
        )));
    }
    Ok(a)
}

/// The muscle of each excitation column of a header: the columns name the muscles (`NAME` or
/// `e_NAME`, as a run's output names them) in any order, each once; or they are `e1 … eK`, in
/// the model's order.
///
/// # Errors
///
/// Per column (0-based among the excitation columns): an unknown or repeated name, and a
/// missing muscle (at the last column).
fn header_order(columns: &[&str], names: &[&str]) -> Result<Vec<usize>, Vec<(usize, String)>> {
    let positional: Vec<String> = (1..=names.len()).map(|i| format!("e{i}")).collect();
    if columns.iter().zip(&positional).all(|(c, p)| c == p) {
        return Ok((0..names.len()).collect());
    }
    let mut order = Vec::with_capacity(columns.len());
    let mut seen: Vec<Option<usize>> = vec![None; names.len()];
    let mut problems = Vec::new();
    for (c, column) in columns.iter().enumerate() {
        let name = column.strip_prefix("e_").unwrap_or(column);
        match names.iter().position(|n| *n == name) {
            Some(m) => match seen[m] {
                Some(first) => problems.push((
                    c,
                    format!(
                        "column `{column}` repeats muscle {name} (column {} of the header)",
                        first + 2
                    ),
                )),
                None => {
                    seen[m] = Some(c);
                    order.push(m);
                }
            },
            None => problems.push((
                c,
                format!(
                    "column `{column}` is not a muscle of the model; the columns after t name \
                     the muscles ({}), in any order, or are e1…e{}",
                    names.join(", "),
                    names.len()
                ),
            )),
        }
    }
    if problems.is_empty() {
        Ok(order)
    } else {
        let missing: Vec<&str> = names
            .iter()
            .zip(&seen)
            .filter(|(_, s)| s.is_none())
            .map(|(n, _)| *n)
            .collect();
        if !missing.is_empty() && problems.len() < columns.len() {
            problems.push((
                columns.len() - 1,
                format!("no column for {}", missing.join(", ")),
            ));
        }
        Err(problems)
    }
}

/// Most problems of an excitation file reported before the rest are counted.
const SHOWN_PROBLEMS: usize = 20;

/// Reads a CSV of excitations: a header `t,…` with one column per muscle (named after it, in
/// any order, or `e1 … eK`; see [`header_order`]), then rows of a
/// strictly increasing time (s) and excitations in `[0, 1]`. Blank lines and lines starting
/// with `#` are skipped. Every problem is reported at its line (and column), all at once.
fn excitation_file<const K: usize>(
    path: &Path,
    names: &[&str],
) -> Result<ExcitationTable<K>, Failure> {
    let origin = path.display().to_string();
    let text = armdyn_sim::lines::read_text(path)
        .map_err(|e| Failure::input(format!("--excitation: {e}")))?;
    let mut problems: Vec<String> = Vec::new();
    let mut rows: Vec<(f64, SVector<f64, K>)> = Vec::new();
    let mut header_seen = false;
    // The muscle of each excitation column, from the header.
    let k = names.len();
    let mut order: Vec<usize> = (0..k).collect();
    let mut last: Option<(f64, usize)> = None;
    for (i, raw) in text.lines().enumerate() {
        let number = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = raw.split(',').map(str::trim).collect();
        // The 1-based column (in characters) where each field's text starts.
        let mut starts = Vec::with_capacity(fields.len());
        let mut offset = 0;
        for piece in raw.split(',') {
            let lead = piece.len() - piece.trim_start().len();
            starts.push(raw[..offset + lead].chars().count() + 1);
            offset += piece.len() + 1;
        }
        if !header_seen {
            header_seen = true;
            if fields.first() != Some(&"t") || fields.len() != k + 1 {
                problems.push(format!(
                    "{origin}:{number}: the header `{line}` must be `t` and one column per \
                     muscle ({k}: {}), e.g. `t,{}`",
                    names.join(", "),
                    names.join(",")
                ));
                break;
            }
            match header_order(&fields[1..], names) {
                Ok(o) => order.copy_from_slice(&o),
                Err(bad) => {
                    for (c, message) in bad {
                        problems.push(format!("{origin}:{number}:{}: {message}", starts[c + 1]));
                    }
                    break;
                }
            }
            continue;
        }
        if fields.len() != k + 1 {
            problems.push(format!(
                "{origin}:{number}: {} values; each row needs t and {k} excitations",
                fields.len()
            ));
            continue;
        }
        let mut ok = true;
        let mut values = [PADDING_EXCITATION; K];
        let mut t = 0.0;
        for (c, field) in fields.iter().enumerate() {
            let at = format!("{origin}:{number}:{}", starts[c]);
            let Ok(v) = field.parse::<f64>() else {
                problems.push(format!("{at}: `{field}` is not a number"));
                ok = false;
                continue;
            };
            if c == 0 {
                if !v.is_finite() {
                    problems.push(format!("{at}: the time {v} is not finite"));
                    ok = false;
                    continue;
                }
                t = v;
                if let Some((before, line_before)) = last
                    && t <= before
                {
                    problems.push(format!(
                        "{at}: t = {} s is not after t = {} s of line {line_before}; \
                         times must increase",
                        units::time(t),
                        units::time(before)
                    ));
                    ok = false;
                }
                last = Some((t, number));
            } else if !(0.0..=1.0).contains(&v) {
                problems.push(format!(
                    "{at}: the excitation of {} is {v}, outside [0, 1]",
                    names[order[c - 1]]
                ));
                ok = false;
            } else {
                values[order[c - 1]] = v;
            }
        }
        if !ok {
            continue;
        }
        rows.push((t, SVector::from(values)));
    }
    if !header_seen {
        problems.push(format!(
            "{origin}: no header; the file needs a line `t,{}` and then rows of excitations",
            names.join(",")
        ));
    } else if problems.is_empty() && rows.is_empty() {
        problems.push(format!("{origin}: no rows of excitations after the header"));
    }
    if !problems.is_empty() {
        let more = problems.len().saturating_sub(SHOWN_PROBLEMS);
        problems.truncate(SHOWN_PROBLEMS);
        if more > 0 {
            problems.push(format!("{origin}: … and {more} more problems"));
        }
        return Err(Failure::input(format!(
            "--excitation: {}",
            problems.join("\n--excitation: ")
        )));
    }
    ExcitationTable::from_rows(rows)
        .map_err(|e| Failure::input(format!("--excitation: {origin}: {e}")))
}

/// The CSV columns a muscle run adds after the motion's, for `names`: activations,
/// excitations, musculotendon lengths, lengthening velocities and tendon forces per muscle,
/// and (elastic tendons) normalized fibre lengths.
pub fn muscle_columns(names: &[&str], tendon: Tendon) -> Vec<String> {
    let mut out = Vec::new();
    let mut prefixes = vec!["a", "e", "l", "v", "F"];
    if tendon == Tendon::Elastic {
        prefixes.push("lm");
    }
    for p in prefixes {
        out.extend(names.iter().map(|n| format!("{p}_{n}")));
    }
    out
}

/// Streams the rows of a muscle run as CSV, checking that every value is finite.
struct MuscleRows {
    out: Box<dyn Write>,
    pending: Option<output::Pending>,
    destination: String,
    columns: Vec<String>,
    rows: u64,
    /// The first failure; later rows are not written.
    failed: Option<Failure>,
}

impl MuscleRows {
    fn create(path: Option<&Path>, columns: Vec<String>) -> Result<MuscleRows, Failure> {
        let destination = crate::rows::destination(path);
        let (out, pending): (Box<dyn Write>, _) = match path {
            Some(p) => {
                let pending = output::Pending::create(p)?;
                let handle = pending
                    .file()
                    .try_clone()
                    .map_err(|e| Failure::failed(format!("cannot create {destination}: {e}")))?;
                (Box::new(io::BufWriter::new(handle)), Some(pending))
            }
            None => {
                output::check_stdout()?;
                (Box::new(io::BufWriter::new(io::stdout().lock())), None)
            }
        };
        let mut rows = MuscleRows {
            out,
            pending,
            destination,
            columns,
            rows: 0,
            failed: None,
        };
        let header = rows.columns.join(",");
        rows.write_line(&header);
        Ok(rows)
    }

    fn write_line(&mut self, line: &str) {
        if self.failed.is_some() {
            return;
        }
        if let Err(e) = writeln!(self.out, "{line}") {
            self.failed = Some(if e.kind() == io::ErrorKind::BrokenPipe {
                Failure::BrokenPipe
            } else {
                Failure::failed(format!("cannot write {}: {e}", self.destination))
            });
        }
    }

    fn push(&mut self, values: &[f64], what: &str) {
        if self.failed.is_some() {
            return;
        }
        self.rows += 1;
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            self.failed = Some(Failure::failed(format!(
                "{what}: {} = {} is not finite at t = {} s (row {}, line {} of the CSV); the {} \
                 rows before it were written to {}",
                self.columns[i],
                values[i],
                units::time(values[0]),
                self.rows,
                self.rows + 1,
                self.rows - 1,
                self.destination
            )));
            return;
        }
        let line = values
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",");
        self.write_line(&line);
    }

    /// Flushes (and for a file renames it into place); the first failure, if any.
    fn finish(mut self) -> Result<u64, Failure> {
        let flushed = self.out.flush();
        drop(self.out);
        let rows = self.rows;
        if let Err(e) = flushed
            && self.failed.is_none()
        {
            self.failed = Some(if e.kind() == io::ErrorKind::BrokenPipe {
                Failure::BrokenPipe
            } else {
                Failure::failed(format!("cannot write {}: {e}", self.destination))
            });
        }
        if let Some(p) = self.pending {
            p.commit()?;
        }
        match self.failed {
            Some(f) => Err(f),
            None => Ok(rows),
        }
    }
}

/// `armdyn simulate MODEL --excitation E`.
struct SimulateMuscles {
    args: SimulateArgs,
    excitation: String,
}

impl MuscleTask for SimulateMuscles {
    type Output = ();

    fn engine(&self) -> Engine {
        self.args.engine
    }

    fn run<A, const D: usize, const N: usize, const K: usize, const MR: usize, const ME: usize>(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy,
    {
        self.run_padded::<A, D, N, K, MR, ME>(arm, tendon, info, K)
    }

    fn run_padded<
        A,
        const D: usize,
        const N: usize,
        const K: usize,
        const MR: usize,
        const ME: usize,
    >(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
        count: usize,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy,
    {
        let args = &self.args;
        let (t_end, dt) = args.time.parse()?;
        let q0 = joint_vector::<N>("--q0", args.q0.as_deref(), Measure::Angle, info, false)?
            .unwrap_or_else(SVector::zeros);
        let qd0 = joint_vector::<N>("--qd0", args.qd0.as_deref(), Measure::Rate, info, false)?
            .unwrap_or_else(SVector::zeros);
        let method = args.integrator.method()?;
        let (integrator, rtol, atol) = match method {
            Method::Dopri5 { rtol, atol, .. } => (Integrator::Dopri5, rtol, atol),
            Method::Dop853 { rtol, atol, .. } => (Integrator::Dop853, rtol, atol),
            Method::Radau5 { rtol, atol, .. } => (Integrator::Radau5, rtol, atol),
            Method::Auto { rtol, atol, .. } => (
                match tendon {
                    Tendon::Rigid => Integrator::Dopri5,
                    Tendon::Elastic => Integrator::Radau5,
                },
                rtol,
                atol,
            ),
            _ => {
                return Err(Failure::input(
                    "--excitation: muscle-driven runs take --method dopri5, dop853, radau5 or \
                     auto (radau5 for elastic tendons), not rk4",
                ));
            }
        };
        if args.integrator.step.is_some() {
            return Err(Failure::input(
                "--step: muscle-driven runs choose their own steps; leave --step out",
            ));
        }
        if tendon == Tendon::Elastic && integrator != Integrator::Radau5 {
            crate::rows::warning(
                "elastic tendons make the equations stiff; --method radau5 (or auto) is much \
                 faster than an explicit method",
            );
        }
        crate::integrate::check_rows(&args.limit, method, t_end, dt)?;
        let names: Vec<&str> = arm.muscles[..count]
            .iter()
            .map(|m| m.name.as_str())
            .collect();
        let input = excitation::<K>(&self.excitation, &names)?;
        let a0 = match &args.a0 {
            None => None,
            Some(text) => Some(activations::<K>(text, &names)?),
        };
        let mut columns = header_in(N, D);
        columns.extend(muscle_columns(&names, tendon));
        let options = MuscleRunOptions {
            integrator,
            rtol,
            atol,
            t_end,
            dt,
        };
        let what = format!("simulated {}", info.name);
        let mut rows = MuscleRows::create(args.output.as_deref(), columns)?;
        let mut values: Vec<f64> = Vec::new();
        let mut row_failure: Option<Failure> = None;
        let mut sink = |s: &MuscleSample<N, K>| {
            if row_failure.is_some() {
                return;
            }
            let rate = match arm.tendon_rate(
                tendon,
                &s.q,
                &s.qd,
                &s.activations,
                &s.fiber_lengths,
                &s.excitations,
                &SVector::zeros(),
            ) {
                Ok(rate) => rate,
                Err(e) => {
                    row_failure = Some(Failure::failed(format!(
                        "{what}: at t = {} s: {e}",
                        units::time(s.t)
                    )));
                    return;
                }
            };
            let sample =
                Sample::<N, D>::of(&arm.skeleton, s.t, s.q, s.qd, rate.qdd, s.muscles.torque);
            values.clear();
            values.extend(sample.values());
            // The model's muscles, not the padding.
            values.extend(&s.activations.as_slice()[..count]);
            values.extend(&s.excitations.as_slice()[..count]);
            values.extend(&s.muscles.lengths.as_slice()[..count]);
            values.extend(&s.muscles.velocities.as_slice()[..count]);
            values.extend(&s.muscles.forces.as_slice()[..count]);
            if tendon == Tendon::Elastic {
                values.extend(&s.fiber_lengths.as_slice()[..count]);
            }
            rows.push(&values, &what);
        };
        let start = std::time::Instant::now();
        let result = match tendon {
            Tendon::Rigid => simulate_muscles::<_, _, _, _, N, K, MR>(
                &arm,
                &input,
                tendon,
                &q0,
                &qd0,
                a0.as_ref(),
                None,
                &options,
                &mut sink,
            ),
            Tendon::Elastic => simulate_muscles::<_, _, _, _, N, K, ME>(
                &arm,
                &input,
                tendon,
                &q0,
                &qd0,
                a0.as_ref(),
                None,
                &options,
                &mut sink,
            ),
        };
        let elapsed = start.elapsed();
        let written = rows.finish();
        if let Some(f) = row_failure {
            return Err(f);
        }
        let stats = result.map_err(|e| {
            // A state the muscles cannot take at the start is the initial posture's.
            let hint = match &e {
                armdyn_muscle::MuscleRunError::State { t, .. } if *t == 0.0 => {
                    " (choose another initial posture with --q0)"
                }
                _ => "",
            };
            Failure::failed(format!("{what}: {e}{hint}"))
        })?;
        let written = written?;
        crate::rows::note(&format!(
            "{what} with {count} muscles ({} tendons, {}, rtol {rtol:e}, atol {atol:e}): {written} \
             rows, {} steps ({} rejected), {} evaluations{}, {} s",
            match tendon {
                Tendon::Rigid => "rigid",
                Tendon::Elastic => "elastic",
            },
            match integrator {
                Integrator::Dopri5 => "dopri5",
                Integrator::Dop853 => "dop853",
                Integrator::Radau5 => "radau5 with the exact Jacobian",
            },
            stats.accepted,
            stats.rejected,
            stats.rhs_evaluations,
            if stats.jacobian_evaluations > 0 {
                format!(", {} Jacobians", stats.jacobian_evaluations)
            } else {
                String::new()
            },
            units::wall(elapsed.as_secs_f64())
        ));
        Ok(())
    }
}

/// Runs `armdyn simulate MODEL --excitation E`.
pub fn simulate(args: SimulateArgs, excitation: String) -> Result<(), Failure> {
    if args.torque.is_some() || args.torque_file.is_some() {
        return Err(Failure::input(
            "--excitation drives the arm by its muscles; leave out --torque and --torque-file",
        ));
    }
    if args.batch.batch.is_some() {
        return Err(Failure::input(
            "--excitation runs one simulation; leave out --batch",
        ));
    }
    output::check("-o", args.output.as_deref(), &[])?;
    let excitation_file = Path::new(&excitation);
    let excitation_path: Option<PathBuf> = excitation_file
        .is_file()
        .then(|| excitation_file.to_path_buf());
    output::distinct(
        &[("-o", args.output.as_deref())],
        &[
            ("the model", output::model_file(&args.model)),
            ("--excitation", excitation_path.as_deref()),
        ],
    )?;
    let loaded = load(&args.model, "--excitation")?;
    let output = args.output.clone();
    let before = crate::sidecar::stamp(output.as_deref());
    let result = with_muscle_arm(&loaded, SimulateMuscles { args, excitation });
    // The sidecar keeps the muscles, so that `animate` draws them without --model.
    let muscles = &loaded.muscles;
    match &loaded.skeleton {
        Skeleton::Planar(skeleton) => crate::sidecar::record(
            output.as_deref(),
            &crate::sidecar::WithMuscles { skeleton, muscles },
            "simulate",
            before,
            result,
        ),
        Skeleton::Spatial(skeleton) => crate::sidecar::record(
            output.as_deref(),
            &crate::sidecar::WithMuscles { skeleton, muscles },
            "simulate",
            before,
            result,
        ),
    }
}

/// Output formats of `armdyn muscles`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TableFormat {
    /// A table of every muscle at --at.
    Text,
    /// Every muscle across each joint's --range, one row per posture.
    Csv,
}

/// Options of `armdyn muscles`.
#[derive(clap::Args, Debug, Clone)]
pub struct MusclesCommand {
    /// A model file with [[muscles]] (planar or spatial) or a shipped model with muscles
    /// (arm26, arm26_paths, human_arm).
    #[arg(value_name = "MODEL")]
    pub model: String,
    /// The posture: joint angles, one per joint, in radians (2.4) or degrees (135deg).
    /// Default: all 0. The CSV sweeps one joint at a time and holds the others here.
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    pub at: Option<String>,
    /// Text (the table at --at) or CSV (every joint across its --range).
    #[arg(long, short, value_enum, default_value_t = TableFormat::Text)]
    pub format: TableFormat,
    /// The range of each joint for the CSV, LOW:HIGH per joint, comma-separated (0:135deg,
    /// 0:155deg), or one range for all. Default: -180deg:180deg.
    #[arg(long, value_name = "RANGES", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Postures per joint in the CSV (at least 2), evenly spaced over its range, ends included.
    #[arg(long, value_name = "N", default_value_t = 91)]
    pub points: usize,
    /// Write to this file instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// What one muscle does at one posture.
struct AtPosture<const N: usize> {
    /// Musculotendon length, m.
    length: f64,
    /// `r = −∂l/∂q`, m.
    moment_arms: SVector<f64, N>,
    /// Isometric tendon force at full activation at this length (rigid tendon: at rest;
    /// elastic: with the fibre in static equilibrium), and the normalized fibre length;
    /// `None` where the path is not longer than the tendon.
    isometric: Option<(f64, f64)>,
}

fn at_posture<const N: usize>(
    muscle: &armdyn_muscle::Muscle<MusclePath<N>>,
    tendon: Tendon,
    q: &SVector<f64, N>,
) -> AtPosture<N> {
    use armdyn_muscle::MusclePath as _;
    let length = muscle.path.length(q);
    // `+ 0.0` writes a zero moment arm as 0, not −0.
    let moment_arms = muscle.path.moment_arms(q).map(|r| r + 0.0);
    let m = &muscle.model;
    let isometric = match tendon {
        Tendon::Rigid => m.rigid_tendon(length, 0.0, 1.0).ok().map(|s| {
            (
                s.tendon_force,
                s.fiber_length / m.params().optimal_fiber_length,
            )
        }),
        Tendon::Elastic => m
            .equilibrium_fiber_length(length, 1.0)
            .ok()
            .and_then(|fiber| {
                m.elastic_tendon(length, fiber, 1.0)
                    .ok()
                    .map(|s| (s.tendon_force, fiber))
            }),
    };
    AtPosture {
        length,
        moment_arms,
        isometric: isometric.filter(|(f, l)| f.is_finite() && l.is_finite()),
    }
}

/// `armdyn muscles` on an arm.
struct Table {
    args: MusclesCommand,
}

impl MuscleTask for Table {
    type Output = String;

    /// The table reads the muscle paths alone: nothing to compile.
    fn engine(&self) -> Engine {
        Engine::Reference
    }

    fn run<A, const D: usize, const N: usize, const K: usize, const MR: usize, const ME: usize>(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
    ) -> Result<String, Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy,
    {
        self.run_padded::<A, D, N, K, MR, ME>(arm, tendon, info, K)
    }

    fn run_padded<
        A,
        const D: usize,
        const N: usize,
        const K: usize,
        const MR: usize,
        const ME: usize,
    >(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
        count: usize,
    ) -> Result<String, Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy,
    {
        let args = &self.args;
        let q = joint_vector::<N>("--at", args.at.as_deref(), Measure::Angle, info, false)?
            .unwrap_or_else(SVector::zeros);
        let muscles = &arm.muscles[..count];
        match args.format {
            TableFormat::Text => Ok(text_table(muscles, tendon, &q, &info.name)),
            TableFormat::Csv => sweep(muscles, tendon, &q, args, info),
        }
    }
}

fn text_table<const N: usize>(
    muscles: &[armdyn_muscle::Muscle<MusclePath<N>>],
    tendon: Tendon,
    q: &SVector<f64, N>,
    name: &str,
) -> String {
    use std::fmt::Write as _;
    let angles: Vec<String> = q.iter().map(|v| format!("{v}")).collect();
    let mut out = format!(
        "{name} at q = ({}) rad, {} tendons. l: musculotendon length; l̃ᴹ: normalized fibre \
         length of the isometric muscle at full activation; rⱼ = −∂l/∂qⱼ (OpenSim's sign: \
         positive when the muscle shortens as qⱼ grows); F_max·rⱼ: the maximal isometric \
         torque (full activation, optimal length); F_iso, τ_isoⱼ = F_iso·rⱼ: isometric force \
         and torque at full activation at this length.\n\n",
        angles.join(", "),
        match tendon {
            Tendon::Rigid => "rigid",
            Tendon::Elastic => "elastic",
        }
    );
    let width = muscles
        .iter()
        .map(|m| m.name.chars().count())
        .max()
        .unwrap_or(0)
        .max(6);
    let _ = write!(out, "{:<width$}  {:>9}  {:>7}", "muscle", "l (m)", "l̃ᴹ");
    for j in 1..=N {
        let _ = write!(out, "  {:>9}", format!("r{j} (m)"));
    }
    for j in 1..=N {
        let _ = write!(out, "  {:>12}", format!("F_max·r{j}"));
    }
    let _ = write!(out, "  {:>10}", "F_iso (N)");
    for j in 1..=N {
        let _ = write!(out, "  {:>10}", format!("τ_iso{j}"));
    }
    out.push('\n');
    let mut undefined = Vec::new();
    for m in muscles {
        let p = at_posture(m, tendon, q);
        let f_max = m.model.params().max_isometric_force;
        let _ = write!(out, "{:<width$}  {:>9.5}", m.name, p.length);
        match p.isometric {
            Some((_, l)) => {
                let _ = write!(out, "  {l:>7.4}");
            }
            None => {
                let _ = write!(out, "  {:>7}", "—");
                undefined.push(m.name.as_str());
            }
        }
        for r in p.moment_arms.iter() {
            let _ = write!(out, "  {r:>9.5}");
        }
        for r in p.moment_arms.iter() {
            let _ = write!(out, "  {:>12.3}", f_max * r + 0.0);
        }
        match p.isometric {
            Some((f, _)) => {
                let _ = write!(out, "  {f:>10.2}");
                for r in p.moment_arms.iter() {
                    let _ = write!(out, "  {:>10.3}", f * r + 0.0);
                }
            }
            None => {
                let _ = write!(out, "  {:>10}", "—");
                for _ in 0..N {
                    let _ = write!(out, "  {:>10}", "—");
                }
            }
        }
        out.push('\n');
    }
    if !undefined.is_empty() {
        let _ = write!(
            out,
            "\n—: the path of {} is not longer than its tendon at this posture (no fibre \
             length, no force).\n",
            undefined.join(", ")
        );
    }
    out.push_str("Torques in N·m (N for prismatic joints), forces in N.\n");
    out
}

/// The ranges of `--range` (rad), one per joint.
fn ranges<const N: usize>(text: Option<&str>) -> Result<Vec<(f64, f64)>, Failure> {
    let full = (-std::f64::consts::PI, std::f64::consts::PI);
    let Some(text) = text else {
        return Ok(vec![full; N]);
    };
    let entries: Vec<&str> = text.split(',').collect();
    if entries.len() != N && entries.len() != 1 {
        return Err(Failure::input(format!(
            "--range: {} ranges for {N} joints; give LOW:HIGH for each joint or one for all",
            entries.len()
        )));
    }
    let mut out = Vec::with_capacity(N);
    for entry in &entries {
        let Some((lo, hi)) = entry.split_once(':') else {
            return Err(Failure::input(format!(
                "--range: `{entry}` is not LOW:HIGH (e.g. 0:135deg)"
            )));
        };
        let input = |e: units::ArgError| Failure::input(e.to_string());
        let lo = units::scalar("--range", lo, Measure::Angle).map_err(input)?;
        let hi = units::scalar("--range", hi, Measure::Angle).map_err(input)?;
        if lo >= hi {
            return Err(Failure::input(format!(
                "--range: `{entry}` is empty; LOW must be below HIGH"
            )));
        }
        out.push((lo, hi));
    }
    if out.len() == 1 {
        out = vec![out[0]; N];
    }
    Ok(out)
}

fn sweep<const N: usize>(
    muscles: &[armdyn_muscle::Muscle<MusclePath<N>>],
    tendon: Tendon,
    at: &SVector<f64, N>,
    args: &MusclesCommand,
    info: &ArmInfo,
) -> Result<String, Failure> {
    use std::fmt::Write as _;
    if !(2..=100_000).contains(&args.points) {
        return Err(Failure::input(format!(
            "--points: must be between 2 and 100000, got {}",
            args.points
        )));
    }
    let ranges = ranges::<N>(args.range.as_deref())?;
    let mut columns = vec!["joint".to_string()];
    columns.extend((1..=N).map(|j| format!("q{j}")));
    for p in ["l", "r", "tau_max", "F_iso", "tau_iso"] {
        columns.extend(muscles.iter().map(|m| format!("{p}_{}", m.name)));
    }
    let mut out = columns.join(",");
    out.push('\n');
    let mut undefined = 0usize;
    for (j, (lo, hi)) in ranges.iter().enumerate() {
        for k in 0..args.points {
            let mut q = *at;
            q[j] = lo + (hi - lo) * k as f64 / (args.points - 1) as f64;
            let postures: Vec<AtPosture<N>> =
                muscles.iter().map(|m| at_posture(m, tendon, &q)).collect();
            let _ = write!(out, "{}", j + 1);
            for v in q.iter() {
                let _ = write!(out, ",{v}");
            }
            let bad = postures
                .iter()
                .any(|p| !p.length.is_finite() || !p.moment_arms[j].is_finite());
            if bad {
                return Err(Failure::failed(format!(
                    "model `{}`: a muscle path is not finite at q = {:?}",
                    info.name,
                    q.as_slice()
                )));
            }
            for p in &postures {
                let _ = write!(out, ",{}", p.length);
            }
            for p in &postures {
                let _ = write!(out, ",{}", p.moment_arms[j]);
            }
            for (p, m) in postures.iter().zip(muscles) {
                let _ = write!(
                    out,
                    ",{}",
                    m.model.params().max_isometric_force * p.moment_arms[j] + 0.0
                );
            }
            for p in &postures {
                match p.isometric {
                    Some((f, _)) => {
                        let _ = write!(out, ",{f}");
                    }
                    None => {
                        undefined += 1;
                        out.push(',');
                    }
                }
            }
            for p in &postures {
                match p.isometric {
                    Some((f, _)) => {
                        let _ = write!(out, ",{}", f * p.moment_arms[j] + 0.0);
                    }
                    None => out.push(','),
                }
            }
            out.push('\n');
        }
    }
    if undefined > 0 {
        crate::rows::note(&format!(
            "{undefined} muscle postures have a path not longer than its tendon: their F_iso \
             and tau_iso cells are empty"
        ));
    }
    Ok(out)
}

/// Runs `armdyn muscles`.
pub fn table(args: MusclesCommand) -> Result<(), Failure> {
    if let Some(path) = args.output.as_deref() {
        output::check("-o", Some(path), &[])?;
        output::distinct(
            &[("-o", Some(path))],
            &[("the model", output::model_file(&args.model))],
        )?;
    }
    let loaded = load(&args.model, "`armdyn muscles`")?;
    let output = args.output.clone();
    let text = with_muscle_arm(&loaded, Table { args })?;
    output::emit(output.as_deref(), &text)
}

/// `armdyn inverse MODEL --motion FILE --muscles`.
struct InverseMuscles {
    args: crate::inverse::InverseCommand,
}

/// The `--exponent` of static optimization: a number in `(1, 100]`.
fn exponent(text: &str) -> Result<f64, Failure> {
    match text.trim().parse::<f64>() {
        Ok(p) if p.is_finite() && p > 1.0 && p <= 100.0 => Ok(p),
        _ => Err(Failure::input(format!(
            "--exponent {text:?}: the exponent p of Σ aᵖ must be a number in (1, 100] (p = 1 \
             has no unique solution; OpenSim's default is 2)"
        ))),
    }
}

/// A reserve torque that counts as needed: above 1 % of the joint's required torque and
/// 10⁻³ N·m.
fn reserve_needed(reserve: f64, required: f64) -> bool {
    reserve.abs() > 0.01 * required.abs() && reserve.abs() > 1e-3
}

impl MuscleTask for InverseMuscles {
    type Output = ();

    fn run<A, const D: usize, const N: usize, const K: usize, const MR: usize, const ME: usize>(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy,
    {
        self.run_padded::<A, D, N, K, MR, ME>(arm, tendon, info, K)
    }

    fn run_padded<
        A,
        const D: usize,
        const N: usize,
        const K: usize,
        const MR: usize,
        const ME: usize,
    >(
        self,
        arm: MuscleDrivenArm<A, MusclePath<N>, N, K>,
        tendon: Tendon,
        info: &ArmInfo,
        count: usize,
    ) -> Result<(), Failure>
    where
        A: ArmDerivatives<f64, N> + HandKinematics<f64, N, D> + armdyn_plan::MotionArm<N, D> + Copy,
    {
        use armdyn_muscle::StaticOptimization;
        let args = &self.args;
        let Some(path) = args.motion.as_deref() else {
            return Err(Failure::input(
                "--muscles: give the motion with --motion FILE",
            ));
        };
        if args.plan.given() || args.out.t_end.is_some() || args.out.dt.is_some() {
            return Err(Failure::input(
                "--motion: the activations of a recorded motion are found at its own rows; plan \
                 options, --dt and --t-end apply to planned motions",
            ));
        }
        let reserve = match &args.reserve {
            Some(text) => units::positive("--reserve", text, Measure::Torque)
                .map_err(|e| Failure::input(e.to_string()))?,
            None => 1.0,
        };
        let exponent = match &args.exponent {
            Some(text) => exponent(text)?,
            None => 2.0,
        };
        if let Some(m) = arm.muscles[..count]
            .iter()
            .find(|m| !m.model.affine_in_activation())
        {
            return Err(Failure::input(format!(
                "--muscles: static optimization needs muscles whose force is affine in the \
                 activation (family \"degroote2016\"); muscle {} of {} is \"thelen2003\"",
                m.name, info.name
            )));
        }
        if tendon == Tendon::Elastic {
            crate::rows::note(
                "static optimization takes the tendons as rigid (as OpenSim's does); the \
                 model's tendons are elastic",
            );
        }
        let rows =
            crate::inverse::recorded::<A, N, D>(&arm.skeleton, path, args.derivatives, info)?;
        let what = format!("static optimization of {}", info.name);
        let options = StaticOptimization {
            reserve_optimal_torque: reserve,
            exponent,
            ..StaticOptimization::default()
        };
        let names: Vec<&str> = arm.muscles[..count]
            .iter()
            .map(|m| m.name.as_str())
            .collect();
        let mut columns = vec!["t".to_string()];
        for p in ["q", "qd", "qdd", "tau"] {
            columns.extend((1..=N).map(|j| format!("{p}{j}")));
        }
        for p in ["a", "F"] {
            columns.extend(names.iter().map(|n| format!("{p}_{n}")));
        }
        for p in ["muscle_tau", "reserve"] {
            columns.extend((1..=N).map(|j| format!("{p}{j}")));
        }
        columns.push("cost".into());
        let mut text = columns.join(",");
        text.push('\n');
        let start = std::time::Instant::now();
        // Per joint: the largest reserve, its time, and the rows that needed one.
        let mut largest = [(0.0_f64, 0.0_f64); N];
        let mut needed = [0usize; N];
        let mut first_needed: [Option<f64>; N] = [None; N];
        let mut last_needed: [Option<f64>; N] = [None; N];
        let mut saturated = 0usize;
        let mut values = Vec::with_capacity(columns.len());
        for (r, s) in rows.iter().enumerate() {
            let solution = arm
                .static_optimization(&s.q, &s.qd, &s.tau, &options)
                .map_err(|e| {
                    Failure::failed(format!(
                        "{what}: row {} (t = {} s): {e}",
                        r + 1,
                        units::time(s.t)
                    ))
                })?;
            for j in 0..N {
                let u = solution.reserve_torque[j];
                if u.abs() > largest[j].0.abs() {
                    largest[j] = (u, s.t);
                }
                if reserve_needed(u, s.tau[j]) {
                    needed[j] += 1;
                    first_needed[j].get_or_insert(s.t);
                    last_needed[j] = Some(s.t);
                }
            }
            // (Padding muscles have no moment arm: the optimum leaves them at 0.)
            if solution.activations.iter().take(count).any(|a| *a >= 1.0) {
                saturated += 1;
            }
            values.clear();
            values.push(s.t);
            values.extend(s.q.iter().chain(&s.qd).chain(&s.qdd).chain(&s.tau));
            values.extend(&solution.activations.as_slice()[..count]);
            values.extend(&solution.forces.as_slice()[..count]);
            values.extend(
                solution
                    .muscle_torque
                    .iter()
                    .chain(&solution.reserve_torque),
            );
            values.push(solution.cost);
            if let Some(c) = values.iter().position(|v| !v.is_finite()) {
                return Err(Failure::failed(format!(
                    "{what}: row {} (t = {} s): {} = {} is not finite; nothing was written",
                    r + 1,
                    units::time(s.t),
                    columns[c],
                    values[c]
                )));
            }
            let line: Vec<String> = values.iter().map(|v| (v + 0.0).to_string()).collect();
            text.push_str(&line.join(","));
            text.push('\n');
        }
        let elapsed = start.elapsed();
        output::emit(args.out.output.as_deref(), &text)?;
        let mut report = format!(
            "{what}: {} rows of {} in {} s (least Σaᵖ + Σ|u|ᵖ with p = {}, reserves ρ = {} \
             N·m)",
            rows.len(),
            path.display(),
            units::wall(elapsed.as_secs_f64()),
            armdyn_model::human(exponent),
            armdyn_model::human(reserve)
        );
        for j in 0..N {
            let (u, t) = largest[j];
            match (first_needed[j], last_needed[j]) {
                (Some(first), Some(last)) => report.push_str(&format!(
                    "\n  joint {}: reserves needed in {} of {} rows (t = {} … {} s), largest {} \
                     N·m at t = {} s",
                    j + 1,
                    needed[j],
                    rows.len(),
                    units::time(first),
                    units::time(last),
                    units::sig(u),
                    units::time(t)
                )),
                _ => report.push_str(&format!(
                    "\n  joint {}: the muscles produce the torque (largest reserve {} N·m, \
                     within 1 % of the torque)",
                    j + 1,
                    units::sig(u)
                )),
            }
        }
        if saturated > 0 {
            report.push_str(&format!(
                "\n  {saturated} rows have a fully active muscle (a = 1)"
            ));
        }
        crate::rows::note(&report);
        Ok(())
    }
}

/// Runs `armdyn inverse MODEL --motion FILE --muscles`.
pub fn inverse(args: crate::inverse::InverseCommand) -> Result<(), Failure> {
    output::distinct(
        &[("-o", args.out.output.as_deref())],
        &[
            ("the model", output::model_file(&args.model)),
            ("--motion", args.motion.as_deref()),
        ],
    )?;
    let loaded = load(&args.model, "--muscles")?;
    with_muscle_arm(&loaded, InverseMuscles { args })
}
