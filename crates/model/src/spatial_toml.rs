//! The TOML front end of spatial models: joints in URDF semantics or a DH
//! table. See [`SpatialModel::from_toml_str`] for the syntax.
//!
//! The document is parsed as a spanned tree ([`DeTable`]) and handed, as a
//! raw tree located at byte spans, to [`crate::spatial_raw`], which holds the
//! rules; every problem — unknown keys (with a near-miss suggestion), wrong
//! types, bad values, missing values — is collected and reported at once at
//! its line and column.

use std::fmt::Write as _;
use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::error::{ModelError, Problem};
use crate::muscles::{MuscleSpec, SpatialLinks};
use crate::spatial::{Origin, SpatialModel};
use crate::spatial_raw::{Dialect, Node, RawProblem, RawTable, RawValue, spatial_from_raw};
use crate::toml_front::line_col;
use crate::{Located, Model};

type Span = Range<usize>;
type Value<'i> = Spanned<DeValue<'i>>;

/// Whether a parsed TOML document is a spatial model (it has `joints`, `dh`
/// or `convention` at the top level) rather than a planar one.
pub(crate) fn is_spatial(root: &DeTable<'_>) -> bool {
    root.iter()
        .any(|(k, _)| crate::spatial_raw::is_spatial_key(k.get_ref()))
}

/// A model loaded together with remarks about what the loader did on the
/// user's behalf (an axis normalised, a massless link assumed, …).
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded<T> {
    /// The model.
    pub model: T,
    /// Remarks, each located like a [`Problem`]; empty when there is nothing
    /// to say.
    pub notes: Vec<Problem>,
}

impl<T> Loaded<T> {
    /// The notes as lines `origin:line:column: note: message`, one per note
    /// (empty when there are none), for a command to print.
    ///
    /// ```
    /// use armdyn_model::SpatialModel;
    ///
    /// let src = "[[joints]]\ntype = \"revolute\"\naxis = [0, 0, 2]\n[joints.link]\nmass = 1\nshape = \"point\"\ncom = [1, 0, 0]\n";
    /// let loaded = SpatialModel::from_toml_str_with_notes(src, "arm.toml").unwrap();
    /// assert_eq!(
    ///     loaded.notes_text("arm.toml"),
    ///     "arm.toml:3:8: note: joints[1].axis [0.0, 0.0, 2.0] has length 2; normalised to a unit vector\n"
    /// );
    /// ```
    pub fn notes_text(&self, origin: &str) -> String {
        let mut out = String::new();
        for n in &self.notes {
            if n.line == 0 {
                let _ = writeln!(out, "{origin}: note: {}", n.message);
            } else {
                let _ = writeln!(out, "{origin}:{}:{}: note: {}", n.line, n.column, n.message);
            }
        }
        out
    }
}

/// Collected problems and notes, with byte spans.
/// The document as a raw tree located at byte spans.
fn raw_table(table: &DeTable<'_>) -> RawTable<Span> {
    RawTable {
        entries: table
            .iter()
            .map(|(k, v)| {
                (
                    Located::new(k.get_ref().to_string(), k.span()),
                    raw_value(v),
                )
            })
            .collect(),
    }
}

fn raw_value(v: &Value<'_>) -> Node<Span> {
    let value = match v.get_ref() {
        DeValue::String(s) => RawValue::Text(s.to_string()),
        DeValue::Integer(i) => RawValue::Integer(
            i64::from_str_radix(i.as_str(), i.radix())
                .ok()
                .map(|i| i as f64),
        ),
        DeValue::Float(f) => RawValue::Float(f.as_str().parse::<f64>().ok()),
        DeValue::Boolean(_) => RawValue::Other("a boolean"),
        DeValue::Datetime(_) => RawValue::Other("a date-time"),
        DeValue::Array(items) => RawValue::Array(items.iter().map(raw_value).collect()),
        DeValue::Table(t) => RawValue::Table(raw_table(t)),
    };
    Located::new(value, v.span())
}

/// Problems or notes at byte spans as located [`Problem`]s, in file order.
fn render(source: &str, list: Vec<RawProblem<Span>>) -> Vec<Problem> {
    let mut out: Vec<Problem> = list
        .into_iter()
        .map(|p| {
            let (line, column) = line_col(source, p.at.start);
            Problem {
                line,
                column,
                field: p.field,
                message: p.message,
                kind: p.kind,
            }
        })
        .collect();
    out.sort_by_key(|p| (p.line, p.column));
    out
}

/// Parses a spatial model (either form) from an already parsed document; its `[[muscles]]`
/// are checked but not kept.
pub(crate) fn parse_tree(
    source: &str,
    origin_name: &str,
    default_name: &str,
    tree: &Spanned<DeTable<'_>>,
) -> Result<Loaded<SpatialModel>, ModelError> {
    parse_tree_with_muscles(source, origin_name, default_name, tree).map(|(l, _)| l)
}

/// [`parse_tree`] with the model's muscles (`[[muscles]]`, checked against the chain's links;
/// every problem of both reported at once, in file order).
pub(crate) fn parse_tree_with_muscles(
    source: &str,
    origin_name: &str,
    default_name: &str,
    tree: &Spanned<DeTable<'_>>,
) -> Result<(Loaded<SpatialModel>, Vec<MuscleSpec>), ModelError> {
    let mut root = raw_table(tree.get_ref());
    // The muscles are read by the muscle front end, after the chain.
    root.entries.retain(|(k, _)| k.value != "muscles");
    let skeleton = spatial_from_raw(&root, &(0..0), default_name, Dialect::Toml);
    let chain = skeleton.as_ref().ok().map(|l| SpatialLinks::of(&l.model));
    let (muscles, muscle_problems) =
        crate::toml_front::spatial_muscles(source, tree.get_ref(), chain.as_ref());
    match skeleton {
        Ok(loaded) if muscle_problems.is_empty() => Ok((
            Loaded {
                model: loaded.model,
                notes: render(source, loaded.notes),
            },
            muscles,
        )),
        Ok(_) => Err(ModelError {
            origin: origin_name.to_string(),
            problems: muscle_problems,
        }),
        Err(mut problems) => {
            if problems.is_empty() && muscle_problems.is_empty() {
                // Every path that yields no model records why; keep the
                // contract of a non-empty list regardless.
                problems.push(RawProblem {
                    at: 0..0,
                    field: String::new(),
                    message: "the model is incomplete".into(),
                    kind: None,
                });
            }
            let mut problems = render(source, problems);
            problems.extend(muscle_problems);
            problems.sort_by_key(|p| (p.line, p.column));
            Err(ModelError {
                origin: origin_name.to_string(),
                problems,
            })
        }
    }
}

/// Writes a spatial model as a `[[joints]]` file that reads back equal.
pub(crate) fn to_toml_string(model: &SpatialModel) -> String {
    let mut out = String::new();
    let v3 = |v: [f64; 3]| format!("[{}, {}, {}]", float(v[0]), float(v[1]), float(v[2]));
    let _ = writeln!(
        out,
        "# armdyn spatial model (SI units: kg, m, rad, kg·m², m/s²); joints in URDF semantics"
    );
    let _ = writeln!(out, "name = {}", string(&model.name));
    let _ = writeln!(out, "gravity = {}", v3(model.gravity));
    let _ = writeln!(out, "base = {}", string(&model.base));
    if model.tip != Origin::IDENTITY {
        let _ = writeln!(
            out,
            "tip = {{ xyz = {}, rpy = {} }}",
            v3(model.tip.xyz),
            v3(model.tip.rpy)
        );
    }
    for j in &model.joints {
        let _ = writeln!(out);
        let _ = writeln!(out, "[[joints]]");
        let _ = writeln!(out, "name = {}", string(&j.name));
        let _ = writeln!(out, "type = {}", string(j.kind.as_str()));
        let _ = writeln!(
            out,
            "origin = {{ xyz = {}, rpy = {} }}",
            v3(j.origin.xyz),
            v3(j.origin.rpy)
        );
        if j.kind.is_movable() {
            let _ = writeln!(out, "axis = {}", v3(j.axis));
            let _ = writeln!(out, "damping = {}", float(j.damping));
        }
        if !j.limits.is_empty() {
            let parts: Vec<String> = [
                ("lower", j.limits.lower),
                ("upper", j.limits.upper),
                ("velocity", j.limits.velocity),
                ("effort", j.limits.effort),
            ]
            .iter()
            .filter_map(|(k, v)| v.map(|v| format!("{k} = {}", float(v))))
            .collect();
            let _ = writeln!(out, "limits = {{ {} }}", parts.join(", "));
        }
        let l = &j.link;
        let _ = writeln!(out, "[joints.link]");
        let _ = writeln!(out, "name = {}", string(&l.name));
        if l.mass > 0.0 {
            let _ = writeln!(out, "mass = {}", float(l.mass));
            let _ = writeln!(out, "com = {}", v3(l.com));
            let i = &l.inertia;
            let _ = writeln!(
                out,
                "inertia = {{ ixx = {}, iyy = {}, izz = {}, ixy = {}, ixz = {}, iyz = {} }}",
                float(i.ixx),
                float(i.iyy),
                float(i.izz),
                float(i.ixy),
                float(i.ixz),
                float(i.iyz)
            );
        }
    }
    out
}

fn float(v: f64) -> String {
    crate::write::float(v)
}

fn string(s: &str) -> String {
    crate::write::string(s)
}

impl SpatialModel {
    /// Reads a spatial model from TOML source; see
    /// [`SpatialModel::from_toml_str_with_notes`] for the syntax.
    pub fn from_toml_str(source: &str, origin: &str) -> Result<SpatialModel, ModelError> {
        Self::from_toml_str_with_notes(source, origin).map(|l| l.model)
    }

    /// Reads a spatial model from TOML source, with notes on what was done
    /// on the user's behalf (axes normalised). `origin` names the source in
    /// messages; the model name defaults to its file stem. Every problem is
    /// reported at once, at its line and column.
    ///
    /// # Joints in URDF semantics
    ///
    /// ```toml
    /// name = "two_axis"                # optional, defaults to the file stem
    /// gravity = [0.0, 0.0, -9.81]      # m/s² in the base frame; this is the default
    /// base = "base_link"               # name of the fixed base link, default "base"
    /// tip = { xyz = [0.3, 0, 0] }      # tool frame in the last link's frame, default identity
    ///
    /// [[joints]]
    /// name = "shoulder"                # default joint1, joint2, …
    /// type = "revolute"                # "revolute" | "continuous" | "prismatic" | "fixed"
    /// origin = { xyz = [0, 0, 0.1], rpy = [0, 0, 0] }  # from the parent link's frame;
    ///                                  # rpy: fixed-axis roll, pitch, yaw (rad), default 0
    /// axis = [0, 0, 1]                 # in the joint frame; required unless fixed,
    ///                                  # normalised (with a note) when not unit length
    /// damping = 0.1                    # N·m·s/rad or N·s/m, default 0
    /// limits = { lower = "-pi/2", upper = "pi/2", velocity = 3.0, effort = 50 }  # all optional
    /// [joints.link]                    # the child link; only `name` → massless frame
    /// name = "upper_arm"               # default link1, link2, …
    /// mass = 2.0                       # kg, > 0
    /// com = [0.15, 0, 0]               # m, in the link frame, default [0, 0, 0]
    /// inertia = { ixx = 1e-3, iyy = 0.015, izz = 0.015, ixy = 0, ixz = 0, iyz = 0 }
    ///                                  # about the COM, link axes; ixy, ixz, iyz default 0
    ///
    /// [[joints]]
    /// name = "elbow"
    /// type = "revolute"
    /// origin = { xyz = [0.3, 0, 0], rpy = ["pi/2", 0, 0] }
    /// axis = [0, 0, 1]
    /// [joints.link]
    /// name = "forearm"
    /// mass = 1.0
    /// com = [0.15, 0, 0]
    /// shape = { cylinder = { radius = 0.03, length = 0.3, axis = [1, 0, 0] } }
    /// ```
    ///
    /// Angles (`rpy`, limits, DH `alpha` and `theta`) may be numbers in rad
    /// or strings `"pi/2"`, `"-pi"`, `"3*pi/4"`. A `shape` replaces `inertia`:
    /// `"point"`, `{ rod = { length, axis } }`, `{ cylinder = { radius,
    /// length, axis } }`, `{ box = { size = [x, y, z] } }`,
    /// `{ sphere = { radius } }`, centred on the COM, with the inertia about
    /// it: rod `m L²/12 (E − uuᵀ)`; cylinder
    /// `m(3r²+h²)/12 (E − uuᵀ) + m r²/2 uuᵀ`; box
    /// `diag(m(y²+z²), m(x²+z²), m(x²+y²))/12`; sphere `2/5 m r² E`; `u`
    /// defaults to z). An inertia tensor must be positive semi-definite and
    /// its principal moments must satisfy the triangle inequality.
    ///
    /// # A Denavit–Hartenberg table
    ///
    /// ```toml
    /// name = "rp_arm"
    /// convention = "standard"          # or "modified" (Craig); see armdyn_model::dh
    ///
    /// [[dh]]
    /// name = "waist"
    /// joint = "revolute"               # θ = q + theta; "prismatic": d = q + d
    /// a = 0.0
    /// alpha = "pi/2"
    /// d = 0.4
    /// theta = 0.0
    /// [dh.link]                        # inertials in DH frame i
    /// mass = 3.0
    /// com = [0, -0.2, 0]
    /// inertia = { ixx = 0.04, iyy = 0.01, izz = 0.04 }
    ///
    /// [[dh]]
    /// joint = "prismatic"
    /// a = 0.0
    /// alpha = 0.0
    /// d = 0.2
    /// theta = 0.0
    /// limits = { lower = 0.0, upper = 0.5 }
    /// [dh.link]
    /// mass = 1.0
    /// shape = { rod = { length = 0.5 } }
    /// ```
    ///
    /// Either form may carry `[[muscles]]` ([`SpatialMuscleModel`] keeps them); they are
    /// checked here too, and their problems reported with the chain's.
    ///
    /// ```
    /// use armdyn_model::SpatialModel;
    ///
    /// let src = "[[joints]]\ntype = \"revolute\"\naxis = [0, 0, 2]\n[joints.link]\nmass = 1\nshape = \"point\"\ncom = [0.5, 0, 0]\n";
    /// let loaded = SpatialModel::from_toml_str_with_notes(src, "arm.toml").unwrap();
    /// assert_eq!(loaded.model.joints[0].axis, [0.0, 0.0, 1.0]);
    /// assert_eq!(loaded.notes[0].message, "joints[1].axis [0.0, 0.0, 2.0] has length 2; normalised to a unit vector");
    ///
    /// let bad = "[[joints]]\ntype = \"revolute\"\naxis = [0, 0, 1]\n[joints.link]\nmasss = 1\n";
    /// let err = SpatialModel::from_toml_str(bad, "arm.toml").unwrap_err();
    /// assert_eq!(err.to_string(), "arm.toml:5:1: unknown key `joints[1].link.masss`; did you mean `mass`?");
    /// ```
    pub fn from_toml_str_with_notes(
        source: &str,
        origin: &str,
    ) -> Result<Loaded<SpatialModel>, ModelError> {
        let tree = parse_document(source, origin)?;
        let stem = stem(origin);
        parse_tree(source, origin, &stem, &tree)
    }

    /// Reads a spatial model from a TOML file (see
    /// [`SpatialModel::from_toml_str_with_notes`]).
    pub fn from_file(path: &std::path::Path) -> Result<SpatialModel, ModelError> {
        let origin = path.display().to_string();
        let source = read(path)?;
        Self::from_toml_str(&source, &origin)
    }

    /// Writes the model as a `[[joints]]` file that
    /// [`SpatialModel::from_toml_str`] reads back to an equal model (DH
    /// tables and shapes are written as the joints and tensors they mean).
    pub fn to_toml_string(&self) -> String {
        to_toml_string(self)
    }
}

/// The text of a model file: an error names the path, or the line and column
/// of the first byte that is not UTF-8.
pub(crate) fn read(path: &std::path::Path) -> Result<String, ModelError> {
    let origin = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| ModelError::without_position(&origin, format!("cannot read {origin}: {e}")))?;
    crate::toml_front::utf8(&bytes, &origin).map(str::to_string)
}

fn parse_document<'s>(source: &'s str, origin: &str) -> Result<Spanned<DeTable<'s>>, ModelError> {
    DeTable::parse(source).map_err(|e| {
        let (line, column) = e.span().map_or((0, 0), |s| line_col(source, s.start));
        ModelError {
            origin: origin.to_string(),
            problems: vec![Problem {
                line,
                column,
                field: String::new(),
                message: format!("TOML syntax error: {}", e.message().trim_end()),
                kind: None,
            }],
        }
    })
}

/// A spatial model with the muscles of its `[[muscles]]` tables: the keys of a planar model's
/// muscles (see [`crate::muscles`]), with geometric path points in the chain's links, three
/// coordinates each in the link's frame, `link = "ground"` (or the base's name) for the base.
///
/// [`SpatialModel::from_toml_str`] checks the muscles too but keeps only the chain.
///
/// ```
/// use armdyn_model::{MusclePathSpec, SpatialMuscleModel};
///
/// let src = "[[joints]]\ntype = \"revolute\"\naxis = [0, 1, 0]\n\
///            [joints.link]\nname = \"arm\"\nmass = 1\ncom = [0, 0, -0.2]\n\
///            inertia = { ixx = 0.01, iyy = 0.01, izz = 0.001 }\n\
///            [[muscles]]\nname = \"flexor\"\nmax_isometric_force = 500\n\
///            optimal_fiber_length = 0.1\ntendon_slack_length = 0.2\n\
///            path = { points = [ { link = \"ground\", at = [0.03, 0, 0.05] },\n\
///                                { link = \"arm\", at = [0.02, 0, -0.25] } ] }\n";
/// let m = SpatialMuscleModel::from_toml_str(src, "arm.toml").unwrap();
/// assert!(matches!(&m.muscles[0].path, MusclePathSpec::SpatialPoints(p) if p.len() == 2));
///
/// let bad = src.replace("\"arm\", at", "\"hand\", at").replace("0, 0.05", "0.05");
/// let err = SpatialMuscleModel::from_toml_str(&bad, "arm.toml").unwrap_err();
/// assert_eq!(
///     err.to_string(),
///     "arm.toml:14:45: muscles[1].path.points[1].at needs three coordinates [x, y, z] in m, \
///      in its link's frame, got 2\n\
///      arm.toml:15:10: muscles[1].path.points[2].link: no link named `hand` (the links: \
///      base, arm; or \"ground\")"
/// );
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialMuscleModel {
    /// The chain.
    pub model: SpatialModel,
    /// Its muscles, in the file's order (possibly none).
    pub muscles: Vec<MuscleSpec>,
}

impl SpatialMuscleModel {
    /// Reads a spatial model (`[[joints]]` or a DH table) and its muscles from TOML source;
    /// every problem of either is reported at once, at its line and column.
    pub fn from_toml_str(source: &str, origin: &str) -> Result<SpatialMuscleModel, ModelError> {
        let tree = parse_document(source, origin)?;
        if !is_spatial(tree.get_ref()) {
            return Err(ModelError::without_position(
                origin,
                format!(
                    "{origin} is not a spatial model (it has no `joints`, `dh` or `convention`)"
                ),
            ));
        }
        parse_tree_with_muscles(source, origin, &stem(origin), &tree).map(|(l, muscles)| {
            SpatialMuscleModel {
                model: l.model,
                muscles,
            }
        })
    }

    /// Reads a spatial model file with its muscles (as [`SpatialMuscleModel::from_toml_str`]).
    pub fn from_file(path: &std::path::Path) -> Result<SpatialMuscleModel, ModelError> {
        let origin = path.display().to_string();
        Self::from_toml_str(&read(path)?, &origin)
    }
}

/// A model of either kind, as a file describes it.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyModel {
    /// A planar arm (`[[links]]`).
    Planar(Model),
    /// A spatial chain (`[[joints]]`, a DH table, or a URDF file).
    Spatial(SpatialModel),
}

impl AnyModel {
    /// Reads TOML source of either kind: a document with `joints`, `dh` or
    /// `convention` at the top level is spatial, any other is planar and
    /// reads exactly as [`Model::from_toml_str`].
    pub fn from_toml_str(source: &str, origin: &str) -> Result<AnyModel, ModelError> {
        let tree = parse_document(source, origin)?;
        if is_spatial(tree.get_ref()) {
            let stem = stem(origin);
            parse_tree(source, origin, &stem, &tree).map(|l| AnyModel::Spatial(l.model))
        } else {
            Model::from_toml_str(source, origin).map(AnyModel::Planar)
        }
    }

    /// Reads a model file: a `.urdf` file through [`crate::urdf`] (with its
    /// default root and tip), anything else as TOML of either kind.
    pub fn from_file(path: &std::path::Path) -> Result<AnyModel, ModelError> {
        let origin = path.display().to_string();
        let source = read(path)?;
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            crate::urdf::import(&source, &origin, &crate::urdf::Selection::default())
                .map(|l| AnyModel::Spatial(l.model))
        } else {
            Self::from_toml_str(&source, &origin)
        }
    }

    /// The spatial chain of either kind ([`SpatialModel::from_planar`] for a
    /// planar arm).
    pub fn to_spatial(&self) -> SpatialModel {
        match self {
            AnyModel::Planar(m) => SpatialModel::from_planar(m),
            AnyModel::Spatial(m) => m.clone(),
        }
    }
}

/// File stem of `origin` (the default model name), or empty when there is none.
pub(crate) fn stem(origin: &str) -> String {
    std::path::Path::new(origin)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}
