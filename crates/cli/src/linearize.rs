//! `armdyn linearize`: the state-space linearization `δẋ ≈ A δx + B δτ` of a model's equations
//! of motion about a state, from the exact derivatives of its generalized forces: symbolic
//! for planar arms, the compiled derivatives of the Newton–Euler graph (`armdyn-jit`) for
//! spatial ones.

use std::fmt::Write as _;

use armdyn::jit::select::SpatialArms;
use armdyn_runtime::linearization::{self, LinearizationError, Mode, ModeKind, OperatingPoint};
use armdyn_runtime::nalgebra::{DMatrix, DVector, SMatrix, SVector};
use armdyn_runtime::{ArmDerivatives, ArmDynamics};
use armdyn_symbolic::print::{Grouping, Printer, Syntax, subscript};

use crate::arms::{self, ArmInfo, SpatialTask};
use crate::derive;
use crate::failure::Failure;
use crate::output;
use crate::spatial::{self, ChainArgs, Loaded};
use crate::units::{self, Measure};

/// Arguments of `armdyn linearize`.
#[derive(clap::Args)]
pub struct LinearizeArgs {
    /// A model file (.toml, planar or spatial; .urdf) or the name of a shipped model (see
    /// `armdyn models`). Default: two_link.
    #[arg(value_name = "MODEL")]
    model: Option<String>,
    /// The joint coordinates of the state, e.g. `180deg,0` (one value: every joint): angles in
    /// rad or deg, prismatic joints in m.
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    at: String,
    /// The joint rates of the state (rad/s or deg/s; m/s for prismatic joints).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    qd: String,
    /// The joint torques (N·m; forces in N for prismatic joints). Default: the torques that
    /// hold the state, τ = C + G + D (q̈ = 0), so that a state at rest is an equilibrium (for a
    /// planar arm: hanging, q = 0, and fully inverted, q₁ = 180°).
    #[arg(long, allow_hyphen_values = true)]
    tau: Option<String>,
    /// Also print ∂τ/∂q and ∂τ/∂q̇ as expressions (planar models).
    #[arg(long)]
    symbolic: bool,
    #[command(flatten)]
    chain: ChainArgs,
}

/// `x` with `digits` decimals (scientific notation for very large or small magnitudes),
/// `-0` printed as `0`.
fn human(x: f64, digits: usize) -> String {
    format!("{:.digits$}", armdyn_model::human(x + 0.0))
}

fn matrix(out: &mut String, name: &str, m: &DMatrix<f64>) {
    let cells: Vec<Vec<String>> = (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| human(m[(i, j)], 6)).collect())
        .collect();
    let width = cells.iter().flatten().map(String::len).max().unwrap_or(1);
    let _ = writeln!(out, "{name} =");
    for row in cells {
        let row: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        let _ = writeln!(out, "  [ {} ]", row.join("  "));
    }
}

/// Runs `armdyn linearize`: parses the arguments, derives the model (the only step that uses
/// Symbolica), and prints the linearization the runtime computes.
pub fn run(args: LinearizeArgs) -> Result<(), Failure> {
    let arg = args.model.as_deref().unwrap_or(crate::shipped::DEFAULT);
    let input = |e: units::ArgError| Failure::input(e.to_string());
    // Everything the user typed is checked before the derivation waits for the lock.
    output::check_stdout()?;
    let model = match spatial::load(arg, &args.chain)? {
        Loaded::Planar(model) => model,
        Loaded::Spatial(model) => {
            if args.symbolic {
                return Err(Failure::input(
                    "--symbolic prints the planar derivation's ∂τ/∂q and ∂τ/∂q̇; for a \
                     spatial chain, `armdyn derive` prints its equations",
                ));
            }
            return arms::with_spatial_arm(&model, &arms::origin(arg), Spatial(args));
        }
    };
    let n = model.dof();
    let q = units::vector("--at", &args.at, Measure::Angle, n, "the model", true).map_err(input)?;
    let qd = units::vector("--qd", &args.qd, Measure::Rate, n, "the model", true).map_err(input)?;
    let tau = match &args.tau {
        Some(text) => Some(
            units::vector("--tau", text, Measure::Torque, n, "the model", true).map_err(input)?,
        ),
        None => None,
    };
    let dynamics = derive::of_model(&model, derive::Limit::default())?;
    let cannot = |e: LinearizationError| {
        Failure::failed(format!(
            "cannot linearize `{}` at this state: {e}{}",
            model.name,
            if matches!(e, LinearizationError::NonFinite { .. }) {
                " (the state, the torques or the model's values are too large for \
                 double precision)"
            } else {
                ""
            }
        ))
    };
    let zero = vec![0.0; n];
    let at_rest = dynamics
        .evaluate(&q, &qd, &zero)
        .map_err(|e| Failure::failed(e.to_string()))?;
    let bias = at_rest.tau.clone();
    let tau = tau.unwrap_or_else(|| bias.clone());
    let m = DMatrix::from_fn(n, n, |i, j| at_rest.mass_matrix[i][j]);
    let point = OperatingPoint::new(
        &m,
        &DVector::from_column_slice(&bias),
        &DVector::from_column_slice(&tau),
    )
    .map_err(cannot)?;
    let qdd: Vec<f64> = point.qdd().iter().copied().collect();

    // ∂τ/∂q and ∂τ/∂q̇ at (q, q̇, q̈); the runtime forms A and B with the factor of M.
    let (by_q, by_qd) = dynamics.force_derivatives();
    let vars = dynamics.symbols.state_values(&qd, &qdd);
    let eval = |e: &[Vec<armdyn_symbolic::TrigPoly>]| {
        DMatrix::from_fn(n, n, |i, j| e[i][j].eval(&vars, &q))
    };
    let (dtau_dq, dtau_dqd) = (eval(&by_q), eval(&by_qd));
    let (a, b) = point.state_space(&dtau_dq, &dtau_dqd).map_err(cannot)?;
    let modes = linearization::modes(&a).map_err(cannot)?;
    let mut out = report(&Linearized {
        name: &dynamics.model.name,
        q: &q,
        qd: &qd,
        tau: &tau,
        held: args.tau.is_none(),
        prismatic: &vec![false; n],
        qdd: &qdd,
        dtau_dq: &dtau_dq,
        dtau_dqd: &dtau_dqd,
        m: &m,
        a: &a,
        b: &b,
        modes: &modes,
    });

    if args.symbolic {
        let printer = Printer::new(&dynamics.symbols, Syntax::Unicode);
        let _ = writeln!(out, "\nSymbolically (with q̈ kept as a variable):");
        for (name, entries) in [("q", &by_q), ("q̇", &by_qd)] {
            for (j, row) in entries.iter().enumerate() {
                for (k, e) in row.iter().enumerate() {
                    let _ = writeln!(
                        out,
                        "  ∂τ{}/∂{name}{} = {}",
                        subscript(j + 1),
                        subscript(k + 1),
                        printer.expr(e, Grouping::ByTrig)
                    );
                }
            }
        }
    }
    output::print(&out)
}

/// A linearization, for [`report`].
struct Linearized<'a> {
    name: &'a str,
    q: &'a [f64],
    qd: &'a [f64],
    tau: &'a [f64],
    /// Whether τ is the default, the torques that hold the state.
    held: bool,
    prismatic: &'a [bool],
    qdd: &'a [f64],
    dtau_dq: &'a DMatrix<f64>,
    dtau_dqd: &'a DMatrix<f64>,
    m: &'a DMatrix<f64>,
    a: &'a DMatrix<f64>,
    b: &'a DMatrix<f64>,
    modes: &'a [Mode],
}

/// The printed linearization: the state, q̈, ∂τ/∂q, ∂τ/∂q̇, M, A, B and the modes of A.
fn report(r: &Linearized<'_>) -> String {
    let list = |v: &[f64], unit: &str| {
        v.iter()
            .map(|x| format!("{}{unit}", human(*x, 6)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (q, qd, tau, qdd, n) = (r.q, r.qd, r.tau, r.qdd, r.q.len());
    let (dtau_dq, dtau_dqd, m, a, b, modes) = (r.dtau_dq, r.dtau_dqd, r.m, r.a, r.b, r.modes);
    let mut out = String::new();
    let held = if r.held { " (holds the state)" } else { "" };
    if r.prismatic.iter().any(|p| *p) {
        let _ = writeln!(
            out,
            "Linearization of `{}` about q = [{}] (rad, m for the prismatic joints {}), q̇ = [{}] \
             (rad/s, m/s), τ = [{}] (N·m, N){held}",
            r.name,
            list(q, ""),
            r.prismatic
                .iter()
                .enumerate()
                .filter(|(_, p)| **p)
                .map(|(j, _)| format!("q{}", j + 1))
                .collect::<Vec<_>>()
                .join(", "),
            list(qd, ""),
            list(tau, ""),
        );
    } else {
        let degrees: Vec<f64> = q.iter().map(|x| x.to_degrees()).collect();
        let _ = writeln!(
            out,
            "Linearization of `{}` about q = [{}] ([{}]), q̇ = [{}] rad/s, τ = [{}] N·m{held}",
            r.name,
            list(q, ""),
            list(&degrees, "°"),
            list(qd, ""),
            list(tau, ""),
        );
    }
    let _ = writeln!(out, "q̈ = [{}] rad/s²\n", list(qdd, ""));
    let state: Vec<String> = (1..=n)
        .map(|j| format!("q{j}"))
        .chain((1..=n).map(|j| format!("qd{j}")))
        .collect();
    let _ = writeln!(
        out,
        "δẋ = A δx + B δτ with x = ({}); A = [[0, I], [−M⁻¹ ∂τ/∂q, −M⁻¹ ∂τ/∂q̇]], B = [[0], [M⁻¹]]\n",
        state.join(", ")
    );
    matrix(&mut out, "∂τ/∂q", dtau_dq);
    matrix(&mut out, "∂τ/∂q̇", dtau_dqd);
    matrix(&mut out, "M", m);
    matrix(&mut out, "A", a);
    matrix(&mut out, "B", b);

    let _ = writeln!(out, "\nEigenvalues of A:");
    for mode in modes {
        let (re, im) = (mode.re, mode.im);
        let kind = match mode.kind {
            ModeKind::Unstable { rate } => format!(
                "unstable: grows as e^({}·t), doubling in {} s",
                human(rate, 4),
                units::seconds(mode.kind.doubling_time().unwrap_or(f64::NAN), 4)
            ),
            ModeKind::Oscillation { omega } => format!(
                "oscillation: ω = {} rad/s, period {} s",
                human(omega, 6),
                units::seconds(mode.kind.period().unwrap_or(f64::NAN), 6)
            ),
            ModeKind::Decaying { time_constant } => {
                format!(
                    "decaying, time constant {} s",
                    units::seconds(time_constant, 4)
                )
            }
            ModeKind::Neutral => "zero: neutral".to_string(),
        };
        let value = if im != 0.0 {
            format!(
                "{} {} {}i",
                human(re, 6),
                if im < 0.0 { "−" } else { "+" },
                human(im.abs(), 6)
            )
        } else {
            human(re, 6)
        };
        let _ = writeln!(out, "  λ = {value}  ({kind})");
    }
    let unstable = modes
        .iter()
        .filter(|m| matches!(m.kind, ModeKind::Unstable { .. }))
        .count();
    let _ = writeln!(
        out,
        "{}",
        if unstable > 0 {
            format!("The state is unstable ({unstable} eigenvalue(s) with positive real part).")
        } else {
            "No eigenvalue has a positive real part (stable or marginally stable).".to_string()
        }
    );

    out
}

/// `armdyn linearize` on a spatial chain.
struct Spatial(LinearizeArgs);

/// `∂τ/∂q` and `∂τ/∂q̇` of inverse dynamics at `(q, q̇, q̈)`, exact: the arm's derivatives
/// (the compiled Newton–Euler derivatives; dual numbers through the reference chain's RNEA
/// give the same to rounding).
pub fn spatial_derivatives<A: ArmDerivatives<f64, N>, const N: usize>(
    arm: &A,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let d = arm.inverse_dynamics_derivatives(q, qd, qdd);
    let dynamic = |m: &SMatrix<f64, N, N>| DMatrix::from_column_slice(N, N, m.as_slice());
    (dynamic(&d.dtau_dq), dynamic(&d.dtau_dqd))
}

/// The compiled arm with its derivatives.
impl SpatialTask for Spatial {
    type Output = ();

    fn derivatives(&self) -> bool {
        true
    }

    fn run_spatial<const N: usize>(
        self,
        arms: SpatialArms<'static, N>,
        info: &ArmInfo,
    ) -> Result<(), Failure> {
        let arm = arms::compiled(&arms)?;
        let args = self.0;
        let input = |e: units::ArgError| Failure::input(e.to_string());
        let what = format!("model `{}` ({N} joints)", info.name);
        let vector = |option: &str, text: &str, quantity| {
            units::vector(option, text, quantity, N, &what, true)
                .map(SVector::<f64, N>::from_iterator)
                .map_err(input)
        };
        let q = vector("--at", &args.at, Measure::Angle)?;
        let qd = vector("--qd", &args.qd, Measure::Rate)?;
        let bias = arm.bias_forces(&q, &qd);
        let tau = match &args.tau {
            Some(text) => vector("--tau", text, Measure::Torque)?,
            None => bias,
        };
        let cannot = |e: LinearizationError| {
            Failure::failed(format!(
                "cannot linearize `{}` at this state: {e}{}",
                info.name,
                if matches!(e, LinearizationError::NonFinite { .. }) {
                    " (the state, the torques or the model's values are too large for \
                     double precision)"
                } else {
                    ""
                }
            ))
        };
        let dynamic = |v: &SVector<f64, N>| DVector::from_column_slice(v.as_slice());
        let m = DMatrix::from_column_slice(N, N, arm.mass_matrix(&q).as_slice());
        let point = OperatingPoint::new(&m, &dynamic(&bias), &dynamic(&tau)).map_err(cannot)?;
        let qdd = SVector::<f64, N>::from_column_slice(point.qdd().as_slice());
        let (dtau_dq, dtau_dqd) = spatial_derivatives(&arm, &q, &qd, &qdd);
        let (a, b) = point.state_space(&dtau_dq, &dtau_dqd).map_err(cannot)?;
        let modes = linearization::modes(&a).map_err(cannot)?;
        let prismatic: Vec<bool> = info.joints.iter().map(|j| j.prismatic).collect();
        let out = report(&Linearized {
            name: &info.name,
            q: q.as_slice(),
            qd: qd.as_slice(),
            tau: tau.as_slice(),
            held: args.tau.is_none(),
            prismatic: &prismatic,
            qdd: qdd.as_slice(),
            dtau_dq: &dtau_dq,
            dtau_dqd: &dtau_dqd,
            m: &m,
            a: &a,
            b: &b,
            modes: &modes,
        });
        output::print(&out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armdyn::{LoadOptions, load};

    /// The shipped model's arm as `linearize` runs it: compiled, with its derivatives.
    fn compiled(name: &str) -> armdyn::Arm {
        let options = LoadOptions {
            derivatives: true,
            ..LoadOptions::default()
        };
        load(name, &options).unwrap()
    }

    /// The compiled ∂τ/∂q, ∂τ/∂q̇ against central differences of the compiled RNEA, and A
    /// against central differences of forward dynamics `ẋ = (q̇, FD(q, q̇, τ))` at fixed τ.
    fn check<const N: usize>(arm: &armdyn::Arm, q: [f64; N], qd: [f64; N]) {
        let arm = arm.view::<N>().unwrap();
        let (q, qd) = (SVector::from(q), SVector::from(qd));
        let tau = SVector::<f64, N>::from_fn(|i, _| 0.5 - 0.3 * i as f64);
        let qdd = arm.forward_dynamics(&q, &qd, &tau);
        let (by_q, by_qd) = spatial_derivatives(&arm, &q, &qd, &qdd);
        let h = 1e-6;
        let scale = 1.0 + by_q.amax().max(by_qd.amax());
        for k in 0..N {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == k { h } else { 0.0 });
            let dq = (arm.inverse_dynamics(&(q + e), &qd, &qdd)
                - arm.inverse_dynamics(&(q - e), &qd, &qdd))
                / (2.0 * h);
            let dqd = (arm.inverse_dynamics(&q, &(qd + e), &qdd)
                - arm.inverse_dynamics(&q, &(qd - e), &qdd))
                / (2.0 * h);
            for j in 0..N {
                assert!((by_q[(j, k)] - dq[j]).abs() < 1e-7 * scale, "∂τ{j}/∂q{k}");
                assert!((by_qd[(j, k)] - dqd[j]).abs() < 1e-7 * scale, "∂τ{j}/∂q̇{k}");
            }
        }
        let m = DMatrix::from_column_slice(N, N, arm.mass_matrix(&q).as_slice());
        let bias = arm.bias_forces(&q, &qd);
        let point = OperatingPoint::new(
            &m,
            &DVector::from_column_slice(bias.as_slice()),
            &DVector::from_column_slice(tau.as_slice()),
        )
        .unwrap();
        let (a, b) = point.state_space(&by_q, &by_qd).unwrap();
        let fd = |q: &SVector<f64, N>, qd: &SVector<f64, N>, tau: &SVector<f64, N>| {
            arm.forward_dynamics(q, qd, tau)
        };
        let a_scale = 1.0 + a.amax();
        // A larger step for the differences of forward dynamics: rounding in q̈ (large for the
        // light wrist links) divided by h would swamp a smaller one.
        let h = 1e-4;
        for k in 0..N {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == k { h } else { 0.0 });
            let by_q = (fd(&(q + e), &qd, &tau) - fd(&(q - e), &qd, &tau)) / (2.0 * h);
            let by_qd = (fd(&q, &(qd + e), &tau) - fd(&q, &(qd - e), &tau)) / (2.0 * h);
            let by_tau = (fd(&q, &qd, &(tau + e)) - fd(&q, &qd, &(tau - e))) / (2.0 * h);
            for j in 0..N {
                assert!(
                    (a[(N + j, k)] - by_q[j]).abs() < 1e-6 * a_scale,
                    "A q{j} q{k}: {} vs {} (scale {a_scale})",
                    a[(N + j, k)],
                    by_q[j]
                );
                assert!((a[(N + j, N + k)] - by_qd[j]).abs() < 1e-6 * a_scale);
                assert!((b[(N + j, k)] - by_tau[j]).abs() < 1e-6 * a_scale);
                assert_eq!(a[(j, N + k)], if j == k { 1.0 } else { 0.0 });
                assert_eq!(a[(j, k)], 0.0);
            }
        }
    }

    #[test]
    fn spatial_linearization_is_the_derivative_of_forward_dynamics() {
        check::<4>(
            &compiled("scara"),
            [0.3, -0.7, 0.1, 0.4],
            [1.0, -0.5, 0.2, 2.0],
        );
        check::<6>(
            &compiled("ur5"),
            [0.3, -1.2, 0.8, -0.4, 0.6, 0.2],
            [0.5, 0.5, -0.5, 1.0, 1.0, -1.0],
        );
        check::<4>(
            &compiled("human_arm"),
            [0.4, -0.3, 0.2, 0.9],
            [1.0, -0.5, 0.8, 1.5],
        );
    }
}
