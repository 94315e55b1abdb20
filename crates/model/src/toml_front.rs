//! The TOML front end: parse with byte spans, convert to a [`RawModel`],
//! validate, and report problems with line and column.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::Model;
use crate::error::{ModelError, Problem};
use crate::lines::LineIndex;
use crate::muscles::{
    MuscleSpec, RawMuscle, RawMusclePath, RawNumbers, RawPathPoint, validate_muscles,
};
use crate::raw::{IssueKind, Located, RawLink, RawModel, RawShape, validate};

type Span = Range<usize>;
type Value<'i> = Spanned<DeValue<'i>>;

/// The keys of a planar model, of a link and of a shape table.
const MODEL_KEYS: &[&str] = &["name", "gravity", "angles", "damping", "links", "muscles"];
const LINK_KEYS: &[&str] = &[
    "name", "mass", "length", "com", "inertia", "damping", "shape",
];
const SHAPE_KEYS: &[&str] = &["cylinder"];
const CYLINDER_KEYS: &[&str] = &["radius"];
/// The keys of a muscle and of its path.
const MUSCLE_KEYS: &[&str] = &[
    "name",
    "family",
    "tendon",
    "max_isometric_force",
    "optimal_fiber_length",
    "tendon_slack_length",
    "max_contraction_velocity",
    "optimal_pennation_angle",
    "fiber_damping",
    "activation",
    "activation_time_constant",
    "deactivation_time_constant",
    "path",
];
const PATH_KEYS: &[&str] = &["constant", "polynomial", "points"];
const POINT_KEYS: &[&str] = &["link", "at"];
const CONSTANT_PATH_KEYS: &[&str] = &["length", "moment_arms"];
const POLYNOMIAL_PATH_KEYS: &[&str] = &["a0", "a1", "a2", "a3"];

/// A problem found while reading the document, before validation: an unknown key or a value
/// of the wrong kind, at a byte span.
struct Found {
    at: Span,
    field: String,
    message: String,
}

/// Reads the document into a [`RawModel`], collecting every problem of keys and kinds rather
/// than stopping at the first: each unknown key (with a near-miss suggestion) and each value of
/// the wrong kind is reported, and the value is left out of the model, so that validation
/// still checks everything else.
struct Reader<'s> {
    source: &'s str,
    found: Vec<Found>,
    /// Fields already reported (`links[2].mass`): validation must not add that they are missing.
    reported: Vec<String>,
    /// Whether path points have three coordinates (a spatial chain's) rather than two.
    spatial: bool,
}

impl Reader<'_> {
    fn problem(&mut self, at: Span, field: &str, message: String) {
        self.found.push(Found {
            at,
            field: field.to_string(),
            message,
        });
        self.reported.push(field.to_string());
    }

    /// Reports every key of `table` not in `keys`, with a suggestion when one is close.
    fn check_keys(&mut self, table: &DeTable<'_>, path: &str, keys: &[&str]) {
        for (k, _) in table.iter() {
            let key = k.get_ref().as_ref();
            if keys.contains(&key) {
                continue;
            }
            let field = join(path, key);
            let best = keys
                .iter()
                .map(|c| (strsim::damerau_levenshtein(key, c), *c))
                .min();
            let suggestion = match best {
                Some((d, c)) if d <= 2.max(key.len() / 3) => format!("; did you mean `{c}`?"),
                _ => format!(
                    "; expected one of {}",
                    keys.iter()
                        .map(|k| format!("`{k}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            };
            self.found.push(Found {
                at: k.span(),
                field: field.clone(),
                message: format!("unknown key `{field}`{suggestion}"),
            });
        }
    }

    /// Reports `v` as not being `expected` (`"a number"`).
    fn mismatch(&mut self, v: &Value<'_>, field: &str, expected: &str) {
        let span = v.span();
        let message = match datetime_kind(self.source, &span) {
            Some(kind) => format!(
                "{field}: expected {expected}, found {kind} `{}`",
                self.source.get(span.clone()).unwrap_or("").trim()
            ),
            None => format!("{field}: invalid type: {}, expected {expected}", kind(v)),
        };
        self.problem(span, field, message);
    }

    fn number(&mut self, table: &DeTable<'_>, path: &str, key: &str) -> Option<Located<f64, Span>> {
        let v = table.get(key)?;
        self.number_value(v, &join(path, key))
    }

    /// A value that must be a number (an integer or a float), named `field` in messages.
    fn number_value(&mut self, v: &Value<'_>, field: &str) -> Option<Located<f64, Span>> {
        let field = field.to_string();
        let value = match v.get_ref() {
            DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(i) => i as f64,
                Err(_) => {
                    self.problem(
                        v.span(),
                        &field,
                        format!("{field}: the integer {i} does not fit in 64 bits"),
                    );
                    return None;
                }
            },
            DeValue::Float(f) => match f.as_str().parse::<f64>() {
                Ok(x) if x.is_infinite() && !f.as_str().contains("inf") => {
                    self.problem(
                        v.span(),
                        &field,
                        format!("{field}: {f} is beyond the range of a double (±1.8e308)"),
                    );
                    return None;
                }
                Ok(x) => x,
                Err(_) => {
                    self.problem(v.span(), &field, format!("{field}: {f} is not a number"));
                    return None;
                }
            },
            _ => {
                self.mismatch(v, &field, "a number");
                return None;
            }
        };
        Some(Located::new(value, v.span()))
    }

    /// An array of numbers (`[0.1, -0.2]`); `None` (reported) when it is not one.
    fn numbers(&mut self, table: &DeTable<'_>, path: &str, key: &str) -> Option<RawNumbers<Span>> {
        let v = table.get(key)?;
        let field = join(path, key);
        let DeValue::Array(items) = v.get_ref() else {
            let expected = if key == "at" && self.spatial {
                "an array of three numbers [x, y, z]"
            } else if key == "at" {
                "an array of two numbers [x, y]"
            } else {
                "an array of numbers, one per joint"
            };
            self.mismatch(v, &field, expected);
            return None;
        };
        let mut out = Vec::with_capacity(items.len());
        let mut ok = true;
        for (j, item) in items.iter().enumerate() {
            match self.number_value(item, &format!("{field}[{}]", j + 1)) {
                Some(x) => out.push(x),
                None => ok = false,
            }
        }
        if !ok {
            self.reported.push(field);
            return None;
        }
        Some(Located::new(out, v.span()))
    }

    /// `path = { constant = { length, moment_arms } }` or
    /// `path = { polynomial = { a0, a1, a2, a3 } }`.
    fn muscle_path(
        &mut self,
        table: &DeTable<'_>,
        path: &str,
    ) -> Option<Located<RawMusclePath<Span>, Span>> {
        let v = table.get("path")?;
        let field = join(path, "path");
        let expected =
            "a table `{ constant = { … } }`, `{ polynomial = { … } }` or `{ points = [ … ] }`";
        let DeValue::Table(t) = v.get_ref() else {
            self.mismatch(v, &field, expected);
            return None;
        };
        self.check_keys(t, &field, PATH_KEYS);
        let kinds: Vec<&str> = PATH_KEYS
            .iter()
            .copied()
            .filter(|k| t.get(*k).is_some())
            .collect();
        if kinds.len() != 1 {
            let message = if kinds.is_empty() {
                format!("{field}: expected {expected}")
            } else {
                format!("{field}: give one of `constant`, `polynomial` or `points`, not several")
            };
            self.problem(v.span(), &field, message);
            return None;
        }
        let kind = kinds[0];
        let inner = join(&field, kind);
        let iv = &t[kind];
        if kind == "points" {
            let DeValue::Array(items) = iv.get_ref() else {
                let expected = if self.spatial {
                    "an array of points `{ link = \"…\", at = [x, y, z] }`"
                } else {
                    "an array of points `{ link = \"…\", at = [x, y] }`"
                };
                self.mismatch(iv, &inner, expected);
                self.reported.push(field);
                return None;
            };
            let mut points = Vec::with_capacity(items.len());
            for (k, item) in items.iter().enumerate() {
                let pf = format!("{inner}[{}]", k + 1);
                let DeValue::Table(pt) = item.get_ref() else {
                    let expected = if self.spatial {
                        "a table `{ link = \"…\", at = [x, y, z] }`"
                    } else {
                        "a table `{ link = \"…\", at = [x, y] }`"
                    };
                    self.mismatch(item, &pf, expected);
                    self.reported.push(field);
                    return None;
                };
                self.check_keys(pt, &pf, POINT_KEYS);
                let link = self.string(pt, &pf, "link");
                let coordinates = self.numbers(pt, &pf, "at");
                if (pt.get("link").is_some() && link.is_none())
                    || (pt.get("at").is_some() && coordinates.is_none())
                {
                    self.reported.push(field);
                    return None;
                }
                points.push(RawPathPoint {
                    at: item.span(),
                    link,
                    coordinates,
                });
            }
            return Some(Located::new(RawMusclePath::Points(points), iv.span()));
        }
        let DeValue::Table(it) = iv.get_ref() else {
            self.mismatch(iv, &inner, "a table");
            self.reported.push(field);
            return None;
        };
        let raw = if kind == "constant" {
            self.check_keys(it, &inner, CONSTANT_PATH_KEYS);
            RawMusclePath::Constant {
                length: self.number(it, &inner, "length"),
                moment_arms: self.numbers(it, &inner, "moment_arms"),
            }
        } else {
            self.check_keys(it, &inner, POLYNOMIAL_PATH_KEYS);
            RawMusclePath::Polynomial {
                a0: self.number(it, &inner, "a0"),
                a1: self.numbers(it, &inner, "a1"),
                a2: self.numbers(it, &inner, "a2"),
                a3: self.numbers(it, &inner, "a3"),
            }
        };
        Some(Located::new(raw, iv.span()))
    }

    fn muscle(&mut self, v: &Value<'_>, index: usize) -> Option<RawMuscle<Span>> {
        let path = format!("muscles[{index}]");
        let DeValue::Table(t) = v.get_ref() else {
            self.mismatch(v, &path, "a table `[[muscles]]`");
            return None;
        };
        self.check_keys(t, &path, MUSCLE_KEYS);
        let muscle_path = self.muscle_path(t, &path);
        if t.get("path").is_some() && muscle_path.is_none() {
            self.reported.push(join(&path, "path"));
        }
        Some(RawMuscle {
            at: v.span(),
            name: self.string(t, &path, "name"),
            family: self.string(t, &path, "family"),
            tendon: self.string(t, &path, "tendon"),
            max_isometric_force: self.number(t, &path, "max_isometric_force"),
            optimal_fiber_length: self.number(t, &path, "optimal_fiber_length"),
            tendon_slack_length: self.number(t, &path, "tendon_slack_length"),
            max_contraction_velocity: self.number(t, &path, "max_contraction_velocity"),
            optimal_pennation_angle: self.number(t, &path, "optimal_pennation_angle"),
            fiber_damping: self.number(t, &path, "fiber_damping"),
            activation: self.string(t, &path, "activation"),
            activation_time_constant: self.number(t, &path, "activation_time_constant"),
            deactivation_time_constant: self.number(t, &path, "deactivation_time_constant"),
            path: muscle_path,
        })
    }

    fn muscles(&mut self, root: &DeTable<'_>) -> Vec<RawMuscle<Span>> {
        let Some(v) = root.get("muscles") else {
            return Vec::new();
        };
        let DeValue::Array(items) = v.get_ref() else {
            self.mismatch(v, "muscles", "an array of tables `[[muscles]]`");
            return Vec::new();
        };
        items
            .iter()
            .enumerate()
            .map(|(i, item)| {
                self.muscle(item, i + 1).unwrap_or_else(|| {
                    self.reported.push(format!("muscles[{}]", i + 1));
                    RawMuscle::empty(item.span())
                })
            })
            .collect()
    }

    fn string(
        &mut self,
        table: &DeTable<'_>,
        path: &str,
        key: &str,
    ) -> Option<Located<String, Span>> {
        let v = table.get(key)?;
        match v.get_ref() {
            DeValue::String(s) => Some(Located::new(s.to_string(), v.span())),
            _ => {
                self.mismatch(v, &join(path, key), "a string");
                None
            }
        }
    }

    /// `shape = "rod" | "point" | { cylinder = { radius = r } }`.
    fn shape(&mut self, table: &DeTable<'_>, path: &str) -> Option<Located<RawShape, Span>> {
        let v = table.get("shape")?;
        let field = join(path, "shape");
        let expected = "`rod`, `point` or `cylinder`";
        let shape = match v.get_ref() {
            DeValue::String(s) => match s.as_ref() {
                "rod" => RawShape::Rod,
                "point" => RawShape::Point,
                other => {
                    self.problem(
                        v.span(),
                        &field,
                        format!("{field}: unknown variant `{other}`, expected one of {expected}"),
                    );
                    return None;
                }
            },
            DeValue::Table(t) => {
                self.check_keys(t, &field, SHAPE_KEYS);
                let Some(c) = t.get("cylinder") else {
                    self.problem(
                        v.span(),
                        &field,
                        format!("{field}: expected {expected}, e.g. {{ cylinder = {{ radius = 0.04 }} }}"),
                    );
                    return None;
                };
                let cyl = join(&field, "cylinder");
                let DeValue::Table(c_table) = c.get_ref() else {
                    self.mismatch(c, &cyl, "a table `{ radius = … }`");
                    return None;
                };
                self.check_keys(c_table, &cyl, CYLINDER_KEYS);
                if c_table.get("radius").is_none() {
                    self.problem(c.span(), &cyl, format!("{cyl}: missing field `radius`"));
                    return None;
                }
                let radius = self.number(c_table, &cyl, "radius")?;
                RawShape::Cylinder {
                    radius: radius.value,
                }
            }
            _ => {
                self.mismatch(v, &field, expected);
                return None;
            }
        };
        Some(Located::new(shape, v.span()))
    }

    fn link(&mut self, v: &Value<'_>, index: usize) -> Option<RawLink<Span>> {
        let path = format!("links[{index}]");
        let DeValue::Table(t) = v.get_ref() else {
            self.mismatch(v, &path, "a table `[[links]]`");
            return None;
        };
        self.check_keys(t, &path, LINK_KEYS);
        let shape = self.shape(t, &path);
        if t.get("shape").is_some() && shape.is_none() {
            // A shape was given but could not be read: the com it would supply is not missing.
            self.reported.push(join(&path, "com"));
            self.reported.push(join(&path, "shape"));
        }
        Some(RawLink {
            at: v.span(),
            name: self.string(t, &path, "name"),
            mass: self.number(t, &path, "mass"),
            length: self.number(t, &path, "length"),
            com: self.number(t, &path, "com"),
            inertia: self.number(t, &path, "inertia"),
            damping: self.number(t, &path, "damping"),
            shape,
        })
    }

    fn model(&mut self, root: &DeTable<'_>) -> RawModel<Span> {
        self.check_keys(root, "", MODEL_KEYS);
        let name = self.string(root, "", "name");
        let gravity = self.number(root, "", "gravity");
        let angles = self.string(root, "", "angles");
        let damping = self.string(root, "", "damping");
        let (links, links_at) = match root.get("links") {
            Some(v) => match v.get_ref() {
                DeValue::Array(items) => {
                    let mut links = Vec::new();
                    for (i, item) in items.iter().enumerate() {
                        match self.link(item, i + 1) {
                            Some(link) => links.push(link),
                            // Keep the numbering: a stand-in whose every field is left out and
                            // whose missing fields are not reported again.
                            None => {
                                self.reported.push(format!("links[{}]", i + 1));
                                links.push(RawLink {
                                    at: item.span(),
                                    name: None,
                                    mass: None,
                                    length: None,
                                    com: None,
                                    inertia: None,
                                    damping: None,
                                    shape: None,
                                });
                            }
                        }
                    }
                    (links, v.span())
                }
                _ => {
                    self.mismatch(v, "links", "an array of tables `[[links]]`");
                    (Vec::new(), v.span())
                }
            },
            None => (Vec::new(), 0..0),
        };
        RawModel {
            name,
            gravity,
            angles,
            damping,
            links,
            links_at,
        }
    }
}

/// The `[[muscles]]` of a spatial model's document, checked against the names of `chain` (its
/// links, base and movable joints; `None` when the skeleton could not be read): the muscles,
/// complete only without problems, and every problem, located.
pub(crate) fn spatial_muscles(
    source: &str,
    root: &DeTable<'_>,
    chain: Option<&crate::muscles::SpatialLinks>,
) -> (Vec<MuscleSpec>, Vec<Problem>) {
    let mut reader = Reader {
        source,
        found: Vec::new(),
        reported: Vec::new(),
        spatial: true,
    };
    let raw = reader.muscles(root);
    let (muscles, issues) = crate::muscles::validate_spatial_muscles(raw, chain);
    let lines = LineIndex::new(source);
    let mut problems: Vec<Problem> = reader
        .found
        .drain(..)
        .map(|f| {
            let (line, column) = lines.line_col(f.at.start);
            Problem {
                line,
                column,
                field: f.field,
                message: f.message,
                kind: None,
            }
        })
        .collect();
    problems.extend(
        issues
            .into_iter()
            .filter(|issue| !reader.repeats(&issue.kind))
            .map(|issue| {
                let (line, column) = lines.line_col(issue.at.start);
                Problem {
                    line,
                    column,
                    message: issue.message(),
                    field: issue.field,
                    kind: Some(issue.kind),
                }
            }),
    );
    problems.sort_by_key(|p| (p.line, p.column));
    (muscles, problems)
}

impl Reader<'_> {
    /// Whether a problem of validation only repeats one already reported: a missing value that
    /// was given but could not be read.
    fn repeats(&self, kind: &IssueKind) -> bool {
        let reported = |f: &str| {
            self.reported.iter().any(|r| {
                r == f
                    || f.strip_prefix(r.as_str())
                        .is_some_and(|rest| rest.starts_with('.'))
            })
        };
        match kind {
            IssueKind::Missing { field, .. } => reported(field),
            IssueKind::NoInertia { link } => reported(link) || reported(&join(link, "shape")),
            IssueKind::NoLinks => reported("links"),
            IssueKind::DefaultName { .. } => reported("name"),
            _ => false,
        }
    }
}

/// `path.key`, or `key` at the top level.
fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The kind of a value, with the value when it is short: `string "heavy"`, ``integer `42` ``.
fn kind(v: &Value<'_>) -> String {
    match v.get_ref() {
        DeValue::String(s) => format!("string {s:?}"),
        DeValue::Integer(i) => format!("integer `{i}`"),
        DeValue::Float(f) => format!("floating point `{f}`"),
        DeValue::Boolean(b) => format!("boolean `{b}`"),
        DeValue::Datetime(d) => format!("date-time `{d}`"),
        DeValue::Array(_) => "array".into(),
        DeValue::Table(_) => "table".into(),
    }
}

pub(crate) fn parse(source: &str, origin: &str, default_name: &str) -> Result<Model, ModelError> {
    parse_with_muscles(source, origin, default_name).map(|(model, _)| model)
}

/// [`parse`], with the model's muscles.
pub(crate) fn parse_with_muscles(
    source: &str,
    origin: &str,
    default_name: &str,
) -> Result<(Model, Vec<MuscleSpec>), ModelError> {
    let fail = |problems: Vec<Problem>| ModelError {
        origin: origin.to_string(),
        problems,
    };

    let tree = match DeTable::parse(source) {
        Ok(tree) => tree,
        Err(e) => {
            let (line, column) = e.span().map_or((0, 0), |s| line_col(source, s.start));
            return Err(fail(vec![Problem {
                line,
                column,
                field: String::new(),
                message: format!("TOML syntax error: {}", e.message().trim_end()),
                kind: None,
            }]));
        }
    };

    let mut reader = Reader {
        source,
        found: Vec::new(),
        reported: Vec::new(),
        spatial: false,
    };
    let raw = reader.model(tree.get_ref());
    let raw_muscles = reader.muscles(tree.get_ref());
    let link_names: Vec<String> = raw
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| {
            l.name
                .as_ref()
                .map_or_else(|| format!("link{}", i + 1), |n| n.value.clone())
        })
        .collect();
    let validated = validate(raw, default_name);
    let (muscles, muscle_issues) = validate_muscles(raw_muscles, &link_names);
    if reader.found.is_empty()
        && muscle_issues.is_empty()
        && let Ok(model) = validated
    {
        return Ok((model, muscles));
    }
    let mut issues = validated.err().unwrap_or_default();
    issues.extend(muscle_issues);
    // One index for all problems: locating each from the start would be quadratic.
    let lines = LineIndex::new(source);
    let mut problems: Vec<Problem> = reader
        .found
        .drain(..)
        .map(|f| {
            let (line, column) = lines.line_col(f.at.start);
            Problem {
                line,
                column,
                field: f.field,
                message: f.message,
                kind: None,
            }
        })
        .collect();
    problems.extend(
        issues
            .into_iter()
            .filter(|issue| !reader.repeats(&issue.kind))
            .map(|issue| {
                let (line, column) = lines.line_col(issue.at.start);
                Problem {
                    line,
                    column,
                    message: issue.message(),
                    field: issue.field,
                    kind: Some(issue.kind),
                }
            }),
    );
    // Report in reading order; the sort is stable, so problems at the same
    // place keep the order in which they were found.
    problems.sort_by_key(|p| (p.line, p.column));
    Err(fail(problems))
}

/// `"a date"`, `"a time"` or `"a date-time"` if the text at `span` is a TOML date or time.
fn datetime_kind(source: &str, span: &Span) -> Option<&'static str> {
    let dt: toml::value::Datetime = source.get(span.clone())?.trim().parse().ok()?;
    Some(match (dt.date, dt.time) {
        (Some(_), None) => "a date",
        (None, Some(_)) => "a time",
        _ => "a date-time",
    })
}

/// Parses model source given as bytes (a file's contents): text that is not UTF-8 is
/// reported at the line and column of its first bad byte.
pub(crate) fn parse_bytes(
    bytes: &[u8],
    origin: &str,
    default_name: &str,
) -> Result<Model, ModelError> {
    parse(utf8(bytes, origin)?, origin, default_name)
}

/// [`parse_bytes`], with the model's muscles.
pub(crate) fn parse_bytes_with_muscles(
    bytes: &[u8],
    origin: &str,
    default_name: &str,
) -> Result<(Model, Vec<MuscleSpec>), ModelError> {
    parse_with_muscles(utf8(bytes, origin)?, origin, default_name)
}

/// The text of a file's bytes, or an error at the line and column of the
/// first byte that is not UTF-8.
pub(crate) fn utf8<'b>(bytes: &'b [u8], origin: &str) -> Result<&'b str, ModelError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = e.valid_up_to();
        // The prefix is valid UTF-8, so the location counts its characters.
        let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or("");
        let (line, column) = line_col(prefix, good);
        let bad: Vec<String> = bytes[good..good + e.error_len().unwrap_or(bytes.len() - good)]
            .iter()
            .map(|b| format!("0x{b:02X}"))
            .collect();
        ModelError {
            origin: origin.to_string(),
            problems: vec![Problem {
                line,
                column,
                field: String::new(),
                message: format!(
                    "not UTF-8 text: invalid byte{} {} at byte offset {good} (model files \
                     must be UTF-8)",
                    if bad.len() == 1 { "" } else { "s" },
                    bad.join(" ")
                ),
                kind: None,
            }],
        }
    })
}

/// 1-based line and column (in characters) of byte `offset` in `source`.
/// Offsets past the end or inside a character are clamped.
pub(crate) fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(source.len());
    while offset > 0 && !source.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = source.get(..offset).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}
