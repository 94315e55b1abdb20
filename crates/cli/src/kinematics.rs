//! `armdyn kinematics`: forward kinematics, the hand Jacobian and its rate at a state, and the
//! inverse kinematics of a hand point.
//!
//! Angle conventions: armdyn measures θ₁ (and, with absolute angles, every θᵢ) from the
//! negative y-axis, link i pointing along `(sin φᵢ, −cos φᵢ)`; the neuromechanics lecture's
//! forward kinematics `Hx = l₁ cos θ₁ + l₂ cos(θ₁ + θ₂)`, `Hy = l₁ sin θ₁ + l₂ sin(θ₁ + θ₂)`
//! measures θ₁ from the positive x-axis, link i along `(cos φᵢ, sin φᵢ)`. The two differ by
//! a quarter turn in every absolute angle: `φ(from +x) = φ(from −y) − π/2`; relative joint
//! angles are the same in both.

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::fmt::Write as _;
use std::io::Write as _;

use armdyn::jit::select::SpatialArms;
use armdyn_model::AngleConvention;
use armdyn_plan::{DlsIk, Elbow, InverseKinematics, TwoLinkIk};
use armdyn_runtime::nalgebra::{SMatrix, SVector, Vector2};
use armdyn_runtime::{HandKinematics, PlanarArm};
use clap::{Args, ValueEnum};

use crate::arms::{self, ArmInfo, SpatialTask, Task};
use crate::failure::Failure;
use crate::plan::MotionArm;
use crate::simulate::joint_vector;
use crate::spatial::{self, ChainArgs, Loaded};
use crate::units::{self, Measure};

/// Where θ₁ is measured from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ConventionArg {
    /// armdyn's: from the negative y-axis (a planar arm hanging straight down is 0).
    Armdyn,
    /// The lecture's forward kinematics: from the positive x-axis (Hx = l₁ cos θ₁ + …).
    Lecture,
}

/// Output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum KinematicsFormat {
    /// Readable text.
    Text,
    /// One JSON object.
    Json,
}

/// Options of `armdyn kinematics`.
#[derive(Args, Debug, Clone)]
pub struct KinematicsCommand {
    /// A model file (.toml, planar or spatial; .urdf) or the name of a shipped model (see
    /// `armdyn models`).
    #[arg(value_name = "MODEL")]
    pub model: String,
    #[command(flatten)]
    pub chain: ChainArgs,
    /// The joint coordinates, one per joint: angles in radians (or degrees with `deg`), in the
    /// convention of --convention for planar models; prismatic joints in m.
    #[arg(long, value_name = "ANGLES", allow_hyphen_values = true)]
    pub at: String,
    /// The joint rates (rad/s or deg/s; m/s for prismatic joints): adds J̇ and the hand
    /// velocity J q̇.
    #[arg(long, value_name = "RATES", allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// A hand point in m (or cm, mm): its inverse kinematics. Planar models: x,y, both elbow
    /// branches for a two-link arm, damped least squares from --at for other arms. Spatial
    /// models: x,y,z, damped least squares from --at within the joint limits.
    #[arg(long, value_name = "X,Y[,Z]", allow_hyphen_values = true)]
    pub hand: Option<String>,
    /// Planar models: where θ₁ is measured from, for --at and the angles printed first (a
    /// spatial chain has only its model's convention).
    #[arg(long, value_enum, default_value_t = ConventionArg::Armdyn)]
    pub convention: ConventionArg,
    /// Output format.
    #[arg(long, short, value_enum, default_value_t = KinematicsFormat::Text)]
    pub format: KinematicsFormat,
}

/// `a` wrapped to `(−π, π]`.
fn wrap(a: f64) -> f64 {
    let w = a - TAU * ((a + PI) / TAU).floor();
    if w <= -PI { w + TAU } else { w }
}

/// The angles `q` (θ₁ from −y) measured from +x instead: a quarter turn off every absolute
/// angle, `θ₁` only for relative angles. `sign = −1` converts back.
fn turn<const N: usize>(
    q: &SVector<f64, N>,
    angles: AngleConvention,
    sign: f64,
) -> SVector<f64, N> {
    SVector::from_fn(|i, _| match (angles, i) {
        (AngleConvention::Relative, 0) | (AngleConvention::Absolute, _) => q[i] - sign * FRAC_PI_2,
        _ => q[i],
    })
}

/// One inverse-kinematics solution.
struct Solution<const N: usize> {
    label: &'static str,
    q: SVector<f64, N>,
    error: f64,
}

/// `q̇`, `J̇(q, q̇)` and the hand velocity `J q̇`.
struct Rate<const N: usize> {
    qd: SVector<f64, N>,
    jdot: Vec<Vec<f64>>,
    velocity: Vec<f64>,
}

/// The kinematics at a state, with the hand in 2-D (planar) or 3-D (spatial).
struct Report<const N: usize> {
    q: SVector<f64, N>,
    /// `(name, position)`: the base, the joints and the hand.
    points: Vec<(String, Vec<f64>)>,
    jacobian: Vec<Vec<f64>>,
    rate: Option<Rate<N>>,
    ik: Option<(Vec<f64>, &'static str, Vec<Solution<N>>)>,
}

struct Run {
    args: KinematicsCommand,
    angles: AngleConvention,
}

fn rows<const N: usize, const D: usize>(m: &SMatrix<f64, D, N>) -> Vec<Vec<f64>> {
    (0..D)
        .map(|i| (0..N).map(|j| m[(i, j)] + 0.0).collect())
        .collect()
}

fn coordinates<const D: usize>(p: &SVector<f64, D>) -> Vec<f64> {
    p.iter().map(|v| v + 0.0).collect()
}

/// `J` at `q` and, with `--qd`, `J̇`, `J q̇` of any arm.
fn rate<A: HandKinematics<f64, N, D>, const N: usize, const D: usize>(
    arm: &A,
    q: &SVector<f64, N>,
    qd: Option<SVector<f64, N>>,
) -> Option<Rate<N>> {
    qd.map(|qd| Rate {
        qd,
        jdot: rows(&arm.hand_jacobian_dot(q, &qd)),
        velocity: coordinates(&(arm.hand_jacobian(q) * qd)),
    })
}

impl Task for Run {
    type Output = ();

    fn run<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: PlanarArm<f64, N> + Copy + 'static,
    {
        let args = &self.args;
        let given = joint_vector::<N>("--at", Some(args.at.as_str()), Measure::Angle, info, false)?
            .expect("--at is given");
        let q = match args.convention {
            ConventionArg::Armdyn => given,
            ConventionArg::Lecture => turn(&given, self.angles, -1.0),
        };
        let mut points = vec![Vector2::zeros()];
        points.extend(arm.joint_positions(&q).iter().copied());
        let jacobian = rows(&arm.hand_jacobian(&q));
        let qd = joint_vector::<N>("--qd", args.qd.as_deref(), Measure::Rate, info, false)?;
        let rate = rate(&arm, &q, qd);
        let ik = match &args.hand {
            None => None,
            Some(text) => {
                let xy = units::vector(
                    "--hand",
                    text,
                    Measure::Length,
                    2,
                    "a hand point (x,y)",
                    false,
                )
                .map_err(|e| Failure::input(e.to_string()))?;
                let target = Vector2::new(xy[0], xy[1]);
                let ik_error =
                    |e: armdyn_plan::IkError| Failure::input(format!("--hand {text}: {e}"));
                let error = |q: &SVector<f64, N>| (arm.hand_position(q) - target).norm();
                let (method, solutions) = if N == 2 {
                    let solver = TwoLinkIk::new(
                        (points[1] - points[0]).norm(),
                        (points[2] - points[1]).norm(),
                    )
                    .map_err(ik_error)?;
                    let mut out = Vec::new();
                    for (label, elbow) in
                        [("elbow +", Elbow::Positive), ("elbow −", Elbow::Negative)]
                    {
                        let relative = solver.solve_branch(&target, elbow).map_err(ik_error)?;
                        let q = SVector::<f64, N>::from_fn(|i, _| match (self.angles, i) {
                            (AngleConvention::Absolute, 1) => wrap(relative[0] + relative[1]),
                            _ => relative[i],
                        });
                        out.push(Solution {
                            label,
                            error: error(&q),
                            q,
                        });
                    }
                    ("closed form, both elbow branches", out)
                } else {
                    let solver = DlsIk::new(arm).map_err(ik_error)?;
                    let solution = solver.solve(&target, &q).map_err(ik_error)?;
                    (
                        "damped least squares from --at",
                        vec![Solution {
                            label: "from --at",
                            error: error(&solution),
                            q: solution,
                        }],
                    )
                };
                Some((coordinates(&target), method, solutions))
            }
        };
        let count = points.len();
        let report = Report {
            q,
            points: points
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let name = if k == 0 {
                        "base".to_string()
                    } else if k == count - 1 {
                        "hand".to_string()
                    } else {
                        format!("joint {}", k + 1)
                    };
                    (name, coordinates(p))
                })
                .collect(),
            jacobian,
            rate,
            ik,
        };
        let kind = Kind::Planar {
            angles: self.angles,
            convention: args.convention,
        };
        let text = match args.format {
            KinematicsFormat::Text => text(&report, info, kind),
            KinematicsFormat::Json => json(&report, info, kind),
        };
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())
            .and_then(|()| out.flush())
            .map_err(Failure::output)
    }
}

/// A number for reading: six decimals, no `-0`.
fn num(v: f64) -> String {
    let s = format!("{:.6}", v + 0.0);
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0.000000".into()
    } else {
        s
    }
}

/// Angles wrapped into (−π, π].
fn wrapped<const N: usize>(q: &SVector<f64, N>) -> SVector<f64, N> {
    q.map(|a| {
        let w = a.rem_euclid(TAU);
        if w > PI { w - TAU } else { w }
    })
}

/// An angle in degrees for reading, four significant digits; below the resolution of
/// [`num`]'s radians (5·10⁻⁷ rad) it is `0`, so that roundoff such as 1.8e-14° reads `0°`.
fn degrees(a: f64) -> String {
    if a.abs() < 5e-7 {
        "0".into()
    } else {
        units::sig(a.to_degrees())
    }
}

fn angles_text<const N: usize>(q: &SVector<f64, N>) -> String {
    let deg: Vec<String> = q.iter().map(|a| format!("{}°", degrees(*a))).collect();
    let rad: Vec<String> = q.iter().map(|a| num(*a)).collect();
    format!("({}) = ({}) rad", deg.join(", "), rad.join(", "))
}

fn matrix_text(out: &mut String, m: &[Vec<f64>]) {
    let cells: Vec<Vec<String>> = m
        .iter()
        .map(|r| r.iter().map(|v| num(*v)).collect())
        .collect();
    let width = cells.iter().flatten().map(String::len).max().unwrap_or(1);
    for row in cells {
        let row: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        let _ = writeln!(out, "  [ {} ]", row.join("  "));
    }
}

/// What kind of arm a report is of.
#[derive(Clone, Copy)]
enum Kind<'a> {
    /// A planar arm: its angles are printed in both conventions.
    Planar {
        angles: AngleConvention,
        convention: ConventionArg,
    },
    /// A spatial chain: its joints (prismatic coordinates in m).
    Spatial { joints: &'a [arms::JointInfo] },
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Joint coordinates for reading: degrees and radians, metres for prismatic joints.
fn coordinates_text<const N: usize>(q: &SVector<f64, N>, joints: &[arms::JointInfo]) -> String {
    q.iter()
        .enumerate()
        .map(|(j, v)| {
            if joints.get(j).is_some_and(|joint| joint.prismatic) {
                format!("{} m", num(*v))
            } else {
                format!("{}° = {} rad", degrees(*v), num(*v))
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn point_text(p: &[f64]) -> String {
    p.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ")
}

fn text<const N: usize>(r: &Report<N>, info: &ArmInfo, kind: Kind<'_>) -> String {
    let mut out = String::new();
    match kind {
        Kind::Planar { angles, convention } => {
            let from_x = turn(&r.q, angles, 1.0);
            let _ = writeln!(out, "{} ({N} links, {} angles)", info.name, angles.as_str());
            let (first, first_name, second, second_name) = match convention {
                ConventionArg::Armdyn => (r.q, "θ₁ from −y", from_x, "θ₁ from +x"),
                ConventionArg::Lecture => (from_x, "θ₁ from +x", r.q, "θ₁ from −y"),
            };
            let _ = writeln!(out, "q  = {}   [{first_name}]", angles_text(&first));
            // The other convention's angles, as turned, in (−180°, 180°].
            let _ = writeln!(
                out,
                "     {}   [{second_name}]",
                angles_text(&wrapped(&second))
            );
        }
        Kind::Spatial { joints } => {
            let _ = writeln!(out, "{} ({N} joints, spatial)", info.name);
            let _ = writeln!(out, "q  = ({})", coordinates_text(&r.q, joints));
        }
    }
    let _ = writeln!(out, "positions (m):");
    let width = r
        .points
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(8)
        .max(8);
    for (name, p) in &r.points {
        let cells: Vec<String> = p
            .iter()
            .zip(AXES)
            .map(|(v, axis)| format!("{axis} = {:>10}", num(*v)))
            .collect();
        let _ = writeln!(out, "  {name:<width$} {}", cells.join("  "));
    }
    let unit = match kind {
        Kind::Spatial { joints } if joints.iter().any(|j| j.prismatic) => {
            "m/rad; m/m for prismatic joints"
        }
        _ => "m/rad",
    };
    let _ = writeln!(out, "J = ∂H/∂q ({unit}):");
    matrix_text(&mut out, &r.jacobian);
    if let Some(Rate {
        qd,
        jdot: jd,
        velocity: v,
    }) = &r.rate
    {
        let rates: Vec<String> = qd.iter().map(|v| num(*v)).collect();
        // J̇ = dJ/dt: J's unit per second.
        let rate_unit = match kind {
            Kind::Spatial { joints } if joints.iter().any(|j| j.prismatic) => {
                "m/(rad·s); 1/s for prismatic joints"
            }
            _ => "m/(rad·s)",
        };
        let _ = writeln!(out, "J̇ at q̇ = ({}) rad/s ({rate_unit}):", rates.join(", "));
        matrix_text(&mut out, jd);
        let _ = writeln!(out, "hand velocity J q̇ = ({}) m/s", point_text(v));
    }
    if let Some((target, method, solutions)) = &r.ik {
        let _ = writeln!(
            out,
            "inverse kinematics of the hand at ({}) m ({method}):",
            point_text(target)
        );
        for s in solutions {
            let w = s.label.chars().count();
            match kind {
                Kind::Planar { angles, .. } => {
                    let lecture = wrapped(&turn(&s.q, angles, 1.0));
                    let _ = writeln!(
                        out,
                        "  {}: q = {}   [θ₁ from −y]",
                        s.label,
                        angles_text(&s.q)
                    );
                    let _ = writeln!(
                        out,
                        "  {:w$}  q = {}   [θ₁ from +x]",
                        "",
                        angles_text(&lecture)
                    );
                }
                Kind::Spatial { joints } => {
                    let _ = writeln!(
                        out,
                        "  {}: q = ({})",
                        s.label,
                        coordinates_text(&s.q, joints)
                    );
                }
            }
            let _ = writeln!(out, "  {:w$}  hand error {} m", "", units::sig(s.error));
        }
    }
    out
}

fn json<const N: usize>(r: &Report<N>, info: &ArmInfo, kind: Kind<'_>) -> String {
    use serde_json::{Value, json};
    let v = |x: &SVector<f64, N>| x.iter().map(|a| a + 0.0).collect::<Vec<f64>>();
    let mut doc = json!({
        "model": info.name,
        "q": v(&r.q),
        "positions": r.points.iter().map(|(_, p)| p.clone()).collect::<Vec<_>>(),
        "hand": r.points[r.points.len() - 1].1,
        "J": r.jacobian,
    });
    match kind {
        Kind::Planar { angles, convention } => {
            doc["angles"] = json!(angles.as_str());
            doc["convention"] = json!(match convention {
                ConventionArg::Armdyn => "armdyn",
                ConventionArg::Lecture => "lecture",
            });
            doc["q_from_x"] = json!(v(&turn(&r.q, angles, 1.0)));
        }
        Kind::Spatial { joints } => {
            doc["joints"] = json!(joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>());
            doc["position_names"] =
                json!(r.points.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>());
        }
    }
    if let Some(Rate {
        qd,
        jdot: jd,
        velocity: vel,
    }) = &r.rate
    {
        doc["qd"] = json!(v(qd));
        doc["Jdot"] = json!(jd);
        doc["hand_velocity"] = json!(vel);
    }
    if let Some((target, method, solutions)) = &r.ik {
        doc["ik"] = json!({
            "target": target,
            "method": method,
            "solutions": solutions.iter().map(|s| {
                let mut solution = json!({
                    "branch": match s.label {
                        "elbow +" => "positive",
                        "elbow −" => "negative",
                        _ => "dls",
                    },
                    "q": v(&s.q),
                    "hand_error": s.error,
                });
                if let Kind::Planar { angles, .. } = kind {
                    solution["q_from_x"] = json!(v(&turn(&s.q, angles, 1.0)));
                }
                solution
            }).collect::<Vec<Value>>(),
        });
    }
    let mut text = doc.to_string();
    text.push('\n');
    text
}

/// Spatial chains: the joint frames' origins and the tip, the 3 × N position Jacobian (rows
/// x, y, z of the tip's geometric Jacobian), J̇, and damped-least-squares IK of a 3-D point
/// within the joint limits, on the compiled arm. Its joint positions are the ends of the links
/// (joint i + 1's origin, the tip for the last); the first joint's origin, which is no link's
/// end, comes from the reference chain's frames.
impl SpatialTask for KinematicsCommand {
    type Output = ();

    fn run_spatial<const N: usize>(
        self,
        arms: SpatialArms<'static, N>,
        info: &ArmInfo,
    ) -> Result<(), Failure> {
        let arm = arms::compiled(&arms)?;
        let args = &self;
        if args.convention == ConventionArg::Lecture {
            return Err(Failure::input(
                "--convention lecture measures θ₁ of a planar arm from +x; a spatial chain's \
                 coordinates are its joints' own (give --at in them)",
            ));
        }
        let q = joint_vector::<N>("--at", Some(args.at.as_str()), Measure::Angle, info, false)?
            .expect("--at is given");
        let first = arms.chain.frames(&q).joints[0].translation.vector;
        let ends = arm.joint_positions(&q);
        let mut points = vec![("base".to_string(), vec![0.0; 3])];
        for j in 0..N {
            let name = info
                .joints
                .get(j)
                .map_or_else(|| format!("joint {}", j + 1), |joint| joint.name.clone());
            let origin = if j == 0 { first } else { ends[j - 1] };
            points.push((name, coordinates(&origin)));
        }
        points.push(("hand".to_string(), coordinates(&arm.hand_position(&q))));
        let qd = joint_vector::<N>("--qd", args.qd.as_deref(), Measure::Rate, info, false)?;
        let ik = match &args.hand {
            None => None,
            Some(text) => {
                let what = format!("a hand point (x,y,z) of model `{}`", info.name);
                let xyz = units::vector("--hand", text, Measure::Length, 3, &what, false)
                    .map_err(|e| Failure::input(e.to_string()))?;
                let target = SVector::<f64, 3>::from_iterator(xyz);
                let ik_error =
                    |e: armdyn_plan::IkError| Failure::input(format!("--hand {text}: {e}"));
                let solver = arm.ik(&crate::plan::joint_specs(info)).map_err(ik_error)?;
                let solution = solver.solve(&target, &q).map_err(ik_error)?;
                Some((
                    coordinates(&target),
                    "damped least squares from --at, within the joint limits",
                    vec![Solution {
                        label: "from --at",
                        error: (arm.hand_position(&solution) - target).norm(),
                        q: solution,
                    }],
                ))
            }
        };
        let report = Report {
            q,
            points,
            jacobian: rows(&HandKinematics::<f64, N, 3>::hand_jacobian(&arm, &q)),
            rate: rate(&arm, &q, qd),
            ik,
        };
        let kind = Kind::Spatial {
            joints: &info.joints,
        };
        let text = match args.format {
            KinematicsFormat::Text => text(&report, info, kind),
            KinematicsFormat::Json => json(&report, info, kind),
        };
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())
            .and_then(|()| out.flush())
            .map_err(Failure::output)
    }
}

/// Runs `armdyn kinematics`.
pub fn run(args: KinematicsCommand) -> Result<(), Failure> {
    let origin = arms::origin(&args.model);
    let model = match spatial::load(&args.model, &args.chain)? {
        Loaded::Planar(model) => model,
        Loaded::Spatial(model) => {
            return arms::with_spatial_arm(&model, &origin, args);
        }
    };
    let angles = model.angles;
    arms::with_arm(&model, &origin, Run { args, angles })
}
