//! The inline spatial chain: `{ gravity: [0, 0, -9.81], joints: [ { … }, … ] }` (or a DH table,
//! `convention: standard, dh: [ … ]`) read into the model crate's raw tree located at the
//! macro's tokens, and read from it by `armdyn_model::spatial_raw::spatial_from_raw`, the same
//! reader as the model files' — so the keys and the rules are exactly theirs.
//!
//! The values are Rust tokens instead of TOML: tables are braces `{ key: value, … }`, lists are
//! brackets `[…]`, numbers are integer or float literals with an optional leading `-`, names
//! and joint types are identifiers, and angles may be written `pi/2`, `-pi`, `3*pi/4`.
//!
//! Only the syntax is checked here (well-formed `key: value` entries, no repeated key, tokens
//! that make a value); a value that cannot be read is marked
//! [`RawValue::Invalid`], so that the reader says nothing more about it.

use std::fmt::Write as _;

use armdyn_model::muscles::validate_spatial_muscles;
use armdyn_model::spatial_raw::{
    Dialect, Node, RawTable, RawValue, is_spatial_key, spatial_from_raw,
};
use armdyn_model::{Located, MuscleSpec, SpatialLinks, SpatialModel};
use proc_macro2::{Delimiter, Group, Ident, Punct, Spacing, Span, TokenStream, TokenTree};
use syn::Lit;

use crate::diag::{Diagnostics, Loc, Locator};
use crate::inline::{
    Segment, display, flatten, is_failed, is_plain_identifier, numeric, split, unraw,
};

/// The top-level keys of an inline model, with their spans.
fn top_keys(body: &Group) -> Vec<(String, Span)> {
    split(body.stream())
        .into_iter()
        .filter_map(|segment| match segment {
            Segment::Tokens(tokens) => match (tokens.first(), tokens.get(1)) {
                (Some(TokenTree::Ident(key)), Some(TokenTree::Punct(p))) if p.as_char() == ':' => {
                    Some((unraw(key), key.span()))
                }
                _ => None,
            },
            Segment::Stray(_) => None,
        })
        .collect()
}

/// Whether the inline model is a spatial chain: it has `joints`, `dh` or `convention` at the
/// top level, as a model file does.
pub(crate) fn is_spatial(body: &Group) -> bool {
    top_keys(body).iter().any(|(k, _)| is_spatial_key(k))
}

/// Reads and validates the inline spatial chain in `body` (the braces after the struct name
/// `name`), recording every problem in `diags`. Returns the model only when there is none.
pub(crate) fn parse_body(
    body: &Group,
    name: &Ident,
    default_name: &str,
    locator: &mut Locator,
    diags: &mut Diagnostics,
) -> Option<(SpatialModel, Vec<MuscleSpec>)> {
    let root_at = locator.span(name.span());
    // `muscles: [ … ]` is read by the planar models' muscle reader and checked against the
    // chain's links afterwards, as a model file's `[[muscles]]` are; the rest by the chain's.
    let mut chain = TokenStream::new();
    let mut muscles_segment = None;
    for segment in split(body.stream()) {
        match segment {
            Segment::Tokens(tokens)
                if matches!(
                    (tokens.first(), tokens.get(1)),
                    (Some(TokenTree::Ident(key)), Some(TokenTree::Punct(p)))
                        if unraw(key) == "muscles" && p.as_char() == ':'
                ) =>
            {
                if muscles_segment.is_some() {
                    let at = locator.span(tokens[0].span());
                    diags.at(at, "duplicate key `muscles`: each key may be given once");
                } else {
                    muscles_segment = Some(Segment::Tokens(tokens));
                }
            }
            Segment::Tokens(tokens) => {
                chain.extend(tokens);
                chain.extend([TokenTree::Punct(Punct::new(',', Spacing::Alone))]);
            }
            Segment::Stray(span) => {
                let mut comma = Punct::new(',', Spacing::Alone);
                comma.set_span(span);
                chain.extend([TokenTree::Punct(comma)]);
            }
        }
    }
    let (raw_muscles, failed) = match muscles_segment {
        Some(segment) => crate::inline::parse_muscles(segment, locator, diags),
        None => (Vec::new(), Vec::new()),
    };
    let mut reader = Reader { locator, diags };
    let mut root = reader.table(chain, "", "the arm");
    // A planar model's links in a spatial chain: one error, at the key.
    if let Some(i) = root.entries.iter().position(|(k, _)| k.value == "links") {
        let (key, _) = root.entries.remove(i);
        let spatial = top_keys(body)
            .into_iter()
            .find(|(k, _)| is_spatial_key(k))
            .map_or_else(|| "joints".to_string(), |(k, _)| k);
        reader.diags.at(
            key.at,
            format!(
                "`links` belongs to a planar arm and `{spatial}` to a spatial chain: a model is one \
                 or the other, not both (planar: `links: [{{ mass, length, … }}]`; spatial: \
                 `joints: [{{ type, axis, link: {{ … }} }}]`)"
            ),
        );
    }
    let skeleton = spatial_from_raw(&root, &root_at, default_name, Dialect::Rust);
    let links = skeleton.as_ref().ok().map(|l| SpatialLinks::of(&l.model));
    let (muscles, issues) = validate_spatial_muscles(raw_muscles, links.as_ref());
    for issue in issues {
        if !is_failed(&issue.field, &failed) {
            diags.at(issue.at, issue.kind.to_string());
        }
    }
    match skeleton {
        Ok(loaded) => diags.is_empty().then_some((loaded.model, muscles)),
        Err(problems) => {
            if problems.is_empty() && diags.is_empty() {
                diags.at(root_at, "the model is incomplete");
            }
            for p in problems {
                diags.at(p.at, p.message);
            }
            None
        }
    }
}

struct Reader<'a> {
    locator: &'a mut Locator,
    diags: &'a mut Diagnostics,
}

impl Reader<'_> {
    /// The entries `key: value, …` of a table at `path` (named `what` in messages).
    fn table(&mut self, stream: TokenStream, path: &str, what: &str) -> RawTable<Loc> {
        let mut table = RawTable::default();
        for segment in split(stream) {
            let tokens = match segment {
                Segment::Stray(span) => {
                    let loc = self.locator.span(span);
                    self.diags
                        .at(loc, "unexpected `,`: expected `key: value` before it");
                    continue;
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
                            "expected `key: value` in {what}, found `{}`",
                            display(&tokens)
                        ),
                    );
                    continue;
                }
            };
            let key_loc = self.locator.span(key.span());
            let name = unraw(&key);
            let field = if path.is_empty() {
                name.clone()
            } else {
                format!("{path}.{name}")
            };
            let duplicate = table.entries.iter().any(|(k, _)| k.value == name);
            if duplicate {
                self.diags.at(
                    key_loc,
                    format!("duplicate key `{field}`: each key may be given once"),
                );
            }
            let malformed = match tokens.get(1) {
                Some(TokenTree::Punct(p)) if p.as_char() == ':' && tokens.len() > 2 => {
                    (p.spacing() == proc_macro2::Spacing::Joint
                        && matches!(tokens.get(2), Some(TokenTree::Punct(q)) if q.as_char() == ':'))
                    .then(|| (p.span(), format!("expected a single `:` after `{name}`")))
                }
                Some(TokenTree::Punct(p)) if p.as_char() == ':' => Some((
                    p.span(),
                    format!("`{name}` has no value: expected a value after `:`"),
                )),
                None => Some((
                    key.span(),
                    format!("`{name}` has no value: expected `{name}: …`"),
                )),
                Some(other) => Some((
                    other.span(),
                    format!("expected `:` after `{name}`, found `{other}`"),
                )),
            };
            if duplicate {
                continue;
            }
            if let Some((span, message)) = malformed {
                // Kept as a value already reported, so that the key is not also missing.
                let loc = self.locator.span(span);
                let value = self.invalid(loc, message);
                table.entries.push((Located::new(name, key_loc), value));
                continue;
            }
            let value = self.value(&tokens[2..], &field, key.span());
            table.entries.push((Located::new(name, key_loc), value));
        }
        table
    }

    /// Records an error at `loc` and marks the value as read and reported.
    fn invalid(&mut self, loc: Loc, message: impl std::fmt::Display) -> Node<Loc> {
        self.diags.at(loc, message);
        Located::new(RawValue::Invalid, loc)
    }

    /// One value: `{ … }`, `[ … ]`, a number, an identifier or an angle expression.
    fn value(&mut self, tokens: &[TokenTree], field: &str, fallback: Span) -> Node<Loc> {
        let tokens = flatten(tokens);
        let at = self.locator.tokens(&tokens, fallback);
        let value = match tokens.as_slice() {
            [TokenTree::Group(g)] if g.delimiter() == Delimiter::Brace => {
                RawValue::Table(self.table(g.stream(), field, field))
            }
            [TokenTree::Group(g)] if g.delimiter() == Delimiter::Bracket => {
                let mut items = Vec::new();
                let mut stray = false;
                for segment in split(g.stream()) {
                    match segment {
                        Segment::Stray(span) => {
                            let loc = self.locator.span(span);
                            self.diags
                                .at(loc, "unexpected `,`: expected a value before it");
                            stray = true;
                        }
                        Segment::Tokens(item) => {
                            let f = format!("{field}[{}]", items.len() + 1);
                            items.push(self.value(&item, &f, g.span()));
                        }
                    }
                }
                if stray {
                    // Reported; its length is not the user's.
                    RawValue::Invalid
                } else {
                    RawValue::Array(items)
                }
            }
            [TokenTree::Ident(ident)] => RawValue::Text(unraw(ident)),
            [TokenTree::Literal(literal)] => return self.literal(literal, false, field, at),
            [TokenTree::Punct(minus), TokenTree::Literal(literal)] if minus.as_char() == '-' => {
                return self.literal(literal, true, field, at);
            }
            _ if is_angle_expression(&tokens) => {
                RawValue::Text(tokens.iter().map(ToString::to_string).collect())
            }
            [first, rest @ ..] if !rest.is_empty() && is_complete(first) => {
                let loc = self.locator.tokens(rest, fallback);
                let mut message = format!("unexpected `{}` after the value of `{field}`", rest[0]);
                if matches!((rest.first(), rest.get(1)), (Some(TokenTree::Ident(_)), Some(TokenTree::Punct(p))) if p.as_char() == ':')
                {
                    message.push_str(": missing `,` between two entries?");
                } else {
                    message.push_str(": expected `,` or the end of the table");
                }
                return self.invalid(loc, message);
            }
            _ => {
                return self.invalid(
                    at,
                    format!(
                        "{field} must be a number, an identifier, an angle such as `pi/2`, a list \
                         `[…]` or a table `{{ … }}`, found `{}`",
                        display(&tokens)
                    ),
                );
            }
        };
        Located::new(value, at)
    }

    /// A literal value (negated when `negative`).
    fn literal(
        &mut self,
        literal: &proc_macro2::Literal,
        negative: bool,
        field: &str,
        at: Loc,
    ) -> Node<Loc> {
        let sign = if negative { -1.0 } else { 1.0 };
        let value = match Lit::new(literal.clone()) {
            Lit::Int(i) => numeric(field, i.base10_digits(), i.suffix())
                .map(|v| RawValue::Integer(Some(sign * v))),
            Lit::Float(f) => numeric(field, f.base10_digits(), f.suffix())
                .map(|v| RawValue::Float(Some(sign * v))),
            Lit::Str(s) if !negative => {
                let text = s.value();
                let mut message = format!("{field} must not be a string");
                if is_plain_identifier(&text)
                    || text.trim().parse::<f64>().is_ok()
                    || is_angle_text(&text)
                {
                    let _ = write!(message, "; write `{}` without quotes", text.trim());
                } else {
                    message.push_str(
                        ": the macro takes numbers, identifiers and angles such as `pi/2`",
                    );
                }
                Err(message)
            }
            Lit::Bool(_) => Ok(RawValue::Other("a boolean")),
            _ => Err(format!("{field} must be a number, found `{literal}`")),
        };
        match value {
            Ok(value) => Located::new(value, at),
            Err(message) => self.invalid(at, message),
        }
    }
}

/// Whether a token is a value by itself (so that tokens after it are a missing comma).
fn is_complete(token: &TokenTree) -> bool {
    matches!(token, TokenTree::Ident(_) | TokenTree::Literal(_))
        || matches!(token, TokenTree::Group(g) if g.delimiter() != Delimiter::Parenthesis)
}

/// Whether the tokens are an angle expression such as `pi/2`, `-pi` or `3*pi/4`: `pi`, integer
/// literals and `- + * /`, with `pi` among them. The model's reader checks its form.
fn is_angle_expression(tokens: &[TokenTree]) -> bool {
    tokens
        .iter()
        .any(|t| matches!(t, TokenTree::Ident(i) if i == "pi"))
        && tokens.iter().all(|t| match t {
            TokenTree::Ident(i) => i == "pi",
            TokenTree::Punct(p) => matches!(p.as_char(), '-' | '+' | '*' | '/'),
            TokenTree::Literal(l) => matches!(Lit::new(l.clone()), Lit::Int(_)),
            TokenTree::Group(_) => false,
        })
}

/// Whether a string looks like an angle expression (`"pi/2"`).
fn is_angle_text(s: &str) -> bool {
    s.contains("pi")
        && s.chars()
            .all(|c| c.is_ascii_digit() || "pi-+*/ ".contains(c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    fn read(body: TokenStream) -> (Option<SpatialModel>, Vec<String>) {
        let group = Group::new(Delimiter::Brace, body);
        let name = Ident::new("Arm", Span::call_site());
        let mut locator = Locator::default();
        let mut diags = Diagnostics::default();
        let model = parse_body(&group, &name, "arm", &mut locator, &mut diags).map(|(m, _)| m);
        let messages = diags
            .into_error()
            .map(|e| e.into_iter().map(|e| e.to_string()).collect())
            .unwrap_or_default();
        (model, messages)
    }

    #[test]
    fn reads_a_chain_as_the_model_file_does() {
        let (model, messages) = read(quote! {
            gravity: [0.0, 0, -9.81],
            base: ground,
            tip: { xyz: [0.1, 0, 0] },
            joints: [
                { name: yaw, type: revolute, origin: { xyz: [0, 0, 0.1], rpy: [0, -pi/2, 3*pi/4] },
                  axis: [0, 0, 2], damping: 0.5, limits: { lower: -pi, upper: pi },
                  link: { name: l1, mass: 1, com: [0, 0, 0.05],
                          inertia: { ixx: 0.01, iyy: 0.02, izz: 0.015, ixy: -0.001 } } },
                { name: slide, type: prismatic, axis: [1, 0, 0], limits: { lower: 0, upper: 0.3 },
                  link: { mass: 0.5, shape: { cylinder: { radius: 0.02, length: 0.2, axis: [1, 0, 0] } } } },
                { type: fixed, link: { name: r#tool, mass: 0.1, shape: point } },
            ],
        });
        assert!(messages.is_empty(), "{messages:?}");
        let m = model.unwrap();
        let toml = r#"
            name = "arm"
            gravity = [0.0, 0, -9.81]
            base = "ground"
            tip = { xyz = [0.1, 0, 0] }
            [[joints]]
            name = "yaw"
            type = "revolute"
            origin = { xyz = [0, 0, 0.1], rpy = [0, "-pi/2", "3*pi/4"] }
            axis = [0, 0, 2]
            damping = 0.5
            limits = { lower = "-pi", upper = "pi" }
            [joints.link]
            name = "l1"
            mass = 1
            com = [0, 0, 0.05]
            inertia = { ixx = 0.01, iyy = 0.02, izz = 0.015, ixy = -0.001 }
            [[joints]]
            name = "slide"
            type = "prismatic"
            axis = [1, 0, 0]
            limits = { lower = 0, upper = 0.3 }
            [joints.link]
            mass = 0.5
            shape = { cylinder = { radius = 0.02, length = 0.2, axis = [1, 0, 0] } }
            [[joints]]
            type = "fixed"
            [joints.link]
            name = "tool"
            mass = 0.1
            shape = "point"
        "#;
        assert_eq!(m, SpatialModel::from_toml_str(toml, "arm.toml").unwrap());
        assert_eq!(m.joints[0].axis, [0.0, 0.0, 1.0]);
        assert_eq!(m.joints[1].link.name, "link2");
    }

    #[test]
    fn reports_every_problem_at_once() {
        let (model, messages) = read(quote! {
            links: [{ mass: 1, length: 1, shape: rod }],
            gravity: 9.81,
            joints: [
                { name: a, type: screw, axis: [0, 0, 1], colour: red, link: { mass: 1, shape: point } },
                { name: b, type: revolute, type: prismatic, axis: [0, 0, 0], link: { mass: -1, shape: point } },
                { type: revolute, axis: [0, 0, 1], link: { mass: 1, inertia: { ixx: 1, iyy: 1, izz: 1, ixy: 2 } } },
                { name: "d", type: revolute, axis: [0, 1, 0] link: {} },
            ],
        });
        assert!(model.is_none());
        assert_eq!(
            messages,
            [
                "`links` belongs to a planar arm and `joints` to a spatial chain: a model is one \
                 or the other, not both (planar: `links: [{ mass, length, … }]`; spatial: \
                 `joints: [{ type, axis, link: { … } }]`)",
                "gravity of a spatial model is a vector [gx, gy, gz] in m/s² in the base frame, e.g. [0, 0, -9.81]",
                "joints[1].type must be `revolute`, `continuous`, `prismatic` or `fixed`, got `screw`",
                "unknown key `joints[1].colour`; expected one of `name`, `type`, `origin`, `axis`, `damping`, `limits`, `link`",
                "duplicate key `joints[2].type`: each key may be given once",
                "joints[2].axis must be a nonzero direction, got [0.0, 0.0, 0.0]",
                "joints[2].link.mass must be > 0 kg, got -1 (leave out mass, com, inertia and shape for a massless link)",
                "joints[3].link.inertia is not positive semi-definite: its principal moments are \
                 -1.000000e0, 1.000000e0, 3.000000e0 kg·m²",
                "joints[4].name must not be a string; write `d` without quotes",
                "unexpected `link` after the value of `joints[4].axis`: missing `,` between two entries?",
            ]
        );
    }

    /// A malformed entry or list is reported once: its key is not also missing, nor its list
    /// of the wrong length.
    #[test]
    fn a_malformed_entry_is_reported_once() {
        let (model, messages) = read(quote! {
            joints: [{ type revolute, axis: [0, , 1], link: { mass:, shape: point } }],
        });
        assert!(model.is_none());
        assert_eq!(
            messages,
            [
                "expected `:` after `type`, found `revolute`",
                "unexpected `,`: expected a value before it",
                "`mass` has no value: expected a value after `:`",
            ]
        );
    }

    #[test]
    fn muscles_are_read_with_the_chain_and_checked_against_its_links() {
        let body = quote! {
            joints: [
                { name: elbow, type: revolute, axis: [0, -1, 0],
                  link: { name: forearm, mass: 1.2, com: [0, 0, -0.12],
                          inertia: { ixx: 0.006, iyy: 0.006, izz: 0.001 } } },
            ],
            muscles: [
                { name: biceps, max_isometric_force: 600.0, optimal_fiber_length: 0.12,
                  tendon_slack_length: 0.2,
                  path: points [ { link: ground, at: [0.02, 0, 0] },
                                 { link: forearm, at: [0.02, 0, -0.05] } ] },
            ],
        };
        let group = Group::new(Delimiter::Brace, body);
        let name = Ident::new("Arm", Span::call_site());
        let (mut locator, mut diags) = (Locator::default(), Diagnostics::default());
        let (model, muscles) =
            parse_body(&group, &name, "arm", &mut locator, &mut diags).expect("no problem");
        assert_eq!(model.dof(), 1);
        assert_eq!(muscles.len(), 1);
        assert_eq!(muscles[0].name, "biceps");
        assert_eq!(muscles[0].max_isometric_force, 600.0);
        assert!(matches!(
            &muscles[0].path,
            armdyn_model::MusclePathSpec::SpatialPoints(points) if points.len() == 2
        ));

        // Twice: one error at the second key; a link the chain does not have: one error.
        let (model, messages) = read(quote! {
            joints: [{ type: revolute, axis: [0, 0, 1], link: { name: forearm, mass: 1.0, shape: point } }],
            muscles: [],
            muscles: [{ name: m, max_isometric_force: 1.0, optimal_fiber_length: 0.1,
                        tendon_slack_length: 0.1,
                        path: points [ { link: ground, at: [0, 0, 0] }, { link: hand, at: [0, 0, 0.1] } ] }],
        });
        assert!(model.is_none());
        assert_eq!(
            messages,
            ["duplicate key `muscles`: each key may be given once"]
        );
        let (model, messages) = read(quote! {
            joints: [{ type: revolute, axis: [0, 0, 1], link: { name: forearm, mass: 1.0, shape: point } }],
            muscles: [{ name: m, max_isometric_force: 1.0, optimal_fiber_length: 0.1,
                        tendon_slack_length: 0.1,
                        path: points [ { link: ground, at: [0, 0, 0] }, { link: hand, at: [0, 0, 0.1] } ] }],
        });
        assert!(model.is_none());
        assert_eq!(messages.len(), 1, "{messages:?}");
        assert!(messages[0].contains("no link named `hand`"), "{messages:?}");
    }

    #[test]
    fn a_dh_table_and_odd_values() {
        let (model, messages) = read(quote! {
            name: rp, convention: standard,
            dh: [
                { joint: revolute, a: 0, alpha: pi/2, d: 0.4, theta: 0, link: { mass: 3, shape: { sphere: { radius: 0.1 } } } },
                { joint: prismatic, a: 0, alpha: 0, d: 0.2, theta: 0, limits: { lower: 0, upper: 0.5 },
                  link: { mass: 1, shape: { rod: { length: 0.5 } } } },
            ],
        });
        assert!(messages.is_empty(), "{messages:?}");
        assert_eq!(model.unwrap().dof(), 2);
        let (model, messages) = read(quote! {
            joints: [{ type: revolute, axis: [0, 0, 1u8], origin: { xyz: (1, 2, 3) }, link: { mass: 1, shape: cube } }],
        });
        assert!(model.is_none());
        assert_eq!(
            messages,
            [
                "joints[1].axis[3] must be a plain number, found the suffix `u8`",
                "joints[1].origin.xyz must be a number, an identifier, an angle such as `pi/2`, a list `[…]` or a table `{ … }`, found `(1 , 2 , 3)`",
                "joints[1].link.shape must be `point` or a table with one of `rod`, `cylinder`, `box`, `sphere`, e.g. `{ cylinder: { radius: 0.04, length: 0.3 } }`",
            ]
        );
    }
}
