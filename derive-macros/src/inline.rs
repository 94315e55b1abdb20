//! The inline model: `{ gravity: 9.81, angles: relative, links: [ { … }, … ] }` read into a
//! [`RawModel`] located at the macro's tokens.
//!
//! The keys and their meaning are those of the model files (see `armdyn_model`); values are
//! Rust tokens instead of TOML: numbers are integer or float literals with an optional leading
//! `-`, names and `angles` are identifiers, and shapes are `rod`, `point` or
//! `cylinder { radius: … }`.
//!
//! Reading never stops at the first mistake: every entry is a comma-separated `key: value`
//! read on its own, so an error in one is recorded and reading goes on with the next. Only the
//! syntax is checked here (known keys, no duplicates, the right kind of value); the values are
//! checked by `armdyn_model::validate`, so the rules are exactly those of the model files.

use std::fmt::Write as _;

mod muscles;

use armdyn_model::muscles::RawMuscle;
use armdyn_model::{Located, RawLink, RawModel, RawShape};
use proc_macro2::{Delimiter, Group, Ident, Span, TokenStream, TokenTree};
use syn::Lit;

use crate::diag::{Diagnostics, Loc, Locator};

/// The model-level keys.
const MODEL_KEYS: &[&str] = &["name", "gravity", "angles", "damping", "links", "muscles"];
/// The keys of a link.
const LINK_KEYS: &[&str] = &[
    "name", "mass", "length", "com", "inertia", "damping", "shape",
];
/// The keys of a `cylinder { … }` shape.
const CYLINDER_KEYS: &[&str] = &["radius"];

/// An inline model as read, before validation.
pub(crate) struct Parsed {
    /// The model; values that could not be read are absent (or placeholders).
    pub(crate) raw: RawModel<Loc>,
    /// Fields (`links[2].mass`, `links[3]`, `gravity`) whose values could not be read. Their
    /// errors are already recorded, so validation problems about them (such as "missing") are
    /// not reported again.
    pub(crate) failed: Vec<String>,
    /// The `muscles` as read (none when absent), checked with the links by validation.
    pub(crate) muscles: Vec<RawMuscle<Loc>>,
}

/// Reads the inline model in `body` (the braces after the struct name `name`), recording every
/// syntax error in `diags`.
pub(crate) fn parse_body(
    body: &Group,
    name: &Ident,
    locator: &mut Locator,
    diags: &mut Diagnostics,
) -> Parsed {
    let mut reader = Reader {
        locator,
        diags,
        failed: Vec::new(),
    };
    let name_loc = reader.locator.span(name.span());
    let mut raw = RawModel {
        name: None,
        gravity: None,
        angles: None,
        damping: None,
        links: Vec::new(),
        links_at: name_loc,
    };
    let mut has_links = false;
    let mut muscles = Vec::new();
    let mut seen = Vec::new();
    for segment in split(body.stream()) {
        let Some(entry) = reader.entry(segment, "the arm", MODEL_KEYS, &mut seen) else {
            continue;
        };
        match entry.key.as_str() {
            "name" => {
                raw.name = reader.identifier(&entry, "name", "`two_link_arm`");
            }
            "gravity" => raw.gravity = reader.number(&entry, "gravity"),
            "angles" => {
                raw.angles = reader.identifier(&entry, "angles", "`relative` or `absolute`");
            }
            "damping" => {
                raw.damping = reader.identifier(&entry, "damping", "`relative` or `absolute`");
            }
            "muscles" => muscles = reader.muscles(&entry),
            "links" => {
                has_links = true;
                if let Some((links, at)) = reader.links(&entry) {
                    raw.links = links;
                    raw.links_at = at;
                } else {
                    raw.links_at = entry.value_loc;
                }
            }
            _ => {}
        }
    }
    if !has_links {
        reader.diags.at(
            name_loc,
            format!(
                "`{name}` has no `links`: a model needs at least one link, \
                 e.g. `links: [{{ mass: 1.0, length: 0.5, shape: rod }}]`"
            ),
        );
        reader.failed.push("links".into());
    }
    if reader.failed.iter().any(|f| f == "name") {
        // Keep validation from complaining about a default name instead.
        raw.name = None;
    }
    Parsed {
        raw,
        failed: reader.failed,
        muscles,
    }
}

/// Reads a `muscles: [ … ]` segment of an inline model (of a spatial chain, whose other keys
/// are read elsewhere), recording every syntax error in `diags`. Returns the muscles as read
/// and the fields whose values could not be read (see [`Parsed::failed`]).
pub(crate) fn parse_muscles(
    segment: Segment,
    locator: &mut Locator,
    diags: &mut Diagnostics,
) -> (Vec<RawMuscle<Loc>>, Vec<String>) {
    let mut reader = Reader {
        locator,
        diags,
        failed: Vec::new(),
    };
    let muscles = reader
        .entry(segment, "the arm", &["muscles"], &mut Vec::new())
        .map(|entry| reader.muscles(&entry))
        .unwrap_or_default();
    (muscles, reader.failed)
}

/// Whether a validation problem about `field` concerns a value that could not be read.
pub(crate) fn is_failed(field: &str, failed: &[String]) -> bool {
    failed.iter().any(|f| {
        field == f
            || field
                .strip_prefix(f.as_str())
                .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
    })
}

/// A part of a comma-separated list.
pub(crate) enum Segment {
    /// The tokens between two commas.
    Tokens(Vec<TokenTree>),
    /// A comma with nothing before it (`{ , mass: 1 }` or `mass: 1,, length: 2`).
    Stray(Span),
}

/// Splits `stream` at its top-level commas; a trailing comma is allowed.
pub(crate) fn split(stream: TokenStream) -> Vec<Segment> {
    let mut segments = Vec::new();
    let mut current = Vec::new();
    for token in stream {
        match token {
            TokenTree::Punct(p) if p.as_char() == ',' => {
                if current.is_empty() {
                    segments.push(Segment::Stray(p.span()));
                } else {
                    segments.push(Segment::Tokens(std::mem::take(&mut current)));
                }
            }
            other => current.push(other),
        }
    }
    if !current.is_empty() {
        segments.push(Segment::Tokens(current));
    }
    segments
}

/// Tokens with invisible groups (from `macro_rules!` fragments) flattened away.
pub(crate) fn flatten(tokens: &[TokenTree]) -> Vec<TokenTree> {
    let mut out = Vec::new();
    for token in tokens {
        match token {
            TokenTree::Group(g) if g.delimiter() == Delimiter::None => {
                let inner: Vec<TokenTree> = g.stream().into_iter().collect();
                out.extend(flatten(&inner));
            }
            other => out.push(other.clone()),
        }
    }
    out
}

/// One `key: value` entry.
struct Entry {
    key: String,
    value: Vec<TokenTree>,
    value_loc: Loc,
}

struct Reader<'a> {
    locator: &'a mut Locator,
    diags: &'a mut Diagnostics,
    failed: Vec<String>,
}

impl Reader<'_> {
    /// Reads one `key: value` segment of `table` (named `what` in messages). Reports a
    /// malformed entry, an unknown key (naming the allowed ones) or a repeated key, and returns
    /// `None` for them.
    fn entry(
        &mut self,
        segment: Segment,
        what: &str,
        allowed: &[&str],
        seen: &mut Vec<String>,
    ) -> Option<Entry> {
        let tokens = match segment {
            Segment::Stray(span) => {
                let loc = self.locator.span(span);
                self.diags
                    .at(loc, "unexpected `,`: expected `key: value` before it");
                return None;
            }
            Segment::Tokens(tokens) => tokens,
        };
        let key = match tokens.first() {
            Some(TokenTree::Ident(key)) => key.clone(),
            _ => {
                let loc = self.locator.tokens(&tokens, Span::call_site());
                self.diags.at(
                    loc,
                    format!(
                        "expected `key: value` in {what}, with one of the keys {}",
                        list(allowed)
                    ),
                );
                return None;
            }
        };
        let key_loc = self.locator.span(key.span());
        let name = unraw(&key);
        match tokens.get(1) {
            Some(TokenTree::Punct(p)) if p.as_char() == ':' && tokens.len() > 2 => {
                if p.spacing() == proc_macro2::Spacing::Joint
                    && matches!(tokens.get(2), Some(TokenTree::Punct(q)) if q.as_char() == ':')
                {
                    let loc = self.locator.span(p.span());
                    self.diags
                        .at(loc, format!("expected a single `:` after `{name}`"));
                    return None;
                }
            }
            Some(TokenTree::Punct(p)) if p.as_char() == ':' => {
                let loc = self.locator.span(p.span());
                self.diags.at(
                    loc,
                    format!("`{name}` has no value: expected a value after `:`"),
                );
                return None;
            }
            None => {
                self.diags.at(
                    key_loc,
                    format!("`{name}` has no value: expected `{name}: …`"),
                );
                return None;
            }
            Some(other) => {
                let loc = self.locator.span(other.span());
                self.diags
                    .at(loc, format!("expected `:` after `{name}`, found `{other}`"));
                return None;
            }
        }
        if !allowed.contains(&name.as_str()) {
            let mut message = format!("unknown key `{name}` in {what}");
            if let Some(close) = closest(&name, allowed) {
                let _ = write!(message, " (did you mean `{close}`?)");
            }
            let _ = write!(message, "; the allowed keys are {}", list(allowed));
            self.diags.at(key_loc, message);
            return None;
        }
        if seen.contains(&name) {
            self.diags.at(
                key_loc,
                format!("duplicate key `{name}` in {what}: each key may be given once"),
            );
            return None;
        }
        seen.push(name.clone());
        let value: Vec<TokenTree> = tokens[2..].to_vec();
        let value_loc = self.locator.tokens(&value, key.span());
        Some(Entry {
            key: name,
            value,
            value_loc,
        })
    }

    /// Records that the value of `field` could not be read.
    fn fail(&mut self, field: &str, loc: Loc, message: impl std::fmt::Display) {
        self.diags.at(loc, message);
        self.failed.push(field.to_string());
    }

    /// A number: an integer or float literal with an optional leading `-`.
    fn number(&mut self, entry: &Entry, field: &str) -> Option<Located<f64, Loc>> {
        let tokens = flatten(&entry.value);
        let (negative, rest) = match tokens.split_first() {
            Some((TokenTree::Punct(p), rest)) if p.as_char() == '-' => (true, rest),
            _ => (false, &tokens[..]),
        };
        let Some(first) = rest.first() else {
            self.fail(
                field,
                entry.value_loc,
                format!("{field} must be a number, found `-` alone"),
            );
            return None;
        };
        let parsed = match first {
            TokenTree::Literal(literal) => match Lit::new(literal.clone()) {
                Lit::Int(i) => numeric(field, i.base10_digits(), i.suffix()),
                Lit::Float(f) => numeric(field, f.base10_digits(), f.suffix()),
                Lit::Str(s) => {
                    let text = s.value();
                    let mut message = format!("{field} must be a number, not a string");
                    if text.trim().parse::<f64>().is_ok() {
                        let _ = write!(message, "; write `{}` without quotes", text.trim());
                    }
                    Err(message)
                }
                _ => Err(format!("{field} must be a number, found `{literal}`")),
            },
            TokenTree::Ident(ident) => Err(format!(
                "{field} must be a number, found `{ident}` (only number literals are allowed, \
                 not names of constants)"
            )),
            other => Err(format!("{field} must be a number, found `{other}`")),
        };
        let value = match parsed {
            Ok(v) => v,
            Err(message) => {
                self.fail(field, entry.value_loc, message);
                return None;
            }
        };
        if rest.len() > 1 {
            self.trailing(field, &rest[1..], "the number");
            return None;
        }
        let value = if negative { -value } else { value };
        Some(Located::new(value, entry.value_loc))
    }

    /// Reports tokens after a complete value.
    fn trailing(&mut self, field: &str, extra: &[TokenTree], what: &str) {
        let loc = self.locator.tokens(extra, Span::call_site());
        let mut message = format!(
            "unexpected `{}` after {what} of `{field}`",
            extra.first().map(ToString::to_string).unwrap_or_default()
        );
        if let (Some(TokenTree::Ident(_)), Some(TokenTree::Punct(p))) =
            (extra.first(), extra.get(1))
            && p.as_char() == ':'
        {
            message.push_str(": missing `,` between two entries?");
        } else {
            message.push_str(": expected `,` or the end of the table");
        }
        self.fail(field, loc, message);
    }

    /// An identifier such as a link name or `relative`; `example` is shown in messages.
    fn identifier(
        &mut self,
        entry: &Entry,
        field: &str,
        example: &str,
    ) -> Option<Located<String, Loc>> {
        let tokens = flatten(&entry.value);
        match tokens.as_slice() {
            [TokenTree::Ident(ident)] => Some(Located::new(unraw(ident), entry.value_loc)),
            [TokenTree::Ident(_), extra @ ..] => {
                self.trailing(field, extra, "the name");
                None
            }
            [TokenTree::Literal(literal)] => {
                let message = match Lit::new(literal.clone()) {
                    Lit::Str(s) => {
                        let text = s.value();
                        if is_plain_identifier(&text) {
                            format!(
                                "{field} must be an identifier such as {example}, not a string; \
                                 write `{text}` without quotes"
                            )
                        } else {
                            format!("{field} must be an identifier such as {example}, not a string")
                        }
                    }
                    Lit::Int(_) | Lit::Float(_) => format!(
                        "{field} must be an identifier such as {example}, found the number `{literal}`"
                    ),
                    _ => format!(
                        "{field} must be an identifier such as {example}, found `{literal}`"
                    ),
                };
                self.fail(field, entry.value_loc, message);
                None
            }
            _ => {
                let shown = display(&tokens);
                self.fail(
                    field,
                    entry.value_loc,
                    format!("{field} must be an identifier such as {example}, found `{shown}`"),
                );
                None
            }
        }
    }

    /// `links: [ { … }, … ]`, with the location of the brackets.
    fn links(&mut self, entry: &Entry) -> Option<(Vec<RawLink<Loc>>, Loc)> {
        let tokens = flatten(&entry.value);
        let group = match tokens.as_slice() {
            [TokenTree::Group(g)] if g.delimiter() == Delimiter::Bracket => g.clone(),
            _ => {
                self.fail(
                    "links",
                    entry.value_loc,
                    "`links` must be a list of links in brackets: \
                     `links: [{ mass: …, length: …, com: …, inertia: … }, …]`",
                );
                return None;
            }
        };
        let at = self.locator.span(group.span());
        let mut links = Vec::new();
        for segment in split(group.stream()) {
            let tokens = match segment {
                Segment::Stray(span) => {
                    let loc = self.locator.span(span);
                    self.diags
                        .at(loc, "unexpected `,`: expected a link `{ … }` before it");
                    continue;
                }
                Segment::Tokens(tokens) => flatten(&tokens),
            };
            let index = links.len() + 1;
            match tokens.as_slice() {
                [TokenTree::Group(g)] if g.delimiter() == Delimiter::Brace => {
                    links.push(self.link(g, index));
                }
                _ => {
                    let loc = self.locator.tokens(&tokens, group.span());
                    self.fail(
                        &format!("links[{index}]"),
                        loc,
                        format!(
                            "links[{index}] must be a link in braces: \
                             `{{ mass: …, length: …, com: …, inertia: … }}`, found `{}`",
                            display(&tokens)
                        ),
                    );
                    links.push(empty_link(loc));
                }
            }
        }
        Some((links, at))
    }

    /// One link `{ name: …, mass: …, … }`, the `index`-th (1-based).
    fn link(&mut self, group: &Group, index: usize) -> RawLink<Loc> {
        let at = self.locator.span(group.span());
        let mut link = empty_link(at);
        let what = format!("links[{index}]");
        let field = |key: &str| format!("links[{index}].{key}");
        let mut seen = Vec::new();
        for segment in split(group.stream()) {
            let Some(entry) = self.entry(segment, &what, LINK_KEYS, &mut seen) else {
                continue;
            };
            let f = field(&entry.key);
            match entry.key.as_str() {
                "name" => link.name = self.identifier(&entry, &f, "`upper_arm`"),
                "mass" => link.mass = self.number(&entry, &f),
                "length" => link.length = self.number(&entry, &f),
                "com" => link.com = self.number(&entry, &f),
                "inertia" => link.inertia = self.number(&entry, &f),
                "damping" => link.damping = self.number(&entry, &f),
                "shape" => {
                    // A shape that could not be read stands in as a rod, so that validation
                    // does not also report the inertia and com as missing.
                    link.shape = Some(
                        self.shape(&entry, &f)
                            .unwrap_or_else(|| Located::new(RawShape::Rod, entry.value_loc)),
                    );
                }
                _ => {}
            }
        }
        link
    }

    /// `rod`, `point` or `cylinder { radius: … }`.
    fn shape(&mut self, entry: &Entry, field: &str) -> Option<Located<RawShape, Loc>> {
        const EXPECTED: &str = "`rod`, `point` or `cylinder { radius: … }`";
        let tokens = flatten(&entry.value);
        let at = entry.value_loc;
        let (first, rest) = match tokens.split_first() {
            Some((TokenTree::Ident(ident), rest)) => (unraw(ident), rest),
            Some((TokenTree::Literal(literal), [])) => {
                let mut message = format!("{field} must be {EXPECTED}, not a string");
                if let Lit::Str(s) = Lit::new(literal.clone())
                    && matches!(s.value().as_str(), "rod" | "point")
                {
                    let _ = write!(message, "; write `{}` without quotes", s.value());
                }
                self.fail(field, at, message);
                return None;
            }
            _ => {
                let shown = display(&tokens);
                self.fail(
                    field,
                    at,
                    format!("{field} must be {EXPECTED}, found `{shown}`"),
                );
                return None;
            }
        };
        match (first.as_str(), rest) {
            ("rod", []) => Some(Located::new(RawShape::Rod, at)),
            ("point", []) => Some(Located::new(RawShape::Point, at)),
            ("rod" | "point", extra) => {
                self.trailing(field, extra, "the shape");
                None
            }
            ("cylinder", [TokenTree::Group(g)]) if g.delimiter() == Delimiter::Brace => {
                let what = format!("{field}.cylinder");
                let mut seen = Vec::new();
                let mut radius = None;
                let mut unreadable = false;
                for segment in split(g.stream()) {
                    let Some(entry) = self.entry(segment, &what, CYLINDER_KEYS, &mut seen) else {
                        unreadable = true;
                        continue;
                    };
                    let f = format!("{what}.radius");
                    radius = self.number(&entry, &f);
                    unreadable |= radius.is_none();
                }
                match radius {
                    Some(r) => Some(Located::new(RawShape::Cylinder { radius: r.value }, at)),
                    None => {
                        if !unreadable {
                            let loc = self.locator.span(g.span());
                            self.diags.at(
                                loc,
                                format!(
                                    "{what} has no radius: expected `cylinder {{ radius: … }}` \
                                     (the radius in m)"
                                ),
                            );
                        }
                        self.failed.push(field.to_string());
                        None
                    }
                }
            }
            ("cylinder", _) => {
                self.fail(
                    field,
                    at,
                    "a cylinder needs its radius: `shape: cylinder { radius: 0.04 }` (in m)",
                );
                None
            }
            (other, _) => {
                let mut message = format!("unknown shape `{other}`");
                if let Some(close) = closest(other, &["rod", "point", "cylinder"]) {
                    let _ = write!(message, " (did you mean `{close}`?)");
                }
                let _ = write!(message, "; expected {EXPECTED}");
                self.fail(field, at, message);
                None
            }
        }
    }
}

/// A link with nothing given, located at `at`.
fn empty_link(at: Loc) -> RawLink<Loc> {
    RawLink {
        at,
        name: None,
        mass: None,
        length: None,
        com: None,
        inertia: None,
        damping: None,
        shape: None,
    }
}

/// The value of the number literal for `field` from its digits and suffix.
pub(crate) fn numeric(field: &str, digits: &str, suffix: &str) -> Result<f64, String> {
    if !matches!(suffix, "" | "f64") {
        return Err(format!(
            "{field} must be a plain number, found the suffix `{suffix}`"
        ));
    }
    digits
        .parse::<f64>()
        .map_err(|_| format!("{field} must be a number, found `{digits}{suffix}`"))
}

/// An identifier's name without the `r#` of a raw identifier.
pub(crate) fn unraw(ident: &Ident) -> String {
    let s = ident.to_string();
    match s.strip_prefix("r#") {
        Some(rest) => rest.to_string(),
        None => s,
    }
}

/// Whether `s` looks like an identifier (so that "write it without quotes" is good advice).
pub(crate) fn is_plain_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Tokens as they would be written, shortened for a message.
pub(crate) fn display(tokens: &[TokenTree]) -> String {
    let text = tokens
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(" ");
    if text.chars().count() > 40 {
        let short: String = text.chars().take(37).collect();
        format!("{short}...")
    } else {
        text
    }
}

/// `` `a`, `b` and `c` ``.
fn list(words: &[&str]) -> String {
    let quoted: Vec<String> = words.iter().map(|w| format!("`{w}`")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// The option closest to `word` by edit distance, if it is close enough to be a typo.
fn closest<'a>(word: &str, options: &[&'a str]) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    options
        .iter()
        .map(|o| (edit_distance(word, o), *o))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, o)| o)
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diagonal + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    fn read(body: TokenStream) -> (Parsed, Option<syn::Error>) {
        let group = Group::new(Delimiter::Brace, body);
        let name = Ident::new("Arm", Span::call_site());
        let mut locator = Locator::default();
        let mut diags = Diagnostics::default();
        let parsed = parse_body(&group, &name, &mut locator, &mut diags);
        (parsed, diags.into_error())
    }

    fn messages(error: Option<syn::Error>) -> Vec<String> {
        error
            .map(|e| e.into_iter().map(|e| e.to_string()).collect())
            .unwrap_or_default()
    }

    #[test]
    fn reads_every_key() {
        let (parsed, error) = read(quote! {
            name: lecture_arm,
            gravity: 10,
            angles: absolute,
            links: [
                { name: upper_arm, mass: 2.1, length: 0.3384, com: 0.1692, inertia: 0.025 },
                { mass: 1, length: 0.5, shape: cylinder { radius: 0.04 }, damping: -0.1, },
                { mass: 1e0, length: 5e-1, shape: point },
                { mass: 1.0f64, length: 0.5, shape: rod },
            ],
        });
        assert!(error.is_none(), "{:?}", messages(error));
        let raw = parsed.raw;
        assert_eq!(raw.name.unwrap().value, "lecture_arm");
        assert_eq!(raw.gravity.unwrap().value, 10.0);
        assert_eq!(raw.angles.unwrap().value, "absolute");
        assert_eq!(raw.links.len(), 4);
        let l1 = &raw.links[0];
        assert_eq!(l1.name.as_ref().unwrap().value, "upper_arm");
        assert_eq!(l1.mass.as_ref().unwrap().value, 2.1);
        assert_eq!(l1.length.as_ref().unwrap().value, 0.3384);
        assert_eq!(l1.com.as_ref().unwrap().value, 0.1692);
        assert_eq!(l1.inertia.as_ref().unwrap().value, 0.025);
        assert!(l1.shape.is_none() && l1.damping.is_none());
        let l2 = &raw.links[1];
        assert_eq!(l2.damping.as_ref().unwrap().value, -0.1);
        assert_eq!(
            l2.shape.as_ref().unwrap().value,
            RawShape::Cylinder { radius: 0.04 }
        );
        assert_eq!(raw.links[2].shape.as_ref().unwrap().value, RawShape::Point);
        assert_eq!(raw.links[2].length.as_ref().unwrap().value, 0.5);
        assert_eq!(raw.links[3].shape.as_ref().unwrap().value, RawShape::Rod);
        assert!(parsed.failed.is_empty());
    }

    #[test]
    fn reports_every_syntax_error_and_keeps_reading() {
        let (parsed, error) = read(quote! {
            gravty: 9.81,
            angles: 3,
            links: [
                { mass: "2.1", length: 0.3, com: 0.1, inertia: 0.01, inertia: 0.02 },
                { mass: 1.0 length: 0.5, shape: cube },
                42,
            ],
        });
        let messages = messages(error);
        assert_eq!(
            messages,
            [
                "unknown key `gravty` in the arm (did you mean `gravity`?); the allowed keys are \
                 `name`, `gravity`, `angles`, `damping`, `links` and `muscles`",
                "angles must be an identifier such as `relative` or `absolute`, found the number `3`",
                "links[1].mass must be a number, not a string; write `2.1` without quotes",
                "duplicate key `inertia` in links[1]: each key may be given once",
                "unexpected `length` after the number of `links[2].mass`: missing `,` between two entries?",
                "unknown shape `cube`; expected `rod`, `point` or `cylinder { radius: … }`",
                "links[3] must be a link in braces: `{ mass: …, length: …, com: …, inertia: … }`, found `42`",
            ]
        );
        assert_eq!(parsed.raw.links.len(), 3);
        for field in [
            "links[1].mass",
            "links[2].shape",
            "links[3]",
            "links[3].mass",
        ] {
            assert!(is_failed(field, &parsed.failed), "{field}");
        }
        assert!(!is_failed("links[1].length", &parsed.failed));
        assert!(!is_failed("links[30].mass", &parsed.failed));
    }

    #[test]
    fn missing_links_are_reported_at_the_name() {
        let (parsed, error) = read(quote! { gravity: 9.81 });
        assert_eq!(
            messages(error),
            [
                "`Arm` has no `links`: a model needs at least one link, e.g. \
              `links: [{ mass: 1.0, length: 0.5, shape: rod }]`"
            ]
        );
        assert!(is_failed("links", &parsed.failed));
    }

    #[test]
    fn malformed_entries() {
        let (_, error) = read(quote! {
            , gravity, angles: , 1.5: x, links:: [], links: [{ shape: cylinder }, { shape: cylinder {} }]
        });
        assert_eq!(
            messages(error),
            [
                "unexpected `,`: expected `key: value` before it",
                "`gravity` has no value: expected `gravity: …`",
                "`angles` has no value: expected a value after `:`",
                "expected `key: value` in the arm, with one of the keys `name`, `gravity`, \
                 `angles`, `damping`, `links` and `muscles`",
                "expected a single `:` after `links`",
                "a cylinder needs its radius: `shape: cylinder { radius: 0.04 }` (in m)",
                "links[2].shape.cylinder has no radius: expected `cylinder { radius: … }` (the radius in m)",
            ]
        );
    }

    #[test]
    fn typos_are_matched_to_the_closest_key() {
        assert_eq!(closest("mas", LINK_KEYS), Some("mass"));
        assert_eq!(closest("lenght", LINK_KEYS), Some("length"));
        assert_eq!(closest("colour", LINK_KEYS), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
