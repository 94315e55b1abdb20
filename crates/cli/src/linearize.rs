//! `armdyn linearize`: the state-space linearization `δẋ ≈ A δx + B δτ` of a model's equations
//! of motion about a state, from the symbolic derivatives of its generalized forces.

use std::fmt::Write as _;

use armdyn_runtime::linearization::{self, LinearizationError, ModeKind, OperatingPoint};
use armdyn_runtime::nalgebra::{DMatrix, DVector};
use armdyn_symbolic::print::{Grouping, Printer, Syntax, subscript};

use crate::derive;
use crate::failure::Failure;
use crate::output;
use crate::units::{self, Quantity};

/// Arguments of `armdyn linearize`.
#[derive(clap::Args)]
pub struct LinearizeArgs {
    /// A model file (.toml) or the name of a shipped model. Default: two_link.
    #[arg(value_name = "MODEL")]
    model: Option<String>,
    /// The joint angles of the state, e.g. `180deg,0` (one value: every joint).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    at: String,
    /// The joint rates of the state (rad/s or deg/s).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    qd: String,
    /// The joint torques (N·m). Default: the torques that hold the state, τ = C + G + D
    /// (q̈ = 0), so that hanging (q = 0) and fully inverted (q₁ = 180°) are equilibria.
    #[arg(long, allow_hyphen_values = true)]
    tau: Option<String>,
    /// Also print ∂τ/∂q and ∂τ/∂q̇ as expressions.
    #[arg(long)]
    symbolic: bool,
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
    let model = crate::shipped::load(arg)?;
    let n = model.dof();
    let q =
        units::vector("--at", &args.at, Quantity::Angle, n, "the model", true).map_err(input)?;
    let qd =
        units::vector("--qd", &args.qd, Quantity::Rate, n, "the model", true).map_err(input)?;
    let tau = match &args.tau {
        Some(text) => Some(
            units::vector("--tau", text, Quantity::Torque, n, "the model", true).map_err(input)?,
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

    let list = |v: &[f64], unit: &str| {
        v.iter()
            .map(|x| format!("{}{unit}", human(*x, 6)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let degrees: Vec<f64> = q.iter().map(|x| x.to_degrees()).collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Linearization of `{}` about q = [{}] ([{}]), q̇ = [{}] rad/s, τ = [{}] N·m{}",
        dynamics.model.name,
        list(&q, ""),
        list(&degrees, "°"),
        list(&qd, ""),
        list(&tau, ""),
        if args.tau.is_none() {
            " (holds the state)"
        } else {
            ""
        }
    );
    let _ = writeln!(out, "q̈ = [{}] rad/s²\n", list(&qdd, ""));
    let state: Vec<String> = (1..=n)
        .map(|j| format!("q{j}"))
        .chain((1..=n).map(|j| format!("qd{j}")))
        .collect();
    let _ = writeln!(
        out,
        "δẋ = A δx + B δτ with x = ({}); A = [[0, I], [−M⁻¹ ∂τ/∂q, −M⁻¹ ∂τ/∂q̇]], B = [[0], [M⁻¹]]\n",
        state.join(", ")
    );
    matrix(&mut out, "∂τ/∂q", &dtau_dq);
    matrix(&mut out, "∂τ/∂q̇", &dtau_dqd);
    matrix(&mut out, "M", &m);
    matrix(&mut out, "A", &a);
    matrix(&mut out, "B", &b);

    let _ = writeln!(out, "\nEigenvalues of A:");
    for mode in &modes {
        let (re, im) = (mode.re, mode.im);
        let kind = match mode.kind {
            ModeKind::Unstable { rate } => format!(
                "unstable: grows as e^({}·t), doubling in {} s",
                human(rate, 4),
                human(mode.kind.doubling_time().unwrap_or(f64::NAN), 4)
            ),
            ModeKind::Oscillation { omega } => format!(
                "oscillation: ω = {} rad/s, period {} s",
                human(omega, 6),
                human(mode.kind.period().unwrap_or(f64::NAN), 6)
            ),
            ModeKind::Decaying { time_constant } => {
                format!("decaying, time constant {} s", human(time_constant, 4))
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
