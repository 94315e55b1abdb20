//! `armdyn`: derives the equations of motion of planar n-link arms symbolically and prints or
//! evaluates them.

mod codegen;
mod derive;
mod eval;
mod failure;
mod models;
mod shipped;

use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

const CONVENTIONS: &str = "\
Conventions: the arm is a planar serial chain moving in a vertical plane, with gravity g \
along −y. Angles are in radians; θ₁ is measured from the negative y-axis (hanging straight \
down is 0). With relative angles (the default) every further θᵢ is measured from link i−1; \
with absolute angles every θᵢ is measured from the negative y-axis. The equations are \
Q = M(q)·q̈ + C(q, q̇) + G(q) + D(q̇): mass matrix M, Coriolis and centrifugal terms C, \
gravity G and viscous joint damping D.";

#[derive(Parser)]
#[command(
    name = "armdyn",
    version,
    about = "Equations of motion of planar n-link arms, derived symbolically (Euler–Lagrange)",
    long_about = "Derives the equations of motion Q = M(q)·q̈ + C(q, q̇) + G(q) + D(q̇) of planar \
                  n-link arms symbolically (Euler–Lagrange, with the Symbolica computer-algebra \
                  system), prints them as text, LaTeX, a SymPy script or JSON, and evaluates \
                  them numerically.",
    after_long_help = CONVENTIONS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Derive a model's equations of motion and print them.
    #[command(
        long_about = "Derives the equations of motion Q = M(q)·q̈ + C(q, q̇) + G(q) + D(q̇) of \
                      a model and prints them: the generalized forces Q, the entries of the mass \
                      matrix M, the Coriolis and centrifugal vector C, the gravity vector G, the \
                      damping vector D (when a link has damping), the kinetic energy T and the \
                      potential energy U (zero when hanging straight down). Parameters stay \
                      symbolic (mᵢ mass, lᵢ length, rᵢ distance of the centre of mass from the \
                      proximal joint, Iᵢ inertia about the centre of mass, bᵢ damping, g \
                      gravity) unless --numeric is given. Without a Symbolica licence, \
                      Symbolica shows its licence banner; armdyn sends it to standard error so \
                      that standard output holds only the equations.",
        after_long_help = CONVENTIONS
    )]
    Derive {
        /// A model file (.toml) or the name of a shipped model (see `armdyn models`); an
        /// existing file wins over a name. Default: two_link, the lectures' two-link arm.
        #[arg(value_name = "MODEL")]
        model: Option<String>,
        /// Output format.
        #[arg(long, short, value_enum, default_value_t = Format::Unicode)]
        format: Format,
        /// Substitute the model's parameter values into the equations (JSON output always
        /// stays symbolic and lists the values).
        #[arg(long, short)]
        numeric: bool,
    },
    /// Evaluate M, C, G, D and τ at states read as JSON lines from stdin.
    #[command(
        long_about = "Derives the model's equations once, then reads one state per line from \
                      standard input as JSON, {\"q\": [...], \"qd\": [...], \"qdd\": [...]} (joint \
                      angles in rad, rates in rad/s, accelerations in rad/s², one entry per \
                      joint), and writes one JSON line per state: {\"M\": [[...]], \"C\": [...], \
                      \"G\": [...], \"damping\": [...], \"tau\": [...]}, with \
                      τ = M·q̈ + C + G + D in N·m and the model's parameter values. Numbers are \
                      written with full double precision (shortest round-trip form). Blank lines \
                      are skipped. A bad line is reported on stderr as `line N: ...` and the \
                      other lines are still answered; the exit status is then 1. Without a \
                      Symbolica licence, Symbolica shows its licence banner on standard error; \
                      standard output holds only the answers.",
        after_long_help = CONVENTIONS
    )]
    Eval {
        /// A model file (.toml) or the name of a shipped model (see `armdyn models`); an
        /// existing file wins over a name.
        #[arg(value_name = "MODEL")]
        model: String,
    },
    /// Write the generated Rust module of a model (what `arm_dynamics!` and the `generated`
    /// crate emit), for users who prefer checking code in.
    #[command(
        long_about = "Derives the model and writes formatted Rust source: a parameters struct \
                      (public fields, defaulting to the model's values), the arm type and its \
                      implementation of armdyn's ArmDynamics trait on nalgebra's fixed-size types \
                      — straight-line code with each sine and cosine computed once. The code \
                      depends on the runtime only (not on Symbolica). The same model gives \
                      byte-identical code on every run.",
        after_long_help = CONVENTIONS
    )]
    Codegen {
        /// A model file (.toml) or the name of a shipped model (see `armdyn models`).
        #[arg(value_name = "MODEL")]
        model: String,
        /// Write to this file instead of standard output.
        #[arg(long, short, value_name = "FILE")]
        output: Option<std::path::PathBuf>,
        /// The arm type's name (default: from the model file's name, e.g. two_link →
        /// TwoLinkArm).
        #[arg(long, value_name = "NAME")]
        type_name: Option<String>,
        /// Fold the model's parameter values into the code as constants instead of fields.
        #[arg(long)]
        constants: bool,
        /// Path of armdyn's runtime crate in the crate that uses the code.
        #[arg(long, value_name = "PATH", default_value = "::armdyn::runtime")]
        runtime_path: String,
    },
    /// List the shipped models: name, number of links, angle convention, description.
    Models,
}

/// Output formats of `armdyn derive`.
#[derive(Clone, Copy, ValueEnum)]
enum Format {
    /// The equations as the lectures print them, in Unicode.
    Unicode,
    /// A LaTeX `aligned` block.
    Latex,
    /// A Python script defining the SymPy symbols and M, C, G, D, T, U and Q.
    Sympy,
    /// One JSON object: symbols, parameters with their values, and every expression as a
    /// SymPy-syntax string.
    Json,
}

impl From<Format> for armdyn_symbolic::equations::Format {
    fn from(f: Format) -> Self {
        use armdyn_symbolic::equations::Format as F;
        match f {
            Format::Unicode => F::Unicode,
            Format::Latex => F::Latex,
            Format::Sympy => F::Sympy,
            Format::Json => F::Json,
        }
    }
}

/// Lets a write to a closed pipe end the process quietly, as it does for other Unix tools
/// (`armdyn derive | head -1`). Rust ignores SIGPIPE by default, which turns such a write into
/// an error, and Symbolica prints its licence banner with `println!`, which panics on that
/// error.
#[cfg(unix)]
fn default_sigpipe() {
    // SAFETY: called first thing in `main`, before any other thread exists; restoring the
    // default disposition of SIGPIPE has no other effect on the process.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn default_sigpipe() {}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Derive {
            model,
            format,
            numeric,
        } => derive::run(model.as_deref(), format.into(), numeric),
        Command::Eval { model } => derive::dynamics(&model)
            .and_then(|d| eval::run(&d, std::io::stdin(), std::io::stdout())),
        Command::Codegen {
            model,
            output,
            type_name,
            constants,
            runtime_path,
        } => codegen::run(&codegen::Request {
            model: &model,
            output: output.as_deref(),
            type_name: type_name.as_deref(),
            constants,
            runtime_path: &runtime_path,
        }),
        Command::Models => models::run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => failure.report(),
    }
}
