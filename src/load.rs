//! [`load`]: a model by file or shipped name, its equations compiled to native code at run time.

use std::path::Path;

use armdyn_jit::{ArmError, ArmOptions, CompileOptions, CompiledArm, CompiledSpatial, Functions};
use armdyn_model::urdf::{Selection, SideBranches};
use armdyn_model::{AnyModel, ModelError, SpatialModel};
use armdyn_spatial::{Parameter, SpatialDynamics};

/// The shipped models (`models/*.toml`), by name.
pub const SHIPPED: [(&str, &str); 9] = [
    ("one_link", include_str!("../models/one_link.toml")),
    ("two_link", include_str!("../models/two_link.toml")),
    ("three_link", include_str!("../models/three_link.toml")),
    (
        "double_pendulum",
        include_str!("../models/double_pendulum.toml"),
    ),
    ("uno_1989", include_str!("../models/uno_1989.toml")),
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
    /// What becomes of a URDF file's movable subtrees off the chain (default: locked at 0 and
    /// merged as payload).
    pub side_branches: SideBranches,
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
        "`{name}` is neither a model file nor a shipped model (shipped: {})",
        SHIPPED.map(|(n, _)| n).join(", ")
    )]
    Unknown {
        /// What was asked for.
        name: String,
    },
    /// The model file is unreadable or invalid (every problem, with its line and column).
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The equations could not be derived or compiled (too large, with the estimate).
    #[error("{0}")]
    Compile(#[from] ArmError),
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

/// Loads a model and compiles its equations: `name_or_path` is a `.urdf` file (with
/// [`LoadOptions::root`] and [`LoadOptions::tip`]), a model file (planar `[[links]]`, spatial
/// `[[joints]]` or a DH table), or the name of a shipped model ([`SHIPPED`]: `ur5`,
/// `two_link`, …). A file of that name wins over a shipped model.
///
/// # Errors
/// [`LoadError`]: an unknown name, a model file's problems (all of them, located), or a model
/// the compiler refuses (over [`CompileOptions::max_nodes`], with the estimated time).
///
/// # Example
///
/// ```
/// use armdyn::prelude::*;
/// use armdyn::sim::{Method, SimOptions, simulate};
/// use armdyn::{LoadOptions, load};
///
/// let options = LoadOptions { tip: Some("ee_link".into()), ..LoadOptions::default() };
/// let ur5 = load("crates/model/tests/data/ur5.urdf", &options)?;
/// assert_eq!(ur5.dof(), 6);
/// assert_eq!(ur5.parameters()[0].name, "g");
/// let arm = ur5.view::<6>()?;
///
/// // τ = M q̈ + C + G + D at a state.
/// let q = SVector::<f64, 6>::from([0.1, -0.8, 1.2, -0.3, 0.5, 0.0]);
/// let (qd, qdd) = (SVector::repeat(0.2), SVector::repeat(-0.5));
/// let tau = arm.inverse_dynamics(&q, &qd, &qdd);
/// let m = arm.mass_matrix(&q);
/// assert!((tau - (m * qdd + arm.bias_forces(&q, &qd))).amax() < 1e-9);
///
/// // A second of motion without torque, from rest.
/// let run = simulate(&arm, &ZeroTorque, &q, &SVector::zeros(), &SimOptions::new(
///     Method::dopri5(1e-8, 1e-8), 1.0, 0.01))?;
/// assert_eq!(run.samples.len(), 101);
/// let last = run.samples.last().unwrap();
/// // Energy is conserved (no damping in this URDF).
/// let e0 = arm.total_energy(&q, &SVector::zeros());
/// assert!((arm.total_energy(&last.q, &last.qd) - e0).abs() < 1e-5 * e0.abs().max(1.0));
///
/// println!("M(q) = {m:.4}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn load(name_or_path: &str, options: &LoadOptions) -> Result<Arm, LoadError> {
    let path = Path::new(name_or_path);
    let model = if path.exists() {
        let urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if urdf {
            let selection = Selection {
                root: options.root.clone(),
                tip: options.tip.clone(),
                side_branches: options.side_branches,
                ..Selection::default()
            };
            armdyn_model::urdf::import_file(path, &selection)?.model
        } else {
            AnyModel::from_file(path)?.to_spatial()
        }
    } else {
        let (name, source) = SHIPPED
            .iter()
            .find(|(n, _)| *n == name_or_path)
            .ok_or_else(|| LoadError::Unknown {
                name: name_or_path.to_string(),
            })?;
        AnyModel::from_toml_str(source, &format!("models/{name}.toml"))?.to_spatial()
    };
    load_model(model, options)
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
