//! Whole-derivation reports: the equations of motion as the lectures print them (Unicode,
//! LaTeX), as a SymPy script, and as JSON.

use serde_json::{Value, json};

use crate::derive::Dynamics;
use crate::print::{Grouping, Printer, Syntax};
use crate::symbols::{Kind, ParameterKind, SymbolTable};
use crate::trig::TrigPoly;

/// Output format of [`render`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Unicode, as the lectures print the equations.
    Unicode,
    /// A LaTeX `aligned` block.
    Latex,
    /// A Python script defining the SymPy symbols and `M`, `C`, `G`, `D`, `T`, `U`.
    Sympy,
    /// One JSON object (see [`to_json`]).
    Json,
}

fn has_damping(d: &Dynamics) -> bool {
    d.model.links.iter().any(|l| l.damping != 0.0)
}

/// Renders the equations of motion. With `numeric`, the model's parameter values are
/// substituted (JSON always stays symbolic and lists the values).
pub fn render(d: &Dynamics, format: Format, numeric: bool) -> String {
    match format {
        Format::Unicode => text(d, Syntax::Unicode, numeric),
        Format::Latex => text(d, Syntax::Latex, numeric),
        Format::Sympy => sympy(d, numeric),
        Format::Json => serde_json::to_string_pretty(&to_json(d)).unwrap_or_default() + "\n",
    }
}

fn show(p: &Printer<'_>, e: &TrigPoly, g: Grouping, numeric: bool) -> String {
    if numeric { p.numeric(e) } else { p.expr(e, g) }
}

/// What the text and SymPy layouts print, planar or spatial.
pub(crate) struct Sheet<'a> {
    pub symbols: &'a dyn SymbolTable,
    /// The name of the generalized forces: `Q` (planar) or `τ` (spatial).
    pub force: [&'static str; 3],
    pub mass_matrix: &'a [Vec<TrigPoly>],
    pub coriolis: &'a [TrigPoly],
    pub gravity: &'a [TrigPoly],
    pub damping: &'a [TrigPoly],
    pub damped: bool,
    pub kinetic: &'a TrigPoly,
    pub potential: &'a TrigPoly,
    /// Further named expressions printed after `U`: `(Unicode, LaTeX, SymPy name, expression)`.
    pub extra: Vec<([String; 3], &'a TrigPoly)>,
}

fn syntax_index(syntax: Syntax) -> usize {
    match syntax {
        Syntax::Unicode => 0,
        Syntax::Latex => 1,
        Syntax::Sympy => 2,
    }
}

/// The blocks of equations (forces, M, C, G, D, energies) in `syntax`.
pub(crate) fn blocks(sheet: &Sheet<'_>, syntax: Syntax, numeric: bool) -> Vec<Vec<String>> {
    let p = Printer::new(sheet.symbols, syntax);
    let n = sheet.symbols.n();
    let damped = sheet.damped;
    let eq = if syntax == Syntax::Latex {
        " &= "
    } else {
        " = "
    };
    let mut lines: Vec<String> = Vec::new();
    let mut blocks: Vec<Vec<String>> = Vec::new();
    for j in 0..n {
        let mut rest = vec![&sheet.coriolis[j], &sheet.gravity[j]];
        if damped {
            rest.push(&sheet.damping[j]);
        }
        let rhs = if numeric {
            p.numeric_force(&sheet.mass_matrix[j], &rest)
        } else {
            p.generalized_force(&sheet.mass_matrix[j], &rest)
        };
        let force = sheet.force[syntax_index(syntax)];
        lines.push(format!("{}{eq}{rhs}", p.indexed(force, &[j + 1])));
    }
    blocks.push(std::mem::take(&mut lines));
    for j in 0..n {
        for k in j..n {
            let name = if j == k {
                p.indexed("M", &[j + 1, k + 1])
            } else {
                format!(
                    "{} = {}",
                    p.indexed("M", &[j + 1, k + 1]),
                    p.indexed("M", &[k + 1, j + 1])
                )
            };
            lines.push(format!(
                "{name}{eq}{}",
                show(&p, &sheet.mass_matrix[j][k], Grouping::ByMass, numeric)
            ));
        }
    }
    blocks.push(std::mem::take(&mut lines));
    let vectors: [(&str, &[TrigPoly], bool); 3] = [
        ("C", sheet.coriolis, true),
        ("G", sheet.gravity, true),
        ("D", sheet.damping, damped),
    ];
    for (name, v, shown) in vectors {
        if !shown {
            continue;
        }
        for (j, e) in v.iter().enumerate() {
            lines.push(format!(
                "{}{eq}{}",
                p.indexed(name, &[j + 1]),
                show(&p, e, Grouping::ByTrig, numeric)
            ));
        }
        blocks.push(std::mem::take(&mut lines));
    }
    lines.push(format!(
        "T{eq}{}",
        show(&p, sheet.kinetic, Grouping::ByMotion, numeric)
    ));
    lines.push(format!(
        "U{eq}{}",
        show(&p, sheet.potential, Grouping::ByTrig, numeric)
    ));
    blocks.push(lines);
    if !sheet.extra.is_empty() {
        blocks.push(
            sheet
                .extra
                .iter()
                .map(|(names, e)| {
                    format!(
                        "{}{eq}{}",
                        names[syntax_index(syntax)],
                        show(&p, e, Grouping::ByTrig, numeric)
                    )
                })
                .collect(),
        );
    }
    blocks
}

/// A LaTeX `aligned` block of `blocks` under a comment line.
pub(crate) fn latex_block(title: &str, blocks: Vec<Vec<String>>) -> String {
    let mut out = format!("% {title}: equations of motion (armdyn)\n");
    out.push_str("\\begin{aligned}\n");
    let all: Vec<String> = blocks.into_iter().flatten().collect();
    out.push_str(&all.join(" \\\\\n"));
    out.push('\n');
    out.push_str("\\end{aligned}\n");
    out
}

fn planar_sheet(d: &Dynamics) -> Sheet<'_> {
    Sheet {
        symbols: &d.symbols,
        force: ["Q", "Q", "Q"],
        mass_matrix: &d.mass_matrix,
        coriolis: &d.coriolis,
        gravity: &d.gravity,
        damping: &d.damping,
        damped: has_damping(d),
        kinetic: &d.kinetic,
        potential: &d.potential,
        extra: Vec::new(),
    }
}

fn text(d: &Dynamics, syntax: Syntax, numeric: bool) -> String {
    let n = d.symbols.n();
    let damped = has_damping(d);
    let blocks = blocks(&planar_sheet(d), syntax, numeric);
    let model = &d.model;
    if syntax == Syntax::Latex {
        return latex_block(&model.name, blocks);
    }
    let mut out = String::new();
    let theta = if model.angles == armdyn_model::AngleConvention::Relative {
        "relative joint angles, θ₁ from the −y axis"
    } else {
        "absolute link angles, each from the −y axis"
    };
    out.push_str(&format!(
        "{}: {} link{}, {theta}, gravity along −y\n",
        model.name,
        n,
        if n == 1 { "" } else { "s" }
    ));
    out.push_str(&format!(
        "Q = M(θ)·θ̈ + C(θ, θ̇) + G(θ){}\n",
        if damped { " + D(θ̇)" } else { "" }
    ));
    if numeric {
        out.push_str(&format!("with {}\n", parameter_line(d)));
    }
    for b in blocks {
        out.push('\n');
        out.push_str(&b.join("\n"));
        out.push('\n');
    }
    out
}

fn unit(q: ParameterKind) -> &'static str {
    match q {
        ParameterKind::Mass => "kg",
        ParameterKind::Length | ParameterKind::Com => "m",
        ParameterKind::Inertia => "kg·m²",
        ParameterKind::Damping => "N·m·s/rad",
        ParameterKind::Gravity => "m/s²",
    }
}

/// Significant digits of the parameter values in the header of `--numeric` equations (the
/// equations themselves carry every digit).
pub(crate) const PARAMETER_DIGITS: usize = 6;

/// `x` to [`PARAMETER_DIGITS`] significant digits, in its shortest form (`0.0133333` for a
/// rod's `m l²/12 = 0.013333333333333336`; `0.1692` as written).
pub(crate) fn rounded(x: f64) -> armdyn_model::Human {
    if !x.is_finite() || x == 0.0 {
        return armdyn_model::human(x);
    }
    let p = PARAMETER_DIGITS - 1;
    armdyn_model::human(format!("{x:.p$e}").parse().unwrap_or(x))
}

fn parameter_line(d: &Dynamics) -> String {
    let p = Printer::new(&d.symbols, Syntax::Unicode);
    d.symbols
        .vars()
        .filter_map(|(v, k)| match k {
            Kind::Param { quantity, .. } => Some(format!(
                "{} = {} {}",
                p.var(v),
                rounded(d.symbols.values()[v as usize]),
                unit(quantity)
            )),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn sympy(d: &Dynamics, numeric: bool) -> String {
    let params: Vec<(String, f64)> = d
        .symbols
        .vars()
        .filter(|(v, _)| d.symbols.is_param(*v))
        .map(|(v, _)| (d.symbols.name(v), d.symbols.values()[v as usize]))
        .collect();
    sympy_script(&planar_sheet(d), &d.model.name, &params, numeric, "Q")
}

/// A SymPy script of `sheet`: the symbols, the model's values, `M`, `C`, `G`, `D`, `T`, `U`,
/// the extra expressions, and `force = M * qdd + C + G + D`.
pub(crate) fn sympy_script(
    sheet: &Sheet<'_>,
    title: &str,
    params: &[(String, f64)],
    numeric: bool,
    force: &str,
) -> String {
    let p = Printer::new(sheet.symbols, Syntax::Sympy);
    let n = sheet.symbols.n();
    let names = |f: &dyn Fn(usize) -> String| (0..n).map(f).collect::<Vec<_>>();
    let q = names(&|j| format!("q{}", j + 1));
    let qd = names(&|j| format!("qd{}", j + 1));
    let qdd = names(&|j| format!("qdd{}", j + 1));
    let param_names: Vec<String> = params.iter().map(|(name, _)| name.clone()).collect();
    // `symbols('a')` is one symbol and `symbols('a b')` a tuple of them.
    let sym_line =
        |names: &[String]| format!("{} = symbols('{}')", names.join(", "), names.join(" "));
    let mut out = String::new();
    out.push_str(&format!(
        "# {title}: equations of motion {force} = M*qdd + C + G + D, derived by armdyn.\n",
    ));
    out.push_str("from sympy import Matrix, Rational, cos, sin, symbols\n\n");
    out.push_str(&sym_line(&q));
    out.push('\n');
    out.push_str(&sym_line(&qd));
    out.push('\n');
    out.push_str(&sym_line(&qdd));
    out.push('\n');
    if !numeric && !params.is_empty() {
        out.push_str(&sym_line(&param_names));
        out.push('\n');
        out.push_str("# model values:\nvalues = {");
        let vals: Vec<String> = params
            .iter()
            .map(|(name, value)| format!("{name}: {value:?}"))
            .collect();
        out.push_str(&vals.join(", "));
        out.push_str("}\n");
    }
    out.push('\n');
    let e = |x: &TrigPoly, g: Grouping| show(&p, x, g, numeric);
    let rows: Vec<String> = sheet
        .mass_matrix
        .iter()
        .map(|row| {
            format!(
                "    [{}]",
                row.iter()
                    .map(|x| e(x, Grouping::ByMass))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    out.push_str(&format!("M = Matrix([\n{},\n])\n", rows.join(",\n")));
    for (name, v) in [
        ("C", sheet.coriolis),
        ("G", sheet.gravity),
        ("D", sheet.damping),
    ] {
        let items: Vec<String> = v
            .iter()
            .map(|x| format!("    {}", e(x, Grouping::ByTrig)))
            .collect();
        out.push_str(&format!("{name} = Matrix([\n{},\n])\n", items.join(",\n")));
    }
    out.push_str(&format!("T = {}\n", e(sheet.kinetic, Grouping::ByMotion)));
    out.push_str(&format!("U = {}\n", e(sheet.potential, Grouping::ByTrig)));
    for (names, x) in &sheet.extra {
        out.push_str(&format!("{} = {}\n", names[2], e(x, Grouping::ByTrig)));
    }
    out.push_str(&format!("qdd = Matrix([{}])\n", qdd.join(", ")));
    out.push_str(&format!("{force} = M * qdd + C + G + D\n"));
    out
}

/// The derivation as one JSON object:
///
/// ```text
/// { "model": name, "angles": "relative" | "absolute",
///   "q": ["q1", …], "qd": ["qd1", …], "qdd": ["qdd1", …],
///   "parameters": [{"symbol": "m1", "quantity": "mass", "link": 1, "value": 2.1}, …],
///   "M": [[…]], "C": […], "G": […], "D": […], "T": "…", "U": "…" }
/// ```
///
/// Expressions are strings in SymPy syntax (`sin`, `cos`, `**`); `link` is 1-based and absent
/// for gravity.
pub fn to_json(d: &Dynamics) -> Value {
    let p = Printer::new(&d.symbols, Syntax::Sympy);
    let n = d.symbols.n();
    let s = |x: &TrigPoly, g: Grouping| Value::String(p.expr(x, g));
    let params: Vec<Value> = d
        .symbols
        .vars()
        .filter_map(|(v, k)| match k {
            Kind::Param { quantity, link } => {
                let mut o = json!({
                    "symbol": d.symbols.name(v),
                    "quantity": quantity,
                    "value": d.symbols.values()[v as usize],
                });
                if let (Some(i), Some(map)) = (link, o.as_object_mut()) {
                    map.insert("link".into(), json!(i + 1));
                }
                Some(o)
            }
            _ => None,
        })
        .collect();
    json!({
        "model": d.model.name,
        "angles": d.model.angles.as_str(),
        "q": (0..n).map(|j| format!("q{}", j + 1)).collect::<Vec<_>>(),
        "qd": (0..n).map(|j| format!("qd{}", j + 1)).collect::<Vec<_>>(),
        "qdd": (0..n).map(|j| format!("qdd{}", j + 1)).collect::<Vec<_>>(),
        "parameters": params,
        "M": d.mass_matrix.iter().map(|row| row.iter().map(|x| s(x, Grouping::ByMass)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "C": d.coriolis.iter().map(|x| s(x, Grouping::ByTrig)).collect::<Vec<_>>(),
        "G": d.gravity.iter().map(|x| s(x, Grouping::ByTrig)).collect::<Vec<_>>(),
        "D": d.damping.iter().map(|x| s(x, Grouping::ByTrig)).collect::<Vec<_>>(),
        "T": s(&d.kinetic, Grouping::ByMotion),
        "U": s(&d.potential, Grouping::ByTrig),
    })
}
