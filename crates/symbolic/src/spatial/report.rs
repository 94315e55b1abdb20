//! Reports of a spatial derivation, in the planar reports' layouts ([`crate::equations`]):
//! the lectures' Unicode layout, a LaTeX `aligned` block, a SymPy script and JSON.
//!
//! [`render_spatial`] prints everything for any chain; `armdyn derive` shows it for chains of
//! at most [`PRINTED_JOINTS`] joints and [`summary`] (term counts) for longer ones, whose full
//! equations remain in the LaTeX, SymPy and JSON formats.

use armdyn_model::JointType;
use serde_json::{Value, json};

use super::{SpatialCanonical, SpatialKind, SpatialQuantity};
use crate::equations::{Format, Sheet, blocks, latex_block, sympy_script};
use crate::print::{Grouping, Printer, Syntax, format_float};
use crate::symbols::SymbolTable;
use crate::trig::TrigPoly;

/// The longest chain whose equations `armdyn derive` prints in the lectures' layout.
pub const PRINTED_JOINTS: usize = 3;

const AXES: [&str; 3] = ["x", "y", "z"];

fn damped(d: &SpatialCanonical) -> bool {
    d.damping.iter().any(|e| !e.is_zero())
}

fn sheet(d: &SpatialCanonical) -> Sheet<'_> {
    let extra = d
        .tip_position
        .iter()
        .zip(AXES)
        .map(|(e, axis)| {
            let sub = match axis {
                "x" => "ₓ",
                "y" => "ᵧ",
                _ => "𝓏",
            };
            (
                [
                    format!("p{sub}"),
                    format!("p_{{{axis}}}"),
                    format!("p{axis}"),
                ],
                e,
            )
        })
        .collect();
    Sheet {
        symbols: &d.symbols,
        force: ["τ", "\\tau", "tau"],
        mass_matrix: &d.mass_matrix,
        coriolis: &d.coriolis,
        gravity: &d.gravity,
        damping: &d.damping,
        damped: damped(d),
        kinetic: &d.kinetic,
        potential: &d.potential,
        extra,
    }
}

/// `revolute, revolute, prismatic`.
fn joint_kinds(d: &SpatialCanonical) -> String {
    d.model
        .joints
        .iter()
        .map(|j| match j.kind {
            JointType::Prismatic => "prismatic",
            _ => "revolute",
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn gravity_text(d: &SpatialCanonical) -> String {
    let g = d.model.gravity;
    let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm == 0.0 {
        return "no gravity".into();
    }
    let unit: Vec<String> = g.iter().map(|x| format_float(x / norm)).collect();
    format!("gravity g·({}) in the base frame", unit.join(", "))
}

/// The model's parameter values, `m₁ = 2.1 kg, c₁ₓ = 0.1 m, …`.
fn parameter_line(d: &SpatialCanonical) -> String {
    let p = Printer::new(&d.symbols, Syntax::Unicode);
    d.symbols
        .vars()
        .filter_map(|(v, k)| match k {
            SpatialKind::Param { quantity, joint } => {
                let prismatic =
                    joint.is_some_and(|j| d.model.joints[j].kind == JointType::Prismatic);
                let unit = match quantity {
                    SpatialQuantity::Damping if prismatic => "N·s/m",
                    q => q.unit(),
                };
                Some(format!(
                    "{} = {} {unit}",
                    p.var(v),
                    crate::equations::rounded(d.symbols.values()[v as usize])
                ))
            }
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Renders the equations of a spatial derivation, as [`crate::equations::render`] does the
/// planar ones: `τ = M(q) q̈ + C(q, q̇) + G(q) + D(q̇)` (the forces, the entries of `M` grouped
/// by link mass, `C`, `G`, `D` by trigonometric factor, `T`, `U`, and the tip position), with
/// the spatial symbols (`q₁`, `m₁`, `c₁ₓ`, `I₁ₓᵧ`, …). With `numeric`, the model's values are
/// substituted (JSON always stays symbolic and lists the values).
pub fn render_spatial(d: &SpatialCanonical, format: Format, numeric: bool) -> String {
    let sheet = sheet(d);
    match format {
        Format::Unicode => {
            let n = d.dof();
            let mut out = format!(
                "{}: {n} joint{} ({}), {}\n",
                d.model.name,
                if n == 1 { "" } else { "s" },
                joint_kinds(d),
                gravity_text(d)
            );
            out.push_str(&format!(
                "τ = M(q)·q̈ + C(q, q̇) + G(q){}, p = tip position in the base frame\n",
                if sheet.damped { " + D(q̇)" } else { "" }
            ));
            let parameters = parameter_line(d);
            if numeric && !parameters.is_empty() {
                out.push_str(&format!("with {parameters}\n"));
            }
            for b in blocks(&sheet, Syntax::Unicode, numeric) {
                out.push('\n');
                out.push_str(&b.join("\n"));
                out.push('\n');
            }
            out
        }
        Format::Latex => latex_block(&d.model.name, blocks(&sheet, Syntax::Latex, numeric)),
        Format::Sympy => sympy_script(
            &sheet,
            &d.model.name,
            &d.symbols.named_values(),
            numeric,
            "tau",
        ),
        Format::Json => serde_json::to_string_pretty(&to_json_value(d)).unwrap_or_default() + "\n",
    }
}

/// A summary for chains too long to print: the joints, the parameters and the term counts of
/// `M`, `C`, `G`, pointing to the formats that hold the equations.
pub fn summary(d: &SpatialCanonical) -> String {
    let n = d.dof();
    let [m, c, g] = d.term_counts();
    let params = d.symbols.named_values().len();
    format!(
        "{}: {n} joints ({}), {}\n\
         τ = M(q)·q̈ + C(q, q̇) + G(q) + D(q̇) in canonical form, {params} symbolic parameters\n\
         terms: M {m}, C {c}, G {g}, T {}, U {}\n\
         the equations are too long to print here; --format json, latex or sympy holds them all\n",
        d.model.name,
        joint_kinds(d),
        gravity_text(d),
        d.kinetic.len(),
        d.potential.len(),
    )
}

/// The derivation as one JSON object:
///
/// ```text
/// { "model": name,
///   "joints": [{"name": "shoulder", "type": "revolute" | "prismatic"}, …],
///   "q": ["q1", …], "qd": ["qd1", …], "qdd": ["qdd1", …],
///   "parameters": [{"symbol": "c1x", "quantity": "com_x", "joint": 1, "value": 0.1}, …],
///   "M": [[…]], "C": […], "G": […], "D": […], "T": "…", "U": "…",
///   "Cm": [[…]], "tip_position": [x, y, z], "tip_rotation": [[…]],
///   "J": [[…] × 6], "Jdot": [[…] × 6] }
/// ```
///
/// Expressions are strings in SymPy syntax; `joint` is 1-based and absent for `g` and the tip.
pub fn to_json_value(d: &SpatialCanonical) -> Value {
    let p = Printer::new(&d.symbols, Syntax::Sympy);
    let n = d.dof();
    let s = |x: &TrigPoly, g: Grouping| Value::String(p.expr(x, g));
    let vec = |v: &[TrigPoly], g: Grouping| v.iter().map(|x| s(x, g)).collect::<Vec<_>>();
    let mat = |m: &[Vec<TrigPoly>], g: Grouping| m.iter().map(|r| vec(r, g)).collect::<Vec<_>>();
    let params: Vec<Value> = d
        .symbols
        .vars()
        .filter_map(|(v, k)| match k {
            SpatialKind::Param { quantity, joint } => {
                let mut o = json!({
                    "symbol": d.symbols.name(v),
                    "quantity": quantity,
                    "value": d.symbols.values()[v as usize],
                });
                if let (Some(j), Some(map)) = (joint, o.as_object_mut()) {
                    map.insert("joint".into(), json!(j + 1));
                }
                Some(o)
            }
            _ => None,
        })
        .collect();
    let rotation: Vec<Vec<TrigPoly>> = d.tip_rotation.iter().map(|r| r.to_vec()).collect();
    json!({
        "model": d.model.name,
        "joints": d.model.joints.iter().map(|j| json!({
            "name": j.name,
            "type": if j.kind == JointType::Prismatic { "prismatic" } else { "revolute" },
        })).collect::<Vec<_>>(),
        "q": (0..n).map(|j| format!("q{}", j + 1)).collect::<Vec<_>>(),
        "qd": (0..n).map(|j| format!("qd{}", j + 1)).collect::<Vec<_>>(),
        "qdd": (0..n).map(|j| format!("qdd{}", j + 1)).collect::<Vec<_>>(),
        "parameters": params,
        "M": mat(&d.mass_matrix, Grouping::ByMass),
        "C": vec(&d.coriolis, Grouping::ByTrig),
        "G": vec(&d.gravity, Grouping::ByTrig),
        "D": vec(&d.damping, Grouping::ByTrig),
        "T": s(&d.kinetic, Grouping::ByMotion),
        "U": s(&d.potential, Grouping::ByTrig),
        "Cm": mat(&d.coriolis_matrix, Grouping::ByTrig),
        "tip_position": vec(&d.tip_position, Grouping::ByTrig),
        "tip_rotation": mat(&rotation, Grouping::ByTrig),
        "J": mat(&d.jacobian, Grouping::ByTrig),
        "Jdot": mat(&d.jacobian_dot, Grouping::ByTrig),
    })
}
