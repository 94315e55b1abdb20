//! A model's arm for a command: the library picks it ([`armdyn::AnyArm`]: a planar model's
//! arm generated at build time for its structure, a spatial model's equations compiled at run
//! time with the runtime's reference chain beside them), the commands run on it. What is here
//! is the commands' side: what they know about the model besides the arm ([`ArmInfo`]), their
//! two visitor traits ([`Task`], [`SpatialTask`]) and the library's errors as theirs.

use armdyn::jit::select::SpatialArms;
use armdyn::jit::{ArmError, CompileError, CompiledArm};
use armdyn::{AnyArm, ArmVisitor, LoadError, LoadOptions, UrdfOption};
use armdyn_generated::select::{self, GeneratedArm};
use armdyn_model::{AnyModel, JointType, Model, SpatialModel};

use crate::compiled::Engine;
use crate::failure::Failure;

/// What a command knows about the model besides the arm.
#[derive(Debug, Clone)]
pub struct ArmInfo {
    /// The model's name.
    pub name: String,
    /// The movable joints of a spatial model (fixed joints merged), in order; empty for a
    /// planar model (revolute joints without limits).
    pub joints: Vec<JointInfo>,
}

impl ArmInfo {
    /// A spatial model's name and its movable joints (fixed joints merged).
    pub fn spatial(model: &SpatialModel) -> ArmInfo {
        ArmInfo {
            name: model.name.clone(),
            joints: model
                .merge_fixed()
                .joints
                .iter()
                .map(|j| JointInfo {
                    name: j.name.clone(),
                    prismatic: j.kind == JointType::Prismatic,
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                })
                .collect(),
        }
    }
}

/// What the motion commands know about one joint of a spatial model.
#[derive(Debug, Clone)]
pub struct JointInfo {
    /// The joint's name in the model.
    pub name: String,
    /// Whether it slides (coordinate in m) rather than turns (rad).
    pub prismatic: bool,
    /// Its position limits, if given.
    pub lower: Option<f64>,
    /// Its upper position limit, if given.
    pub upper: Option<f64>,
}

/// A command run on an arm of any size: called once, with the arm built from the model.
pub trait Task {
    /// What the command returns.
    type Output;
    /// Runs the command on `arm`, an `N`-link arm with the model's values.
    fn run<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<Self::Output, Failure>
    where
        A: GeneratedArm<N>;

    /// [`Task::run`] for an arm that also has the generated derivatives (`ArmDerivatives`: up
    /// to 6 links). Commands that can use them (the implicit integrator's Jacobian) override
    /// this; by default it is `run`.
    fn run_with_derivatives<A, const N: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<Self::Output, Failure>
    where
        Self: Sized,
        A: select::DerivativeArm<N>,
    {
        self.run(arm, info)
    }
}

/// [`Task`]'s visitor: a planar model's generated arm.
struct Visit<'a, T> {
    task: T,
    info: &'a ArmInfo,
}

impl<T: Task> ArmVisitor<'_> for Visit<'_, T> {
    type Output = Result<T::Output, Failure>;

    fn planar<A, const N: usize>(self, arm: A) -> Self::Output
    where
        A: GeneratedArm<N>,
    {
        self.task.run::<A, N>(arm, self.info)
    }

    fn planar_with_derivatives<A, const N: usize>(self, arm: A) -> Self::Output
    where
        A: select::DerivativeArm<N>,
    {
        self.task.run_with_derivatives::<A, N>(arm, self.info)
    }

    fn spatial<const N: usize>(self, _: SpatialArms<'_, N>) -> Self::Output {
        Err(Failure::failed(
            "internal error: a planar model was given a spatial arm",
        ))
    }
}

/// Runs `task` on the generated arm with the structure of `model` ([`AnyArm::visit`]).
///
/// # Errors
/// An input error for a structure no generated arm has (absolute angles with other than 2
/// links, more than [`select::MAX_LINKS`] links, damping on other rates), else the task's
/// error.
pub fn with_arm<T: Task>(model: &Model, origin: &str, task: T) -> Result<T::Output, Failure> {
    let info = ArmInfo {
        name: model.name.clone(),
        joints: Vec::new(),
    };
    let refuse = |e| refused(origin, &model.name, e);
    let arm = AnyArm::new(
        AnyModel::Planar(model.clone()),
        &LoadOptions::default(),
        armdyn::Engine::Compiled,
    )
    .map_err(refuse)?;
    arm.visit(Visit { task, info: &info })
        .unwrap_or_else(|e| Err(refuse(e)))
}

/// A command's failure for the library's refusal of a model (`model` names it, `origin` is
/// where it came from): the model's problems as they are; a model too large to compile, an
/// unknown name or a structure no arm runs as input errors naming it; mismatched code or
/// parameters as internal errors.
pub fn refused(origin: &str, model: &str, e: LoadError) -> Failure {
    match e {
        LoadError::Model(e) => {
            let urdf = std::path::Path::new(origin)
                .extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("urdf"));
            if urdf {
                crate::spatial::urdf_failure(e)
            } else {
                Failure::model(e)
            }
        }
        LoadError::NotUrdf { name, option } => Failure::input(match option {
            UrdfOption::Root | UrdfOption::Tip => format!(
                "--root and --tip select a chain of a URDF file; `{name}` is not a .urdf file"
            ),
            _ => format!(
                "--side-branches and --lock apply to a URDF file's chain; `{name}` is not a \
                 .urdf file"
            ),
        }),
        e @ LoadError::Unknown { .. } => Failure::input(e.to_string()),
        LoadError::Compile(
            e @ (ArmError::Derive(_) | ArmError::Compile(CompileError::TooLarge { .. })),
        ) => Failure::input(format!("{origin}: model `{model}`: {e}")),
        LoadError::Compile(e) => Failure::failed(format!(
            "{origin}: model `{model}` could not be compiled: {e}"
        )),
        LoadError::Spatial(e) if e.is_internal() => Failure::failed(format!("internal error: {e}")),
        LoadError::Planar(e) if e.is_internal() => Failure::failed(e.to_string()),
        e @ (LoadError::Spatial(_) | LoadError::Planar(_)) => {
            Failure::input(format!("{origin}: {e}"))
        }
        e => Failure::failed(format!("internal error: {e}")),
    }
}

/// A command run on a spatial chain of any size: called once, with the model's equations
/// compiled to native code and the numeric reference chain beside them.
pub trait SpatialTask {
    /// What the command returns.
    type Output;
    /// The implementation the command runs on (the compiled one unless it says otherwise).
    fn engine(&self) -> Engine {
        Engine::Compiled
    }
    /// Whether the command calls the compiled `∂τ/∂q`, `∂τ/∂q̇` (`ArmDerivatives`).
    fn derivatives(&self) -> bool {
        false
    }
    /// Runs the command on `arms`, an `N`-joint spatial chain with the model's values.
    fn run_spatial<const N: usize>(
        self,
        arms: SpatialArms<'static, N>,
        info: &ArmInfo,
    ) -> Result<Self::Output, Failure>;
}

/// The compiled arm of `arms`.
///
/// # Errors
/// An internal error if the command asked for the reference engine.
pub fn compiled<const N: usize>(
    arms: &SpatialArms<'static, N>,
) -> Result<CompiledArm<'static, N>, Failure> {
    arms.compiled
        .ok_or_else(|| Failure::failed("internal error: the spatial chain was not compiled"))
}

/// [`SpatialTask`]'s visitor: a spatial chain's arms.
struct SpatialVisit<'a, T> {
    task: T,
    info: &'a ArmInfo,
}

impl<T: SpatialTask> ArmVisitor<'static> for SpatialVisit<'_, T> {
    type Output = Result<T::Output, Failure>;

    fn planar<A, const N: usize>(self, _: A) -> Self::Output
    where
        A: GeneratedArm<N>,
    {
        Err(Failure::failed(
            "internal error: a spatial model was given a planar arm",
        ))
    }

    fn spatial<const N: usize>(self, arms: SpatialArms<'static, N>) -> Self::Output {
        self.task.run_spatial(arms, self.info)
    }
}

/// Runs `task` on the compiled equations (unless it asks for the reference engine) and the
/// numeric chain of `model`, at its number of movable joints (1 to
/// [`armdyn::jit::MAX_JOINTS`]): [`AnyArm::new`] and [`AnyArm::visit`]. The compiled code is
/// kept for the rest of the process (a command runs one model).
///
/// # Errors
/// An input error for a chain with more joints (before anything is compiled), one too large
/// to compile or a value the chain refuses, else the task's error.
pub fn with_spatial_arm<T: SpatialTask>(
    model: &SpatialModel,
    origin: &str,
    task: T,
) -> Result<T::Output, Failure> {
    let info = ArmInfo::spatial(model);
    let arm = load_spatial(model, origin, task.derivatives(), task.engine())?;
    arm.visit(SpatialVisit { task, info: &info })
        .unwrap_or_else(|e| Err(refused(origin, &model.name, e)))
}

/// `model` loaded for `engine` (compiled, with its derivatives when `derivatives`, or the
/// reference chain alone) and kept for the rest of the process (a command runs one model).
///
/// # Errors
/// The library's refusal of the model (too many joints, too large to compile), located.
pub fn load_spatial(
    model: &SpatialModel,
    origin: &str,
    derivatives: bool,
    engine: Engine,
) -> Result<&'static AnyArm, Failure> {
    let options = LoadOptions {
        derivatives,
        ..LoadOptions::default()
    };
    let arm = AnyArm::new(AnyModel::Spatial(model.clone()), &options, engine.into())
        .map_err(|e| refused(origin, &model.name, e))?;
    Ok(Box::leak(Box::new(arm)))
}

/// Where a `MODEL` argument's model comes from, for messages: the file, or the shipped model.
pub fn origin(arg: &str) -> String {
    if std::path::Path::new(arg).exists() {
        arg.to_string()
    } else {
        format!("models/{arg}.toml")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armdyn_generated::select::{MAX_LINKS, params};
    use armdyn_generated::{OneLinkArmParams, TwoLinkArmParams};
    use armdyn_runtime::PlanarArm;
    use armdyn_runtime::nalgebra::SVector;
    use armdyn_symbolic::Symbols;

    struct Energy(Vec<f64>, Vec<f64>);

    impl Task for Energy {
        type Output = (f64, usize);
        fn run<A, const N: usize>(self, arm: A, _: &ArmInfo) -> Result<(f64, usize), Failure>
        where
            A: PlanarArm<f64, N> + Copy + 'static,
        {
            let q = SVector::<f64, N>::from_iterator(self.0);
            let qd = SVector::<f64, N>::from_iterator(self.1);
            Ok((arm.total_energy(&q, &qd), N))
        }
    }

    #[test]
    fn a_model_runs_on_the_arm_of_its_structure_with_its_values() {
        let src = "angles = \"relative\"\ngravity = 3.0\n[[links]]\nmass = 2.0\nlength = 1.5\n\
                   com = 0.5\ninertia = 0.1\n";
        let model = Model::from_toml_str(src, "pendulum.toml").unwrap();
        let (e, n) = with_arm(&model, "pendulum.toml", Energy(vec![0.3], vec![2.0])).unwrap();
        assert_eq!(n, 1);
        // U = m g r (1 − cos q), T = ½ (I + m r²) q̇².
        let want = 2.0 * 3.0 * 0.5 * (1.0 - 0.3f64.cos()) + 0.5 * (0.1 + 2.0 * 0.25) * 4.0;
        assert!((e - want).abs() < 1e-12, "{e} vs {want}");
    }

    #[test]
    fn every_generated_arm_takes_the_symbol_table_names() {
        // The Symbols table and each generated `NAMES` must agree, or a model would not run.
        let link = "[[links]]\nmass = 2.0\nlength = 1.5\ncom = 0.5\ninertia = 0.1\n";
        for n in 1..=MAX_LINKS {
            let model = Model::from_toml_str(&link.repeat(n), "chain.toml").unwrap();
            let (_, dof) = with_arm(&model, "chain.toml", Energy(vec![0.0; n], vec![0.0; n]))
                .unwrap_or_else(|e| panic!("{n} links: {e:?}"));
            assert_eq!(dof, n);
        }
        let pendulum = crate::shipped::load("double_pendulum").unwrap();
        let (e, dof) = with_arm(&pendulum, "dp", Energy(vec![0.0; 2], vec![1.0, 0.0])).unwrap();
        assert_eq!(dof, 2);
        assert!(e.is_finite() && e > 0.0);
    }

    #[test]
    fn the_library_names_the_parameters_as_the_symbol_table_does() {
        // The generated arms take the symbol table's names; the library builds them from
        // typed parameters.
        let link = "[[links]]\nmass = 2.0\nlength = 1.5\ncom = 0.5\ninertia = 0.1\n";
        for n in 1..=MAX_LINKS {
            let model = Model::from_toml_str(&link.repeat(n), "chain.toml").unwrap();
            let typed: Vec<(String, f64)> = select::parameters(&model)
                .into_iter()
                .map(|(p, v)| (p.name(), v))
                .collect();
            assert_eq!(typed, Symbols::new(&model).named_values(), "{n} links");
        }
    }

    #[test]
    fn a_parameter_list_that_does_not_match_is_an_internal_error() {
        let model = Model::from_toml_str(
            "[[links]]\nmass = 2.0\nlength = 1.5\ncom = 0.5\ninertia = 0.1\n",
            "a.toml",
        )
        .unwrap();
        // A one-link model's values do not fill the two-link arm's parameters.
        let e = params(&model, TwoLinkArmParams::<f64>::from_values).unwrap_err();
        assert!(e.is_internal(), "{e}");
        let select::SelectError::Parameters { model: name, error } = &e else {
            panic!("{e:?}");
        };
        assert_eq!(name, &model.name);
        assert_eq!(
            error,
            &armdyn_runtime::ParamsError::Missing {
                parameter: armdyn_runtime::params::Parameter::mass(1),
            },
            "{e}"
        );
        let one = params(&model, OneLinkArmParams::<f64>::from_values).unwrap();
        assert_eq!(one.to_array(), [9.81, 2.0, 1.5, 0.5, 0.1, 0.0]);
    }
}
