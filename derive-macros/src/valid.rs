//! Validation of the inline model: `armdyn_model::validate`, with its problems turned into
//! compile errors at the offending tokens.

use armdyn_model::{Model, validate};

use crate::diag::Diagnostics;
use crate::inline::{Parsed, is_failed};

/// Validates a parsed inline model, recording every problem in `diags`. Returns the model only
/// when neither reading nor validation found a problem.
pub(crate) fn check(parsed: Parsed, default_name: &str, diags: &mut Diagnostics) -> Option<Model> {
    let parsed_angles = parsed.raw.angles.as_ref().map(|a| a.value.clone());
    match validate(parsed.raw, default_name) {
        Ok(model) => diags.is_empty().then_some(model),
        Err(issues) => {
            for issue in issues {
                // A value that could not be read was reported already; validation only sees
                // it as missing.
                if is_failed(&issue.field, &parsed.failed) {
                    continue;
                }
                if issue.field == "angles" {
                    // The model crate's message quotes the values as TOML strings; here they
                    // are identifiers.
                    let got = parsed_angles.as_deref().unwrap_or_default();
                    diags.at(
                        issue.at,
                        format!("angles must be `relative` or `absolute`, got `{got}`"),
                    );
                } else {
                    diags.at(issue.at, issue.message);
                }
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
    let ascii = out
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && out.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    // `syn` refuses keywords as identifiers; `gen` is reserved since the 2024 edition.
    let keyword = syn::parse_str::<syn::Ident>(&out).is_err() || out == "gen";
    if ascii && !keyword { out } else { "arm".into() }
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
}
