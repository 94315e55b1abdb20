//! Validation of the inline model: `armdyn_model::validate`, with its problems turned into
//! compile errors at the offending tokens.

use armdyn_model::muscles::validate_muscles;
use armdyn_model::{IssueKind, Model, MuscleSpec, check_identifier, validate};

use crate::diag::Diagnostics;
use crate::inline::{Parsed, is_failed};

/// Validates a parsed inline model and its muscles, recording every problem in `diags`.
/// Returns the model only when neither reading nor validation found a problem.
pub(crate) fn check(
    parsed: Parsed,
    default_name: &str,
    diags: &mut Diagnostics,
) -> Option<(Model, Vec<MuscleSpec>)> {
    // The muscles against the links as written (their names; a link without one is `link<i>`).
    let links: Vec<String> = parsed
        .raw
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| {
            l.name
                .as_ref()
                .map_or_else(|| format!("link{}", i + 1), |n| n.value.clone())
        })
        .collect();
    let (muscles, issues) = validate_muscles(parsed.muscles, &links);
    for issue in issues {
        if !is_failed(&issue.field, &parsed.failed) {
            diags.at(issue.at, issue.kind.to_string());
        }
    }
    match validate(parsed.raw, default_name) {
        Ok(model) => diags.is_empty().then_some((model, muscles)),
        Err(issues) => {
            for issue in issues {
                // A value that could not be read was reported already; validation only sees
                // it as missing.
                if is_failed(&issue.field, &parsed.failed) {
                    continue;
                }
                let message = match &issue.kind {
                    // The model files quote the values as TOML strings; here they are
                    // identifiers.
                    IssueKind::Angles { got } => {
                        format!("angles must be `relative` or `absolute`, got `{got}`")
                    }
                    IssueKind::Damping { got } => {
                        format!("damping must be `relative` or `absolute`, got `{got}`")
                    }
                    kind => kind.to_string(),
                };
                diags.at(issue.at, message);
            }
            None
        }
    }
}

/// The model name used when the inline model has no `name`: the arm type's name in snake case
/// (`TwoLinkArm` → `two_link_arm`), or `arm` when that is not a usable identifier.
pub(crate) fn default_name(type_name: &str) -> String {
    let chars: Vec<char> = type_name.chars().collect();
    let mut out = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if c.is_uppercase() {
            let prev = i.checked_sub(1).map(|j| chars[j]);
            let next = chars.get(i + 1);
            let boundary = prev.is_some_and(|p| p != '_')
                && (prev.is_some_and(|p| p.is_lowercase() || p.is_ascii_digit())
                    || next.is_some_and(|n| n.is_lowercase()));
            if boundary {
                out.push('_');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    if check_identifier(&out).is_ok() {
        out
    } else {
        "arm".into()
    }
}

#[cfg(test)]
mod tests {
    use super::default_name;

    #[test]
    fn default_names() {
        assert_eq!(default_name("TwoLinkArm"), "two_link_arm");
        assert_eq!(default_name("ME328Pendulum"), "me328_pendulum");
        assert_eq!(default_name("Arm3"), "arm3");
        assert_eq!(default_name("My_Arm"), "my_arm");
        assert_eq!(default_name("Type"), "arm");
        assert_eq!(default_name("Gen"), "arm");
        assert_eq!(default_name("Ärm"), "arm");
    }

    /// The model crate's keyword list agrees with the Rust parser: `syn` refuses every listed
    /// word as an identifier (`gen`, reserved since the 2024 edition, is the one `syn` still
    /// takes), and takes words that merely look like keywords.
    #[test]
    fn the_keyword_list_agrees_with_syn() {
        for k in armdyn_model::RUST_KEYWORDS {
            if *k != "gen" {
                assert!(syn::parse_str::<syn::Ident>(k).is_err(), "{k}");
            }
        }
        for ok in ["union", "raw", "safe", "fn_", "Type", "selfish"] {
            assert!(syn::parse_str::<syn::Ident>(ok).is_ok(), "{ok}");
            assert_eq!(armdyn_model::check_identifier(ok), Ok(()), "{ok}");
        }
    }
}
