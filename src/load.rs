//! [`load`]: a model by file or shipped name, its equations compiled to native code at run time.

use std::path::Path;

use armdyn_jit::{ArmError, ArmOptions, CompileOptions, CompiledArm, CompiledSpatial, Functions};
use armdyn_model::urdf::{Selection, SideBranches};
use armdyn_model::{AnyModel, ModelError, Problem, SpatialModel};
use armdyn_spatial::{Parameter, SpatialDynamics};

/// The shipped models (`models/*.toml`), by name.
pub const SHIPPED: [(&str, &str); 11] = [
    ("one_link", include_str!("../models/one_link.toml")),
    ("two_link", include_str!("../models/two_link.toml")),
    ("three_link", include_str!("../models/three_link.toml")),
    (
        "double_pendulum",
        include_str!("../models/double_pendulum.toml"),
    ),
    ("uno_1989", include_str!("../models/uno_1989.toml")),
    ("arm26", include_str!("../models/arm26.toml")),
    ("arm26_paths", include_str!("../models/arm26_paths.toml")),
    ("human_arm", include_str!("../models/human_arm.toml")),
    ("scara", include_str!("../models/scara.toml")),
    ("puma560", include_str!("../models/puma560.toml")),
    ("ur5", include_str!("../models/ur5.toml")),
];

/// Options of [`load`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// A URDF file's base link (default: the link that is no joint's child).
    pub root: Option<String>,
    /// A URDF file's last link (default: the unique leaf below the root; a branching tree
    /// needs it).
    pub tip: Option<String>,
    /// What becomes of a URDF file's movable subtrees off the chain (default: locked at 0, or
    /// at [`LoadOptions::locked_at`], and merged as payload).
    pub side_branches: Option<SideBranches>,
    /// Positions (rad or m) at which named joints off a URDF file's chain are locked instead
    /// of 0.
    pub locked_at: Vec<(String, f64)>,
    /// Also compile `∂τ/∂q`, `∂τ/∂q̇` ([`ArmDerivatives`](crate::runtime::ArmDerivatives)).
    pub derivatives: bool,
    /// The compiler's node limit and optimization level.
    pub compile: CompileOptions,
    /// The functions compiled before [`load`] returns; every other one is compiled on its
    /// first call (default: none, so a run compiles only what it calls; `Functions::ALL`
    /// compiles everything up front). See [`jit::Functions`](crate::jit::Functions).
    pub eager: Functions,
}

/// Why [`load`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// Neither a file nor a shipped model.
    #[error(
        "`{name}` is neither a model file nor a shipped model; shipped models: {}",
        SHIPPED.map(|(n, _)| n).join(", ")
    )]
    Unknown {
        /// What was asked for.
        name: String,
    },
    /// An option that selects a URDF file's chain, given for another kind of model.
    #[error("{option} selects a URDF file's chain; `{name}` is not a .urdf file")]
    NotUrdf {
        /// What was asked for.
        name: String,
        /// The first such option given.
        option: UrdfOption,
    },
    /// The model file is unreadable or invalid (every problem, with its line and column).
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The equations could not be derived or compiled (too large, with the estimate).
    #[error("{0}")]
    Compile(#[from] ArmError),
    /// A spatial chain no arm runs (no or more than [`jit::MAX_JOINTS`](crate::jit::MAX_JOINTS)
    /// movable joints, a value the reference chain refuses).
    #[error("{0}")]
    Spatial(#[from] armdyn_jit::select::SelectError),
    /// A planar model of a structure no generated arm has.
    #[cfg(feature = "arms")]
    #[error("{0}")]
    Planar(#[from] armdyn_generated::select::SelectError),
}

/// The [`LoadOptions`] that apply to URDF files only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UrdfOption {
    /// [`LoadOptions::root`].
    Root,
    /// [`LoadOptions::tip`].
    Tip,
    /// [`LoadOptions::side_branches`].
    SideBranches,
    /// [`LoadOptions::locked_at`].
    Lock,
}

impl std::fmt::Display for UrdfOption {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            UrdfOption::Root => "the root link",
            UrdfOption::Tip => "the tip link",
            UrdfOption::SideBranches => "the treatment of side branches",
            UrdfOption::Lock => "a locked joint position",
        })
    }
}

impl LoadOptions {
    /// The first option given that applies to URDF files only.
    fn urdf_option(&self) -> Option<UrdfOption> {
        [
            (self.root.is_some(), UrdfOption::Root),
            (self.tip.is_some(), UrdfOption::Tip),
            (self.side_branches.is_some(), UrdfOption::SideBranches),
            (!self.locked_at.is_empty(), UrdfOption::Lock),
        ]
        .into_iter()
        .find_map(|(given, option)| given.then_some(option))
    }

    /// The chain of a URDF file these options select.
    fn selection(&self) -> Selection {
        Selection {
            root: self.root.clone(),
            tip: self.tip.clone(),
            side_branches: self.side_branches.unwrap_or_default(),
            locked_at: self.locked_at.clone(),
        }
    }
}

/// A model as [`read`] found it, before anything is derived or compiled.
#[derive(Clone, Debug)]
pub struct Read {
    /// The model: planar, or spatial (a URDF file's chain, a `[[joints]]` or DH model file).
    pub model: AnyModel,
    /// Where it came from, for messages: the path given, or `models/NAME.toml` for a shipped
    /// model.
    pub origin: String,
    /// The URDF importer's remarks (side branches merged or dropped, joints locked), located;
    /// empty for other models.
    pub notes: Vec<Problem>,
}

impl Read {
    /// The notes as lines `origin:line:column: note: message`, for a program to print.
    pub fn notes_text(&self) -> String {
        armdyn_model::Loaded {
            model: (),
            notes: self.notes.clone(),
        }
        .notes_text(&self.origin)
    }
}

/// Reads the model `name_or_path` names, without deriving or compiling anything: a `.urdf`
/// file (the chain [`LoadOptions::root`], [`LoadOptions::tip`],
/// [`LoadOptions::side_branches`] and [`LoadOptions::locked_at`] select), a model file of
/// either kind, or a shipped model's name ([`SHIPPED`]). A file of that name wins over a
/// shipped model.
///
/// # Errors
/// [`LoadError::Unknown`] for neither a file nor a shipped name, [`LoadError::NotUrdf`] for a
/// URDF option given with another model, [`LoadError::Model`] with every problem of the file.
pub fn read(name_or_path: &str, options: &LoadOptions) -> Result<Read, LoadError> {
    let path = Path::new(name_or_path);
    let urdf = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    if urdf && path.is_file() {
        let imported = armdyn_model::urdf::import_file(path, &options.selection())?;
        return Ok(Read {
            model: AnyModel::Spatial(imported.model),
            origin: name_or_path.to_string(),
            notes: imported.notes,
        });
    }
    if let Some(option) = options.urdf_option() {
        return Err(LoadError::NotUrdf {
            name: name_or_path.to_string(),
            option,
        });
    }
    if path.exists() {
        return Ok(Read {
            model: AnyModel::from_file(path)?,
            origin: name_or_path.to_string(),
            notes: Vec::new(),
        });
    }
    let (name, source) = SHIPPED
        .iter()
        .find(|(n, _)| *n == name_or_path)
        .ok_or_else(|| LoadError::Unknown {
            name: name_or_path.to_string(),
        })?;
    let origin = format!("models/{name}.toml");
    Ok(Read {
        model: AnyModel::from_toml_str(source, &origin)?,
        origin,
        notes: Vec::new(),
    })
}

/// A model loaded at run time: its equations compiled to native code, the model, its
/// parameters and the derived equations.
///
/// [`Arm::view`] gives the `N`-joint arm that implements the runtime's traits
/// ([`ArmDynamics`](crate::runtime::ArmDynamics), `HandKinematics<f64, N, 3>`,
/// [`TipPose`](crate::runtime::TipPose), and with [`LoadOptions::derivatives`]
/// [`ArmDerivatives`](crate::runtime::ArmDerivatives)), so the simulator, planners and
/// controllers take it as they take generated code. A planar model is loaded as the spatial
/// chain it is ([`SpatialModel::from_planar`]: axes z, gravity −y), with the same equations.
#[derive(Debug)]
pub struct Arm {
    model: SpatialModel,
    code: CompiledSpatial,
}

impl Arm {
    /// The model (fixed joints not yet merged).
    pub fn model(&self) -> &SpatialModel {
        &self.model
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.code.dof()
    }

    /// The symbolic parameters in the derivation's order: name (`m1`, `c2x`, `I3xy`, …), kind,
    /// joint, component and model value.
    pub fn parameters(&self) -> &[Parameter] {
        self.code.parameters()
    }

    /// The values the compiled code runs with, in [`Arm::parameters`]' order.
    pub fn values(&self) -> &[f64] {
        self.code.values()
    }

    /// Sets parameter `name` to `value` for the compiled code (no recompilation).
    ///
    /// # Errors
    /// An unknown name or a non-finite value.
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), LoadError> {
        Ok(self.code.set_parameter(name, value)?)
    }

    /// The derived equations, for the printers ([`spatial::to_unicode`](crate::spatial::to_unicode),
    /// LaTeX, SymPy, JSON) and operation counts.
    pub fn equations(&self) -> &SpatialDynamics {
        self.code.dynamics()
    }

    /// Compiles `functions` now (those not compiled yet), instead of at their first call.
    ///
    /// # Errors
    /// [`LoadError::Compile`] if the code generator fails (the functions then run on the
    /// interpreter of their equations).
    pub fn compile(&self, functions: Functions) -> Result<(), LoadError> {
        Ok(self.code.compile(functions)?)
    }

    /// The compiled functions.
    pub fn compiled(&self) -> &CompiledSpatial {
        &self.code
    }

    /// The `N`-joint arm.
    ///
    /// # Errors
    /// [`LoadError::Compile`] with [`ArmError::Dimension`] if the model does not have `N`
    /// movable joints.
    pub fn view<const N: usize>(&self) -> Result<CompiledArm<'_, N>, LoadError> {
        Ok(self.code.arm::<N>()?)
    }
}

/// Loads a model and compiles its equations: `name_or_path` is a `.urdf` file (its chain as
/// the options select), a model file (planar `[[links]]`, spatial `[[joints]]` or a DH table),
/// or the name of a shipped model ([`SHIPPED`]: `ur5`, `two_link`, …), as [`read`] reads it; a
/// planar model is compiled as its spatial chain. A file of that name wins over a shipped
/// model.
///
/// # Errors
/// [`LoadError`]: an unknown name, a URDF option for another model, a model file's problems
/// (all of them, located), or a model the compiler refuses (over [`CompileOptions::max_nodes`], with the estimated time).
///
/// # Example
///
/// The crate's documentation loads a URDF with it, evaluates τ, simulates a second and prints
/// M.
pub fn load(name_or_path: &str, options: &LoadOptions) -> Result<Arm, LoadError> {
    load_model(read(name_or_path, options)?.model.to_spatial(), options)
}

/// Compiles the equations of a model already read (a URDF import, a model file, a chain built
/// in code; a planar model as [`SpatialModel::from_planar`] gives it): [`load`] without the
/// reading. [`LoadOptions::root`], [`LoadOptions::tip`] and [`LoadOptions::side_branches`]
/// select a URDF file's chain and do not apply here.
///
/// # Errors
/// [`LoadError::Compile`]: a model the derivation refuses or the compiler's limits.
pub fn load_model(model: SpatialModel, options: &LoadOptions) -> Result<Arm, LoadError> {
    let code = CompiledSpatial::new(
        &model,
        &ArmOptions {
            derivatives: options.derivatives,
            compile: options.compile,
            eager: options.eager,
        },
    )?;
    Ok(Arm { model, code })
}
