//! The spatial model reader, independent of the syntax it was written in.
//!
//! A front end turns its input into a tree of [`RawValue`]s, each tagged with
//! a location of its own choosing (the TOML loader: byte spans; the
//! `arm_dynamics!` macro: token spans), and [`spatial_from_raw`] reads the
//! `[[joints]]` or DH model from it. Every rule of the spatial model files —
//! known keys (with a near-miss suggestion), value kinds, ranges, the inertia
//! tensors, the chain's assembly — lives here once, so both front ends apply
//! exactly the same ones; every problem is collected and reported at the
//! location of the value it is about.

use nalgebra::{Matrix3, Vector3};

use crate::dh::{DhConvention, DhRow, DhTable};
use crate::ident::check_identifier;
use crate::spatial::{
    DEFAULT_SPATIAL_GRAVITY, Inertia, Joint, JointType, Limits, Origin, SpatialLink, SpatialModel,
    check_axis, check_limits, norm, unit_axis,
};
use crate::spatial_issue::{NameOf, ReadIssue, SpatialIssue};
use crate::{IssueKind, Located};

/// A value of a spatial model as written, before any check.
#[derive(Debug, Clone, PartialEq)]
pub enum RawValue<L> {
    /// An integer; `None` when it does not fit an `i64`.
    Integer(Option<f64>),
    /// A floating-point number (possibly infinite when written too large).
    Float(Option<f64>),
    /// A string (TOML) or an identifier or angle expression (the macro):
    /// names, joint types, `"pi/2"`.
    Text(String),
    /// A list `[…]`.
    Array(Vec<Node<L>>),
    /// A table `{ key = value, … }`.
    Table(RawTable<L>),
    /// A value of a kind that no key takes, named for messages (`"a boolean"`).
    Other(&'static str),
    /// A value that the front end could not read and has reported already:
    /// nothing more is said about it, and what depends on it is not built.
    Invalid,
}

/// A located value.
pub type Node<L> = Located<RawValue<L>, L>;

/// A table: its keys (located) and values, in the order written. Keys are
/// unique (a front end reports a repeated key itself).
#[derive(Debug, Clone, PartialEq)]
pub struct RawTable<L> {
    /// The entries.
    pub entries: Vec<(Located<String, L>, Node<L>)>,
}

impl<L> Default for RawTable<L> {
    fn default() -> RawTable<L> {
        RawTable {
            entries: Vec::new(),
        }
    }
}

impl<L> RawTable<L> {
    fn iter(&self) -> impl Iterator<Item = &(Located<String, L>, Node<L>)> {
        self.entries.iter()
    }
}

/// How the model was written, for the wording of messages: values and
/// examples are shown as the user writes them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// A model file: `type = "revolute"`, `[[joints]]`.
    Toml,
    /// Rust tokens in `arm_dynamics!`: `type: revolute`, `joints: [{ … }]`.
    Rust,
}

impl Dialect {
    /// A word the user wrote or may write, quoted as in the input.
    fn quote(self, s: &str) -> String {
        match self {
            Dialect::Toml => format!("{s:?}"),
            Dialect::Rust => format!("`{s}`"),
        }
    }

    /// Alternatives `"a", "b" or "c"` (or `` `a`, `b` or `c` ``).
    fn either(self, words: &[&str]) -> String {
        let quoted: Vec<String> = words.iter().map(|w| self.quote(w)).collect();
        match quoted.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => quoted.join(""),
        }
    }

    /// A TOML example such as `axis = [0, 0, 1]`, in this dialect.
    fn example(self, toml: &str) -> String {
        match self {
            Dialect::Toml => toml.to_string(),
            Dialect::Rust => format!("`{}`", toml.replace(" = ", ": ").replace('"', "")),
        }
    }

    /// The name of a value's kind.
    fn kind<L>(self, v: &RawValue<L>) -> &'static str {
        match (v, self) {
            (RawValue::Text(_), Dialect::Toml) => "a string",
            (RawValue::Text(_), Dialect::Rust) => "an identifier",
            (RawValue::Integer(_), Dialect::Toml) => "an integer",
            (RawValue::Float(_), Dialect::Toml) => "a float",
            (RawValue::Integer(_) | RawValue::Float(_), Dialect::Rust) => "a number",
            (RawValue::Array(_), _) => "an array",
            (RawValue::Table(_), _) => "a table",
            (RawValue::Other(what), _) => what,
            (RawValue::Invalid, _) => "an unreadable value",
        }
    }
}

/// A problem or note: where, the field it is about, and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct RawProblem<L> {
    /// Location of the offending value (or of its enclosing table).
    pub at: L,
    /// Path of the field, e.g. `joints[2].link.mass` (1-based).
    pub field: String,
    /// What is wrong, naming the field, in the dialect's wording.
    pub message: String,
    /// What is wrong, with the values it is about: always present for a problem, absent for
    /// a note.
    pub kind: Option<IssueKind>,
}

/// A spatial model read from a raw tree, with notes on what was done on the
/// user's behalf (axes normalised).
#[derive(Debug, Clone, PartialEq)]
pub struct RawLoaded<L> {
    /// The model.
    pub model: SpatialModel,
    /// The notes.
    pub notes: Vec<RawProblem<L>>,
}

/// Collected problems and notes.
struct Ctx<L> {
    dialect: Dialect,
    problems: Vec<RawProblem<L>>,
    notes: Vec<RawProblem<L>>,
}

impl<L: Clone> Ctx<L> {
    fn err(&mut self, at: &L, field: &str, message: String, kind: impl Into<IssueKind>) {
        self.problems.push(RawProblem {
            at: at.clone(),
            field: field.to_string(),
            message,
            kind: Some(kind.into()),
        });
    }

    /// Reports a problem in the wording of its kind's `Display`.
    fn kind(&mut self, at: &L, field: &str, kind: impl Into<IssueKind>) {
        let kind = kind.into();
        self.err(at, field, kind.to_string(), kind);
    }

    fn note(&mut self, at: &L, field: &str, message: String) {
        self.notes.push(RawProblem {
            at: at.clone(),
            field: field.to_string(),
            message,
            kind: None,
        });
    }

    /// Reports that `v` is of the wrong kind (`expected`, e.g. "must be a
    /// number"), unless it is a value already reported.
    fn mismatch(&mut self, v: &Node<L>, field: &str, expected: &str) {
        if !matches!(v.value, RawValue::Invalid) {
            let got = self.dialect.kind(&v.value);
            let message = format!("{field} {expected}, got {got}");
            let kind = ReadIssue::WrongKind {
                field: field.to_string(),
                expected: expected.to_string(),
                got,
            };
            self.err(&v.at, field, message, kind);
        }
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// A table being read: remembers its path and location.
struct Table<'a, L> {
    table: &'a RawTable<L>,
    at: L,
    path: String,
}

impl<'a, L: Clone> Table<'a, L> {
    /// Reports every key not in `keys`, with a suggestion when one is close.
    fn check_keys(&self, ctx: &mut Ctx<L>, keys: &[&'static str], hint: &str) {
        for (k, _) in self.table.iter() {
            let key = k.value.as_str();
            if keys.contains(&key) {
                continue;
            }
            let field = join(&self.path, key);
            let best = keys
                .iter()
                .map(|c| (strsim::damerau_levenshtein(key, c), *c))
                .min();
            let close = best
                .filter(|(d, _)| *d <= 2.max(key.len() / 3))
                .map(|(_, c)| c);
            let suggestion = match close {
                Some(c) => format!("; did you mean `{c}`?"),
                None => format!("; expected one of {}", list(keys)),
            };
            let kind = ReadIssue::UnknownKey {
                field: field.clone(),
                suggestion: close,
            };
            ctx.err(
                &k.at,
                &field,
                format!("unknown key `{field}`{suggestion}{hint}"),
                kind,
            );
        }
    }

    fn get(&self, key: &str) -> Option<&'a Node<L>> {
        self.table
            .iter()
            .find(|(k, _)| k.value.as_str() == key)
            .map(|(_, v)| v)
    }

    fn field(&self, key: &str) -> String {
        join(&self.path, key)
    }

    fn missing(&self, ctx: &mut Ctx<L>, key: &str, hint: &str) {
        let field = self.field(key);
        let kind = ReadIssue::Missing {
            field: field.clone(),
        };
        ctx.err(&self.at, &field, format!("{field} is missing{hint}"), kind);
    }

    fn number(&self, ctx: &mut Ctx<L>, key: &str) -> Option<f64> {
        let v = self.get(key)?;
        number(ctx, v, &self.field(key))
    }

    /// A number or an angle expression such as `"pi/2"`.
    fn angle(&self, ctx: &mut Ctx<L>, key: &str) -> Option<f64> {
        let v = self.get(key)?;
        angle(ctx, v, &self.field(key))
    }

    fn string(&self, ctx: &mut Ctx<L>, key: &str) -> Option<(String, L)> {
        let v = self.get(key)?;
        match &v.value {
            RawValue::Text(s) => Some((s.to_string(), v.at.clone())),
            _ => {
                let field = self.field(key);
                let expected = match ctx.dialect {
                    Dialect::Toml => "must be a string",
                    Dialect::Rust => "must be an identifier",
                };
                ctx.mismatch(v, &field, expected);
                None
            }
        }
    }

    fn sub(&self, ctx: &mut Ctx<L>, key: &str) -> Option<Table<'a, L>> {
        let v = self.get(key)?;
        as_table(ctx, v, self.field(key))
    }
}

fn list(keys: &[&str]) -> String {
    keys.iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn as_table<'a, L: Clone>(ctx: &mut Ctx<L>, v: &'a Node<L>, path: String) -> Option<Table<'a, L>> {
    match &v.value {
        RawValue::Table(t) => Some(Table {
            table: t,
            at: v.at.clone(),
            path,
        }),
        _ => {
            ctx.mismatch(v, &path, "must be a table");
            None
        }
    }
}

fn number<L: Clone>(ctx: &mut Ctx<L>, v: &Node<L>, field: &str) -> Option<f64> {
    let parsed = match &v.value {
        RawValue::Integer(i) | RawValue::Float(i) => *i,
        _ => {
            ctx.mismatch(v, field, "must be a number");
            return None;
        }
    };
    match parsed {
        Some(x) if x.is_finite() => match crate::raw::check_magnitude(field, unit_of(field), x) {
            Ok(()) => Some(x),
            Err(kind) => {
                ctx.kind(&v.at, field, kind);
                None
            }
        },
        Some(x) => {
            let kind = IssueKind::NotFinite {
                field: field.to_string(),
                value: x,
            };
            ctx.kind(&v.at, field, kind);
            None
        }
        None => {
            let kind = ReadIssue::Unrepresentable {
                field: field.to_string(),
            };
            ctx.kind(&v.at, field, kind);
            None
        }
    }
}

/// The unit of a spatial model value, from its field's last key
/// (`joints[2].link.mass` → kg); empty where it depends on the joint.
pub(crate) fn unit_of(field: &str) -> &'static str {
    let key = field.trim_end_matches(|c: char| c == ']' || c.is_ascii_digit() || c == '[');
    match key.rsplit('.').next().unwrap_or(key) {
        "mass" => "kg",
        "com" | "xyz" | "a" | "d" | "length" | "radius" | "size" => "m",
        "ixx" | "iyy" | "izz" | "ixy" | "ixz" | "iyz" => "kg·m²",
        "rpy" | "alpha" | "theta" => "rad",
        "gravity" => "m/s²",
        _ => "",
    }
}

/// Parses `[-][k*]pi[/n]` (spaces allowed), e.g. `pi/2`, `-pi`, `3*pi/4`.
fn parse_angle(s: &str) -> Option<f64> {
    let t: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    let (sign, t) = match t.strip_prefix('-') {
        Some(rest) => (-1.0, rest.to_string()),
        None => (1.0, t.strip_prefix('+').unwrap_or(&t).to_string()),
    };
    let (num, rest) = match t.split_once("*") {
        Some((k, rest)) => (k.parse::<u32>().ok()?, rest),
        None => (1, t.as_str()),
    };
    let (pi, den) = match rest.split_once('/') {
        Some((pi, n)) => (pi, n.parse::<u32>().ok().filter(|n| *n > 0)?),
        None => (rest, 1),
    };
    if pi != "pi" {
        return None;
    }
    Some(sign * f64::from(num) * std::f64::consts::PI / f64::from(den))
}

fn angle<L: Clone>(ctx: &mut Ctx<L>, v: &Node<L>, field: &str) -> Option<f64> {
    if let RawValue::Text(s) = &v.value {
        return match parse_angle(s) {
            Some(a) => Some(a),
            None => {
                let message = format!(
                    "{field} must be a number (rad) or an expression like {}, got {}",
                    ["pi/2", "-pi", "3*pi/4"]
                        .map(|w| ctx.dialect.quote(w))
                        .join(", "),
                    ctx.dialect.quote(s)
                );
                let kind = ReadIssue::NotANumber {
                    field: field.to_string(),
                    text: s.clone(),
                };
                ctx.err(&v.at, field, message, kind);
                None
            }
        };
    }
    number(ctx, v, field)
}

/// Three numbers (or angles when `angles`).
fn vec3<L: Clone>(ctx: &mut Ctx<L>, v: &Node<L>, field: &str, angles: bool) -> Option<[f64; 3]> {
    let RawValue::Array(items) = &v.value else {
        ctx.mismatch(v, field, "must be an array of 3 numbers");
        return None;
    };
    if items.len() != 3 {
        let kind = ReadIssue::Count {
            field: field.to_string(),
            expected: 3,
            got: items.len(),
        };
        ctx.err(
            &v.at,
            field,
            format!(
                "{field} must be an array of 3 numbers, got {} entries",
                items.len()
            ),
            kind,
        );
        return None;
    }
    let mut out = [0.0; 3];
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        let f = format!("{field}[{}]", i + 1);
        let x = if angles {
            angle(ctx, item, &f)
        } else {
            number(ctx, item, &f)
        };
        match x {
            Some(x) => out[i] = x,
            None => ok = false,
        }
    }
    ok.then_some(out)
}

fn origin<L: Clone>(ctx: &mut Ctx<L>, t: &Table<'_, L>, key: &str) -> Option<Origin> {
    let Some(o) = t.sub(ctx, key) else {
        return t.get(key).is_none().then_some(Origin::IDENTITY);
    };
    o.check_keys(ctx, &["xyz", "rpy"], "");
    let xyz = match o.get("xyz") {
        Some(v) => vec3(ctx, v, &o.field("xyz"), false),
        None => Some([0.0; 3]),
    };
    let rpy = match o.get("rpy") {
        Some(v) => vec3(ctx, v, &o.field("rpy"), true),
        None => Some([0.0; 3]),
    };
    Some(Origin {
        xyz: xyz?,
        rpy: rpy?,
    })
}

fn non_negative<L: Clone>(
    ctx: &mut Ctx<L>,
    t: &Table<'_, L>,
    key: &str,
    unit: &'static str,
) -> Option<f64> {
    let v = t.number(ctx, key)?;
    if v >= 0.0 {
        return Some(v);
    }
    let field = t.field(key);
    let kind = IssueKind::Negative {
        field: field.clone(),
        unit,
        value: v,
    };
    ctx.err(
        &t.get(key)?.at,
        &field,
        format!("{field} must be >= 0 {unit}, got {v}"),
        kind,
    );
    None
}

fn identifier<L: Clone>(ctx: &mut Ctx<L>, t: &Table<'_, L>, key: &str) -> Option<(String, L)> {
    let (s, at) = t.string(ctx, key)?;
    if let Err(why) = check_identifier(&s) {
        let field = t.field(key);
        let shown = ctx.dialect.quote(&s);
        let kind = SpatialIssue::Name {
            field: field.clone(),
            name: s.clone(),
            reason: why,
        };
        ctx.err(&at, &field, format!("{field} {shown} {why}"), kind);
    }
    Some((s, at))
}

const LINK_KEYS: &[&str] = &["name", "mass", "com", "inertia", "shape"];
const INERTIA_KEYS: &[&str] = &["ixx", "iyy", "izz", "ixy", "ixz", "iyz"];
const SHAPES: &[&str] = &["point", "rod", "cylinder", "box", "sphere"];

/// Reads a `link` table. A link with nothing but a name is massless.
fn link<L: Clone>(
    ctx: &mut Ctx<L>,
    parent: &Table<'_, L>,
    default_name: String,
) -> Option<(SpatialLink, L)> {
    let Some(t) = parent.sub(ctx, "link") else {
        return parent
            .get("link")
            .is_none()
            .then(|| (SpatialLink::massless(default_name), parent.at.clone()));
    };
    t.check_keys(ctx, LINK_KEYS, "");
    let name = identifier(ctx, &t, "name")
        .map(|(n, _)| n)
        .unwrap_or(default_name);
    let has_inertials = ["mass", "com", "inertia", "shape"]
        .iter()
        .any(|k| t.get(k).is_some());
    if !has_inertials {
        return Some((SpatialLink::massless(name), t.at.clone()));
    }
    let mass = match t.get("mass") {
        None => {
            t.missing(
                ctx,
                "mass",
                " (leave out com, inertia and shape for a massless link)",
            );
            None
        }
        Some(v) => match number(ctx, v, &t.field("mass")) {
            Some(m) if m > 0.0 => Some(m),
            Some(m) => {
                let field = t.field("mass");
                let kind = IssueKind::NotPositive {
                    field: field.clone(),
                    unit: "kg",
                    value: m,
                };
                ctx.err(
                    &v.at,
                    &field,
                    format!(
                        "{field} must be > 0 kg, got {m} (leave out mass, com, inertia and shape for a massless link)"
                    ),
                    kind,
                );
                None
            }
            None => None,
        },
    };
    let com = match t.get("com") {
        Some(v) => vec3(ctx, v, &t.field("com"), false),
        None => Some([0.0; 3]),
    };
    let inertia = match (t.get("inertia"), t.get("shape")) {
        (Some(_), Some(s)) => {
            let field = t.path.clone();
            let kind = IssueKind::InertiaAndShape {
                link: field.clone(),
            };
            ctx.err(
                &s.at,
                &field,
                format!("{field}: give either `inertia` or `shape`, not both"),
                kind,
            );
            None
        }
        (None, None) => {
            let field = t.field("inertia");
            let kind = IssueKind::NoInertia {
                link: t.path.clone(),
            };
            ctx.err(
                &t.at,
                &field,
                format!("{}: missing `inertia` (or `shape`)", t.path),
                kind,
            );
            None
        }
        (Some(v), None) => inertia(ctx, v, &t.field("inertia")),
        (None, Some(v)) => shape(ctx, v, &t.field("shape"), mass?),
    };
    let (mass, com, inertia) = (mass?, com?, inertia?);
    Some((
        SpatialLink {
            name,
            mass,
            com,
            inertia,
        },
        t.at.clone(),
    ))
}

fn inertia<L: Clone>(ctx: &mut Ctx<L>, v: &Node<L>, field: &str) -> Option<Inertia> {
    let t = as_table(ctx, v, field.to_string())?;
    t.check_keys(ctx, INERTIA_KEYS, "");
    let mut values = [0.0; 6];
    let mut ok = true;
    for (i, key) in INERTIA_KEYS.iter().enumerate() {
        match t.get(key) {
            Some(_) => match t.number(ctx, key) {
                Some(x) => values[i] = x,
                None => ok = false,
            },
            None if i < 3 => {
                t.missing(
                    ctx,
                    key,
                    " (the products of inertia ixy, ixz, iyz default to 0)",
                );
                ok = false;
            }
            None => {}
        }
    }
    if !ok {
        return None;
    }
    let [ixx, iyy, izz, ixy, ixz, iyz] = values;
    let inertia = Inertia {
        ixx,
        iyy,
        izz,
        ixy,
        ixz,
        iyz,
    };
    match inertia.check() {
        Ok(()) => Some(inertia),
        Err(why) => {
            let kind = SpatialIssue::Inertia {
                field: field.to_string(),
                problem: why,
            };
            ctx.err(&v.at, field, format!("{field} {why}"), kind);
            None
        }
    }
}

/// A positive length in a shape table.
fn positive<L: Clone>(ctx: &mut Ctx<L>, t: &Table<'_, L>, key: &str, hint: &str) -> Option<f64> {
    let Some(v) = t.get(key) else {
        t.missing(ctx, key, hint);
        return None;
    };
    let x = number(ctx, v, &t.field(key))?;
    if x > 0.0 {
        Some(x)
    } else {
        let field = t.field(key);
        let kind = IssueKind::NotPositive {
            field: field.clone(),
            unit: "m",
            value: x,
        };
        ctx.kind(&v.at, &field, kind);
        None
    }
}

/// The unit axis of a rod or cylinder (default z).
fn shape_axis<L: Clone>(ctx: &mut Ctx<L>, t: &Table<'_, L>) -> Option<Vector3<f64>> {
    let Some(v) = t.get("axis") else {
        return Some(Vector3::z());
    };
    let field = t.field("axis");
    let a = vec3(ctx, v, &field, false)?;
    match check_axis(a) {
        Ok(()) => Some(Vector3::from(unit_axis(a))),
        Err(why) => {
            let kind = SpatialIssue::Axis {
                field: field.clone(),
                problem: why,
            };
            ctx.err(&v.at, &field, format!("{field} {why}"), kind);
            None
        }
    }
}

/// The inertia about the centre of mass of a body of mass `m` with a
/// standard shape centred on it (axes of the link frame):
///
/// * `"point"`: 0;
/// * `{ rod = { length = L, axis = u } }`: thin rod, `m L²/12 (E − u uᵀ)`;
/// * `{ cylinder = { radius = r, length = h, axis = u } }`: solid cylinder,
///   `m(3r² + h²)/12 (E − u uᵀ) + m r²/2 u uᵀ`;
/// * `{ box = { size = [a, b, c] } }`: solid box with edges along x, y, z,
///   `diag(m(b²+c²), m(a²+c²), m(a²+b²))/12`;
/// * `{ sphere = { radius = r } }`: solid ball, `2/5 m r² E`.
///
/// `u` defaults to `[0, 0, 1]` and is normalised.
fn shape<L: Clone>(ctx: &mut Ctx<L>, v: &Node<L>, field: &str, m: f64) -> Option<Inertia> {
    let bad = |ctx: &mut Ctx<L>| {
        if matches!(v.value, RawValue::Invalid) {
            return;
        }
        let d = ctx.dialect;
        ctx.err(
            &v.at,
            field,
            format!(
                "{field} must be {} or a table with one of {}, e.g. {}",
                d.quote("point"),
                list(&SHAPES[1..]),
                d.example("{ cylinder = { radius = 0.04, length = 0.3 } }")
            ),
            ReadIssue::Shape {
                field: field.to_string(),
            },
        )
    };
    let (kind, body) = match &v.value {
        RawValue::Text(s) if s == "point" => return Some(Inertia::ZERO),
        RawValue::Table(t) if t.entries.len() == 1 => {
            let (k, body) = t.iter().next().expect("one entry");
            (k.value.to_string(), body)
        }
        _ => {
            bad(ctx);
            return None;
        }
    };
    let path = format!("{field}.{kind}");
    if !SHAPES[1..].contains(&kind.as_str()) {
        let t = as_table(ctx, v, field.to_string())?;
        t.check_keys(ctx, &SHAPES[1..], "");
        return None;
    }
    let t = as_table(ctx, body, path)?;
    let perpendicular = |u: Vector3<f64>, across: f64, along: f64| {
        let uu = u * u.transpose();
        Inertia::from_matrix(&(across * (Matrix3::identity() - uu) + along * uu))
    };
    match kind.as_str() {
        "rod" => {
            t.check_keys(ctx, &["length", "axis"], "");
            let l = positive(ctx, &t, "length", "");
            let u = shape_axis(ctx, &t);
            Some(perpendicular(u?, m * l? * l? / 12.0, 0.0))
        }
        "cylinder" => {
            t.check_keys(ctx, &["radius", "length", "axis"], "");
            let r = positive(ctx, &t, "radius", "");
            let h = positive(ctx, &t, "length", "");
            let u = shape_axis(ctx, &t);
            let (r, h) = (r?, h?);
            Some(perpendicular(
                u?,
                m * (3.0 * r * r + h * h) / 12.0,
                m * r * r / 2.0,
            ))
        }
        "box" => {
            t.check_keys(ctx, &["size"], "");
            let Some(sv) = t.get("size") else {
                t.missing(ctx, "size", " (edge lengths [x, y, z] in m)");
                return None;
            };
            let [a, b, c] = vec3(ctx, sv, &t.field("size"), false)?;
            if a <= 0.0 || b <= 0.0 || c <= 0.0 {
                let f = t.field("size");
                let kind = ReadIssue::BoxSize {
                    field: f.clone(),
                    size: [a, b, c],
                };
                ctx.kind(&sv.at.clone(), &f, kind);
                return None;
            }
            Some(Inertia::diagonal(
                m * (b * b + c * c) / 12.0,
                m * (a * a + c * c) / 12.0,
                m * (a * a + b * b) / 12.0,
            ))
        }
        _ => {
            t.check_keys(ctx, &["radius"], "");
            let r = positive(ctx, &t, "radius", "")?;
            let i = 0.4 * m * r * r;
            Some(Inertia::diagonal(i, i, i))
        }
    }
}

fn limits<L: Clone>(ctx: &mut Ctx<L>, t: &Table<'_, L>) -> Option<Limits> {
    let Some(l) = t.sub(ctx, "limits") else {
        return t.get("limits").is_none().then(Limits::default);
    };
    l.check_keys(ctx, &["lower", "upper", "velocity", "effort"], "");
    let mut ok = true;
    let mut read = |key: &str| match l.get(key) {
        None => None,
        Some(_) => {
            let x = l.angle(ctx, key);
            ok &= x.is_some();
            x
        }
    };
    let limits = Limits {
        lower: read("lower"),
        upper: read("upper"),
        velocity: read("velocity"),
        effort: read("effort"),
    };
    ok.then_some(limits)
}

/// Checks the joint-type-dependent rules of the limits at their table.
fn check_joint_limits<L: Clone>(
    ctx: &mut Ctx<L>,
    t: &Table<'_, L>,
    limits: &Limits,
    kind: JointType,
) {
    let Some(l) = t.get("limits") else { return };
    for (why, name) in check_limits(limits, kind) {
        let field = format!("{}.{name}", t.field("limits"));
        let at = match &l.value {
            RawValue::Table(tt) => Some(tt),
            _ => None,
        }
        .and_then(|tt| {
            tt.iter()
                .find(|(k, _)| k.value.as_str() == name)
                .map(|(_, v)| v.at.clone())
        })
        .unwrap_or_else(|| l.at.clone());
        let kind = SpatialIssue::Limit {
            field: field.clone(),
            problem: why,
        };
        ctx.err(&at, &field, format!("{field} {why}"), kind);
    }
}

/// The joint types, as written.
const JOINT_TYPES: &[&str] = &["revolute", "continuous", "prismatic", "fixed"];
const JOINT_KEYS: &[&str] = &[
    "name", "type", "origin", "axis", "damping", "limits", "link",
];
const TOP_KEYS_JOINTS: &[&str] = &["name", "gravity", "base", "tip", "joints"];
const TOP_KEYS_DH: &[&str] = &["name", "gravity", "base", "tip", "convention", "dh"];
const DH_KEYS: &[&str] = &[
    "name", "joint", "a", "alpha", "d", "theta", "damping", "limits", "link",
];

/// The `[[joints]]` or `[[dh]]` array: its tables and location.
fn rows<'a, L: Clone>(
    ctx: &mut Ctx<L>,
    root: &Table<'a, L>,
    key: &str,
) -> Vec<(usize, Table<'a, L>)> {
    let Some(v) = root.get(key) else {
        return Vec::new();
    };
    match &v.value {
        RawValue::Array(items) => items
            .iter()
            .enumerate()
            .filter_map(|(i, item)| {
                as_table(ctx, item, format!("{key}[{}]", i + 1)).map(|t| (i + 1, t))
            })
            .collect(),
        _ => {
            let expected = match ctx.dialect {
                Dialect::Toml => format!("must be an array of tables ([[{key}]])"),
                Dialect::Rust => format!("must be a list of tables `{key}: [{{ … }}, …]`"),
            };
            ctx.mismatch(v, key, &expected);
            Vec::new()
        }
    }
}

fn joint<L: Clone>(ctx: &mut Ctx<L>, t: &Table<'_, L>, index: usize) -> Option<Joint> {
    t.check_keys(ctx, JOINT_KEYS, "");
    let name = identifier(ctx, t, "name")
        .map(|(n, _)| n)
        .unwrap_or_else(|| format!("joint{index}"));
    let kind = match t.string(ctx, "type") {
        None => {
            if t.get("type").is_none() {
                let hint = format!(" ({})", ctx.dialect.either(JOINT_TYPES));
                t.missing(ctx, "type", &hint);
            }
            None
        }
        Some((s, at)) => match JointType::parse(&s) {
            Some(k) => Some(k),
            None => {
                let field = t.field("type");
                let d = ctx.dialect;
                let (why, kind) = match s.as_str() {
                    "floating" | "planar" => (
                        format!(
                            "{field} {} is not supported: a serial chain has one coordinate per joint",
                            d.quote(&s)
                        ),
                        ReadIssue::UnsupportedJointType {
                            field: field.clone(),
                            got: s.clone(),
                        },
                    ),
                    _ => (
                        format!(
                            "{field} must be {}, got {}",
                            d.either(JOINT_TYPES),
                            d.quote(&s)
                        ),
                        ReadIssue::UnknownJointType {
                            field: field.clone(),
                            got: s.clone(),
                        },
                    ),
                };
                ctx.err(&at, &field, why, kind);
                None
            }
        },
    };
    let origin = origin(ctx, t, "origin");
    let axis = match (t.get("axis"), kind) {
        (Some(v), Some(JointType::Fixed)) => {
            let field = t.field("axis");
            let kind = ReadIssue::OnFixedJoint {
                field: field.clone(),
            };
            ctx.kind(&v.at, &field, kind);
            None
        }
        (Some(v), _) => {
            let field = t.field("axis");
            let a = vec3(ctx, v, &field, false);
            match a.map(|a| (a, check_axis(a))) {
                Some((a, Ok(()))) => {
                    let n = norm(a);
                    if (n - 1.0).abs() > 1e-12 {
                        ctx.note(
                            &v.at,
                            &field,
                            format!("{field} {a:?} has length {n}; normalised to a unit vector"),
                        );
                    }
                    Some(unit_axis(a))
                }
                Some((_, Err(why))) => {
                    let kind = SpatialIssue::Axis {
                        field: field.clone(),
                        problem: why,
                    };
                    ctx.err(&v.at, &field, format!("{field} {why}"), kind);
                    None
                }
                None => None,
            }
        }
        (None, Some(JointType::Fixed)) => Some([1.0, 0.0, 0.0]),
        (None, Some(_)) => {
            let hint = format!(
                " (the unit direction in the joint frame, e.g. {})",
                ctx.dialect.example("axis = [0, 0, 1]")
            );
            t.missing(ctx, "axis", &hint);
            None
        }
        (None, None) => None,
    };
    let damping = match (t.get("damping"), kind) {
        (Some(v), Some(JointType::Fixed)) => {
            let field = t.field("damping");
            let kind = ReadIssue::OnFixedJoint {
                field: field.clone(),
            };
            ctx.kind(&v.at, &field, kind);
            None
        }
        (Some(_), Some(JointType::Prismatic)) => non_negative(ctx, t, "damping", "N·s/m"),
        (Some(_), _) => non_negative(ctx, t, "damping", "N·m·s/rad"),
        (None, _) => Some(0.0),
    };
    let limits = limits(ctx, t);
    if let (Some(l), Some(k)) = (&limits, kind) {
        check_joint_limits(ctx, t, l, k);
    }
    let link = link(ctx, t, format!("link{index}"));
    Some(Joint {
        name,
        kind: kind?,
        origin: origin?,
        axis: axis?,
        damping: damping?,
        limits: limits?,
        link: link?.0,
    })
}

fn dh_row<L: Clone>(ctx: &mut Ctx<L>, t: &Table<'_, L>, index: usize) -> Option<DhRow> {
    t.check_keys(ctx, DH_KEYS, "");
    let name = identifier(ctx, t, "name")
        .map(|(n, _)| n)
        .unwrap_or_else(|| format!("joint{index}"));
    let joint = match t.string(ctx, "joint") {
        None => {
            if t.get("joint").is_none() {
                let hint = format!(
                    " ({}: which of theta and d is the joint variable)",
                    ctx.dialect.either(&["revolute", "prismatic"])
                );
                t.missing(ctx, "joint", &hint);
            }
            None
        }
        Some((s, at)) => match JointType::parse(&s) {
            Some(k) if k.is_movable() => Some(k),
            _ => {
                let field = t.field("joint");
                let d = ctx.dialect;
                let kind = ReadIssue::UnknownJointType {
                    field: field.clone(),
                    got: s.clone(),
                };
                ctx.err(
                    &at,
                    &field,
                    format!(
                        "{field} must be {}, got {}",
                        d.either(&JOINT_TYPES[..3]),
                        d.quote(&s)
                    ),
                    kind,
                );
                None
            }
        },
    };
    let mut values = [0.0; 4];
    let mut ok = true;
    for (i, key) in ["a", "alpha", "d", "theta"].iter().enumerate() {
        match t.get(key) {
            None => {
                t.missing(ctx, key, " (write 0 for a zero entry)");
                ok = false;
            }
            Some(_) => {
                let x = if i % 2 == 1 {
                    t.angle(ctx, key)
                } else {
                    t.number(ctx, key)
                };
                match x {
                    Some(x) => values[i] = x,
                    None => ok = false,
                }
            }
        }
    }
    let unit = if joint == Some(JointType::Prismatic) {
        "N·s/m"
    } else {
        "N·m·s/rad"
    };
    let damping = match t.get("damping") {
        Some(_) => non_negative(ctx, t, "damping", unit),
        None => Some(0.0),
    };
    let limits = limits(ctx, t);
    if let (Some(l), Some(k)) = (&limits, joint) {
        check_joint_limits(ctx, t, l, k);
    }
    let link = link(ctx, t, format!("link{index}"));
    let [a, alpha, d, theta] = values;
    ok.then_some(())?;
    Some(DhRow {
        name,
        joint: joint?,
        a,
        alpha,
        d,
        theta,
        damping: damping?,
        limits: limits?,
        link: link?.0,
    })
}

/// Checks the names of a finished model for duplicates and reports each at
/// the place the chain's table begins.
fn check_names<L: Clone>(
    ctx: &mut Ctx<L>,
    model: &SpatialModel,
    tables: &[L],
    fallback: &L,
    key: &str,
) {
    let mut joints = std::collections::HashMap::new();
    let mut links = std::collections::HashMap::from([(model.base.clone(), 0usize)]);
    for (i, j) in model.joints.iter().enumerate() {
        let at = tables.get(i).unwrap_or(fallback).clone();
        if let Some(first) = joints.insert(j.name.clone(), i + 1) {
            let f = format!("{key}[{}].name", i + 1);
            let kind = SpatialIssue::DuplicateName {
                of: NameOf::Joint,
                name: j.name.clone(),
            };
            ctx.err(
                &at,
                &f,
                format!("duplicate joint name `{}` (also {key}[{first}])", j.name),
                kind,
            );
        }
        if let Some(first) = links.insert(j.link.name.clone(), i + 1) {
            let f = format!("{key}[{}].link.name", i + 1);
            let also = if first == 0 {
                "the base".to_string()
            } else {
                format!("{key}[{first}].link")
            };
            let kind = SpatialIssue::DuplicateName {
                of: NameOf::Link,
                name: j.link.name.clone(),
            };
            ctx.err(
                &at,
                &f,
                format!("duplicate link name `{}` (also {also})", j.link.name),
                kind,
            );
        }
    }
}

/// Whether a model's top-level keys make it spatial (`joints`, `dh` or
/// `convention`) rather than planar.
pub fn is_spatial_key(key: &str) -> bool {
    matches!(key, "joints" | "dh" | "convention")
}

/// Reads a spatial model — `joints` in URDF semantics or a DH table, with
/// the keys and rules of the model files (see
/// [`SpatialModel::from_toml_str_with_notes`]) — from a raw tree.
///
/// `root` is the top-level table and `root_at` the location used for
/// problems about the model as a whole; `default_name` is the model name when
/// there is no `name` (the TOML loader passes the file stem). Returns every
/// problem found; the list is empty only when all of them are about values
/// marked [`RawValue::Invalid`] (reported by the front end already).
pub fn spatial_from_raw<L: Clone>(
    root: &RawTable<L>,
    root_at: &L,
    default_name: &str,
    dialect: Dialect,
) -> Result<RawLoaded<L>, Vec<RawProblem<L>>> {
    let mut ctx = Ctx {
        dialect,
        problems: Vec::new(),
        notes: Vec::new(),
    };
    let d = dialect;
    let root = Table {
        table: root,
        at: root_at.clone(),
        path: String::new(),
    };
    let at_key = |key: &str| {
        root.get(key)
            .map_or_else(|| root.at.clone(), |v| v.at.clone())
    };
    let is_dh = root.get("dh").is_some() || root.get("convention").is_some();
    if is_dh && root.get("joints").is_some() {
        let message = match d {
            Dialect::Toml => {
                "a model is either `[[joints]]` or a DH table (`convention` and `[[dh]]`), not both"
            }
            Dialect::Rust => {
                "a model is either `joints` or a DH table (`convention` and `dh`), not both"
            }
        };
        ctx.err(
            &at_key("joints"),
            "joints",
            message.into(),
            ReadIssue::JointsAndDh,
        );
    }
    root.check_keys(
        &mut ctx,
        if is_dh { TOP_KEYS_DH } else { TOP_KEYS_JOINTS },
        "",
    );
    let name = match identifier(&mut ctx, &root, "name") {
        Some((n, _)) => Some(n),
        None if root.get("name").is_some() => None,
        None => {
            if let Err(why) = check_identifier(default_name) {
                let source = match d {
                    Dialect::Toml => "the file name",
                    Dialect::Rust => "the type's name",
                };
                let kind = IssueKind::DefaultName {
                    name: default_name.to_string(),
                    reason: why,
                };
                ctx.err(
                    &root.at,
                    "name",
                    format!(
                        "the model has no `name` and the default {} (taken from {source}) {why}; set `name`",
                        d.quote(default_name)
                    ),
                    kind,
                );
            }
            Some(default_name.to_string())
        }
    };
    let base = match identifier(&mut ctx, &root, "base") {
        Some((b, _)) => b,
        None => "base".to_string(),
    };
    let gravity = match root.get("gravity") {
        None => Some(DEFAULT_SPATIAL_GRAVITY),
        Some(v) if matches!(&v.value, RawValue::Integer(_) | RawValue::Float(_)) => {
            ctx.err(
                &v.at,
                "gravity",
                "gravity of a spatial model is a vector [gx, gy, gz] in m/s² in the base frame, e.g. [0, 0, -9.81]".into(),
                ReadIssue::GravityNotVector,
            );
            None
        }
        Some(v) => vec3(&mut ctx, v, "gravity", false),
    };
    let tip = origin(&mut ctx, &root, "tip");

    let key = if is_dh { "dh" } else { "joints" };
    let tables = rows(&mut ctx, &root, key);
    let spans: Vec<L> = tables.iter().map(|(_, t)| t.at.clone()).collect();
    let model = if is_dh {
        let convention = match root.string(&mut ctx, "convention") {
            Some((s, at)) => match s.as_str() {
                "standard" => Some(DhConvention::Standard),
                "modified" | "craig" => Some(DhConvention::Modified),
                _ => {
                    let kind = ReadIssue::Convention { got: s.clone() };
                    ctx.err(
                        &at,
                        "convention",
                        format!(
                            "convention must be {} (Craig), got {}",
                            d.either(&["standard", "modified"]),
                            d.quote(&s)
                        ),
                        kind,
                    );
                    None
                }
            },
            None => {
                if root.get("convention").is_none() {
                    ctx.err(
                        &at_key("dh"),
                        "convention",
                        format!(
                            "convention is missing: a DH table names its convention, {} (Craig)",
                            d.either(&["standard", "modified"])
                        ),
                        ReadIssue::Missing {
                            field: "convention".into(),
                        },
                    );
                }
                None
            }
        };
        let rows: Vec<Option<DhRow>> = tables
            .iter()
            .map(|(i, t)| dh_row(&mut ctx, t, *i))
            .collect();
        if tables.is_empty()
            && root
                .get("dh")
                .is_some_and(|v| matches!(v.value, RawValue::Array(_)))
        {
            ctx.err(
                &at_key("dh"),
                "dh",
                "a DH table needs at least one row".into(),
                ReadIssue::NoDhRows,
            );
        } else if root.get("dh").is_none() {
            let message = match d {
                Dialect::Toml => "the DH table has no rows: add [[dh]] tables",
                Dialect::Rust => "the DH table has no rows: add `dh: [{ … }, …]`",
            };
            ctx.err(&root.at, "dh", message.into(), ReadIssue::NoDhRows);
        }
        match (convention, rows.into_iter().collect::<Option<Vec<_>>>()) {
            (Some(convention), Some(rows)) => {
                let table = DhTable { convention, rows };
                Some(table.to_model(
                    name.as_deref().unwrap_or(""),
                    &base,
                    gravity.unwrap_or_default(),
                    tip.unwrap_or_default(),
                ))
            }
            _ => None,
        }
    } else {
        let joints: Vec<Option<Joint>> =
            tables.iter().map(|(i, t)| joint(&mut ctx, t, *i)).collect();
        let joints = joints.into_iter().collect::<Option<Vec<_>>>();
        if let Some(js) = &joints
            && !js.iter().any(|j| j.kind.is_movable())
            && ctx.problems.is_empty()
        {
            ctx.err(
                &at_key("joints"),
                "joints",
                "a spatial model needs at least one movable joint (revolute, continuous or prismatic)".into(),
                SpatialIssue::NoMovableJoint,
            );
        }
        joints.map(|joints| SpatialModel {
            name: name.clone().unwrap_or_default(),
            gravity: gravity.unwrap_or_default(),
            base: base.clone(),
            joints,
            tip: tip.unwrap_or_default(),
        })
    };
    if let Some(m) = &model {
        check_names(&mut ctx, m, &spans, &root.at, key);
        if ctx.problems.is_empty() {
            for (i, message) in crate::spatial::assembly_problems(m) {
                let field = format!("{key}[{}]", i + 1);
                ctx.err(
                    spans.get(i).unwrap_or(&root.at),
                    &field,
                    format!("{field}: {message}"),
                    SpatialIssue::Assembly(message),
                );
            }
        }
        if let Some(k) = crate::spatial::first_idle_joint(m)
            && ctx.problems.is_empty()
        {
            let field = format!("{key}[{}]", k + 1);
            ctx.err(
                spans.get(k).unwrap_or(&root.at),
                &field,
                format!(
                    "{field} (joint `{}`) moves no mass: every link from it to the tip is massless",
                    m.joints[k].name
                ),
                SpatialIssue::IdleJoint {
                    joint: m.joints[k].name.clone(),
                },
            );
        }
    }
    match model {
        Some(model) if ctx.problems.is_empty() && gravity.is_some() && tip.is_some() => {
            Ok(RawLoaded {
                model,
                notes: ctx.notes,
            })
        }
        _ => Err(ctx.problems),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A location: the position in a list of values.
    type At = usize;

    fn node(value: RawValue<At>, at: At) -> Node<At> {
        Located::new(value, at)
    }

    fn table(entries: Vec<(&str, At, Node<At>)>) -> RawTable<At> {
        RawTable {
            entries: entries
                .into_iter()
                .map(|(k, at, v)| (Located::new(k.to_string(), at), v))
                .collect(),
        }
    }

    fn axis(at: At) -> Node<At> {
        node(
            RawValue::Array(vec![
                node(RawValue::Integer(Some(0.0)), at + 1),
                node(RawValue::Integer(Some(0.0)), at + 2),
                node(RawValue::Float(Some(1.0)), at + 3),
            ]),
            at,
        )
    }

    fn chain(kind: RawValue<At>) -> RawTable<At> {
        let link = table(vec![
            ("mass", 11, node(RawValue::Float(Some(2.0)), 12)),
            ("shape", 13, node(RawValue::Text("point".into()), 14)),
        ]);
        let joint = table(vec![
            ("type", 3, node(kind, 4)),
            ("axis", 5, axis(6)),
            ("link", 10, node(RawValue::Table(link), 10)),
        ]);
        table(vec![(
            "joints",
            1,
            node(RawValue::Array(vec![node(RawValue::Table(joint), 2)]), 1),
        )])
    }

    #[test]
    fn reads_a_tree_with_its_locations_and_wording() {
        let ok = spatial_from_raw(
            &chain(RawValue::Text("prismatic".into())),
            &0,
            "a",
            Dialect::Rust,
        )
        .unwrap();
        assert_eq!(ok.model.name, "a");
        assert_eq!(ok.model.joints[0].kind, JointType::Prismatic);
        assert_eq!(ok.model.joints[0].link.mass, 2.0);

        let screw = RawValue::Text("screw".into());
        for (dialect, got) in [(Dialect::Toml, "\"screw\""), (Dialect::Rust, "`screw`")] {
            let problems = spatial_from_raw(&chain(screw.clone()), &0, "a", dialect).unwrap_err();
            assert_eq!(problems.len(), 1, "{problems:?}");
            assert_eq!(problems[0].at, 4);
            assert_eq!(problems[0].field, "joints[1].type");
            assert!(
                problems[0].message.ends_with(&format!("got {got}")),
                "{problems:?}"
            );
        }
        let problems = spatial_from_raw(&chain(RawValue::Float(Some(1.0))), &0, "a", Dialect::Rust)
            .unwrap_err();
        assert_eq!(
            problems[0].message,
            "joints[1].type must be an identifier, got a number"
        );
    }

    /// The TOML wording is the model files' own, quotes and all.
    #[test]
    fn toml_messages_keep_their_wording() {
        let src = "[[joints]]\ntype = \"revolute\"\naxis = [0, 0, 1]\norigin = { rpy = [\"pi/x\", 0, 0] }\n[joints.link]\nmass = 1\nshape = \"point\"\n";
        let err = SpatialModel::from_toml_str(src, "arm.toml").unwrap_err();
        assert_eq!(
            err.problems[0].message,
            "joints[1].origin.rpy[1] must be a number (rad) or an expression like \"pi/2\", \"-pi\", \"3*pi/4\", got \"pi/x\""
        );
    }

    /// A value its front end reported already is neither reported again nor taken as missing,
    /// and no model is built from it.
    #[test]
    fn an_invalid_value_is_not_reported_again() {
        let problems =
            spatial_from_raw(&chain(RawValue::Invalid), &0, "a", Dialect::Rust).unwrap_err();
        assert!(problems.is_empty(), "{problems:?}");
    }
}
