//! The inline model's `muscles: [ { … }, … ]`, read into `RawMuscle`s located at the macro's
//! tokens, with the keys of the model files' `[[muscles]]` tables. Names and the words
//! `rigid`, `elastic`, `degroote2016`, `thelen2003`, `ground` are identifiers; a path is one of
//!
//! * `constant { length: 0.3, moment_arms: [0.02, 0.0] }`,
//! * `polynomial { a0: 0.15, a1: [-0.03, 0.0], a2: [0.0, 0.0], a3: [3.14, 0.0] }`,
//! * `points [ { link: ground, at: [0.0, 0.05] }, { link: forearm, at: [0.03, 0.0] } ]`.
//!
//! The values are checked by `armdyn_model::validate_muscles`, as the model files' are.

use armdyn_model::Located;
use armdyn_model::muscles::{RawMuscle, RawMusclePath, RawNumbers, RawPathPoint};
use proc_macro2::{Delimiter, Group, Span, TokenTree};

use super::{Entry, Reader, Segment, display, flatten, split};
use crate::diag::Loc;

/// The keys of a muscle.
pub(super) const MUSCLE_KEYS: &[&str] = &[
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
const CONSTANT_KEYS: &[&str] = &["length", "moment_arms"];
const POLYNOMIAL_KEYS: &[&str] = &["a0", "a1", "a2", "a3"];
const POINT_KEYS: &[&str] = &["link", "at"];
const PATH_EXAMPLE: &str = "`constant { length: …, moment_arms: [ … ] }`, \
     `polynomial { a0: …, a1: [ … ], a2: [ … ], a3: [ … ] }` or \
     `points [ { link: …, at: [x, y] }, … ]`";

impl Reader<'_> {
    /// The `{ … }` tables of a bracketed list, each with its 1-based index; anything else in
    /// the list is reported with `what[i]` and `example`.
    fn tables(&mut self, entry: &Entry, field: &str, example: &str) -> Option<Vec<(Group, usize)>> {
        let tokens = flatten(&entry.value);
        let group = match tokens.as_slice() {
            [TokenTree::Group(g)] if g.delimiter() == Delimiter::Bracket => g.clone(),
            _ => {
                self.fail(
                    field,
                    entry.value_loc,
                    format!("`{field}` must be a list in brackets: `[{example}, …]`"),
                );
                return None;
            }
        };
        let mut out = Vec::new();
        let mut index = 0;
        for segment in split(group.stream()) {
            let tokens = match segment {
                Segment::Stray(span) => {
                    let loc = self.locator.span(span);
                    self.diags
                        .at(loc, format!("unexpected `,`: expected {example} before it"));
                    continue;
                }
                Segment::Tokens(tokens) => flatten(&tokens),
            };
            index += 1;
            match tokens.as_slice() {
                [TokenTree::Group(g)] if g.delimiter() == Delimiter::Brace => {
                    out.push((g.clone(), index));
                }
                _ => {
                    let loc = self.locator.tokens(&tokens, group.span());
                    self.fail(
                        &format!("{field}[{index}]"),
                        loc,
                        format!(
                            "{field}[{index}] must be {example}, found `{}`",
                            display(&tokens)
                        ),
                    );
                }
            }
        }
        Some(out)
    }

    /// `muscles: [ { … }, … ]`.
    pub(super) fn muscles(&mut self, entry: &Entry) -> Vec<RawMuscle<Loc>> {
        let example = "a muscle `{ name: …, max_isometric_force: …, optimal_fiber_length: …, \
                       tendon_slack_length: …, path: … }`";
        let Some(tables) = self.tables(entry, "muscles", example) else {
            return Vec::new();
        };
        tables
            .into_iter()
            .map(|(g, index)| self.muscle(&g, index))
            .collect()
    }

    /// One muscle `{ name: …, … }`, the `index`-th (1-based).
    fn muscle(&mut self, group: &Group, index: usize) -> RawMuscle<Loc> {
        let at = self.locator.span(group.span());
        let mut m = RawMuscle::empty(at);
        let what = format!("muscles[{index}]");
        let mut seen = Vec::new();
        for segment in split(group.stream()) {
            let Some(entry) = self.entry(segment, &what, MUSCLE_KEYS, &mut seen) else {
                continue;
            };
            let f = format!("{what}.{}", entry.key);
            match entry.key.as_str() {
                "name" => m.name = self.identifier(&entry, &f, "`biceps`"),
                "family" => m.family = self.identifier(&entry, &f, "`degroote2016`"),
                "tendon" => m.tendon = self.identifier(&entry, &f, "`rigid` or `elastic`"),
                "activation" => {
                    m.activation = self.identifier(&entry, &f, "`degroote2016` or `thelen2003`")
                }
                "max_isometric_force" => m.max_isometric_force = self.number(&entry, &f),
                "optimal_fiber_length" => m.optimal_fiber_length = self.number(&entry, &f),
                "tendon_slack_length" => m.tendon_slack_length = self.number(&entry, &f),
                "max_contraction_velocity" => m.max_contraction_velocity = self.number(&entry, &f),
                "optimal_pennation_angle" => m.optimal_pennation_angle = self.number(&entry, &f),
                "fiber_damping" => m.fiber_damping = self.number(&entry, &f),
                "activation_time_constant" => m.activation_time_constant = self.number(&entry, &f),
                "deactivation_time_constant" => {
                    m.deactivation_time_constant = self.number(&entry, &f)
                }
                "path" => m.path = self.muscle_path(&entry, &f),
                _ => {}
            }
        }
        m
    }

    /// `[x, y, …]`: numbers in brackets.
    fn numbers(&mut self, entry: &Entry, field: &str) -> Option<RawNumbers<Loc>> {
        let tokens = flatten(&entry.value);
        let group = match tokens.as_slice() {
            [TokenTree::Group(g)] if g.delimiter() == Delimiter::Bracket => g.clone(),
            _ => {
                self.fail(
                    field,
                    entry.value_loc,
                    format!(
                        "{field} must be a list of numbers in brackets, found `{}`",
                        display(&tokens)
                    ),
                );
                return None;
            }
        };
        let mut values = Vec::new();
        let mut ok = true;
        for (i, segment) in split(group.stream()).into_iter().enumerate() {
            let tokens = match segment {
                Segment::Stray(span) => {
                    let loc = self.locator.span(span);
                    self.diags
                        .at(loc, "unexpected `,`: expected a number before it");
                    ok = false;
                    continue;
                }
                Segment::Tokens(tokens) => tokens,
            };
            let value_loc = self.locator.tokens(&tokens, group.span());
            let item = Entry {
                key: String::new(),
                value: tokens,
                value_loc,
            };
            match self.number(&item, &format!("{field}[{}]", i + 1)) {
                Some(v) => values.push(v),
                None => ok = false,
            }
        }
        if !ok {
            self.failed.push(field.to_string());
            return None;
        }
        Some(Located::new(values, entry.value_loc))
    }

    /// The entries of a `{ … }` table of a path, `(key, entry)` for the keys in `allowed`.
    fn path_table(&mut self, group: &Group, what: &str, allowed: &[&str]) -> Vec<Entry> {
        let mut seen = Vec::new();
        split(group.stream())
            .into_iter()
            .filter_map(|segment| self.entry(segment, what, allowed, &mut seen))
            .collect()
    }

    /// A path: `constant { … }`, `polynomial { … }` or `points [ … ]`.
    fn muscle_path(
        &mut self,
        entry: &Entry,
        field: &str,
    ) -> Option<Located<RawMusclePath<Loc>, Loc>> {
        let tokens = flatten(&entry.value);
        let at = entry.value_loc;
        let (kind, group) = match tokens.as_slice() {
            [TokenTree::Ident(kind), TokenTree::Group(g)] => (super::unraw(kind), g.clone()),
            _ => {
                self.fail(
                    field,
                    at,
                    format!(
                        "{field} must be {PATH_EXAMPLE}, found `{}`",
                        display(&tokens)
                    ),
                );
                return None;
            }
        };
        let path = match (kind.as_str(), group.delimiter()) {
            ("constant", Delimiter::Brace) => {
                let what = format!("{field}.constant");
                let (mut length, mut moment_arms) = (None, None);
                for e in self.path_table(&group, &what, CONSTANT_KEYS) {
                    let f = format!("{what}.{}", e.key);
                    match e.key.as_str() {
                        "length" => length = self.number(&e, &f),
                        _ => moment_arms = self.numbers(&e, &f),
                    }
                }
                RawMusclePath::Constant {
                    length,
                    moment_arms,
                }
            }
            ("polynomial", Delimiter::Brace) => {
                let what = format!("{field}.polynomial");
                let (mut a0, mut a1, mut a2, mut a3) = (None, None, None, None);
                for e in self.path_table(&group, &what, POLYNOMIAL_KEYS) {
                    let f = format!("{what}.{}", e.key);
                    match e.key.as_str() {
                        "a0" => a0 = self.number(&e, &f),
                        "a1" => a1 = self.numbers(&e, &f),
                        "a2" => a2 = self.numbers(&e, &f),
                        _ => a3 = self.numbers(&e, &f),
                    }
                }
                RawMusclePath::Polynomial { a0, a1, a2, a3 }
            }
            ("points", Delimiter::Bracket) => {
                let what = format!("{field}.points");
                let list = Entry {
                    key: String::new(),
                    value: vec![TokenTree::Group(group.clone())],
                    value_loc: at,
                };
                let tables = self.tables(&list, &what, "a point `{ link: …, at: [x, y] }`")?;
                let mut points = Vec::new();
                for (g, index) in tables {
                    let point_what = format!("{what}[{index}]");
                    let mut point = RawPathPoint {
                        at: self.locator.span(g.span()),
                        link: None,
                        coordinates: None,
                    };
                    for e in self.path_table(&g, &point_what, POINT_KEYS) {
                        let f = format!("{point_what}.{}", e.key);
                        match e.key.as_str() {
                            "link" => point.link = self.identifier(&e, &f, "`forearm` or `ground`"),
                            _ => point.coordinates = self.numbers(&e, &f),
                        }
                    }
                    points.push(point);
                }
                RawMusclePath::Points(points)
            }
            _ => {
                let loc = self.locator.tokens(&tokens, Span::call_site());
                self.fail(
                    field,
                    loc,
                    format!(
                        "unknown path `{}`; expected {PATH_EXAMPLE}",
                        display(&tokens)
                    ),
                );
                return None;
            }
        };
        Some(Located::new(path, at))
    }
}
