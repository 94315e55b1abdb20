//! The one identifier check of armdyn.
//!
//! Model names, link names and the type names of generated arms all end up as Rust
//! identifiers in generated code, so they must be ASCII identifiers
//! (`[A-Za-z_][A-Za-z0-9_]*`) that are not Rust keywords. The TOML front end, the
//! `arm_dynamics!` macro and `armdyn codegen --type-name` all use [`check_identifier`].

/// Why a string is not usable as an identifier in generated code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum IdentifierError {
    /// The string is empty.
    #[error("is empty; a name must be an identifier such as `upper_arm`")]
    Empty,
    /// The string has a character other than ASCII letters, digits and `_`, or starts with a
    /// digit.
    #[error(
        "is not a valid identifier (use ASCII letters, digits and `_`, not starting with a digit)"
    )]
    NotIdentifier,
    /// The string is a Rust keyword (or `_`).
    #[error("is a Rust keyword and cannot be used as a name")]
    Keyword,
}

/// The strict and reserved keywords of Rust (2024 edition, which includes those of every
/// earlier edition), and the lone underscore: none can be an identifier. Weak keywords
/// (`union`, `raw`, `safe`, `macro_rules`) are identifiers outside their contexts and are not
/// listed.
#[rustfmt::skip]
pub const RUST_KEYWORDS: &[&str] = &[
    // Strict.
    "_", "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
    "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move",
    "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true",
    "type", "unsafe", "use", "where", "while",
    // Reserved.
    "abstract", "become", "box", "do", "final", "gen", "macro", "override", "priv", "try",
    "typeof", "unsized", "virtual", "yield",
];

/// Checks that `s` is an ASCII identifier (`[A-Za-z_][A-Za-z0-9_]*`) and not a Rust keyword.
///
/// The error's message completes a sentence that starts with the name:
///
/// ```
/// use armdyn_model::{IdentifierError, check_identifier};
///
/// assert_eq!(check_identifier("upper_arm"), Ok(()));
/// assert_eq!(check_identifier("fn"), Err(IdentifierError::Keyword));
/// assert_eq!(check_identifier("2nd"), Err(IdentifierError::NotIdentifier));
/// assert_eq!(
///     format!("`gen` {}", check_identifier("gen").unwrap_err()),
///     "`gen` is a Rust keyword and cannot be used as a name"
/// );
/// ```
pub fn check_identifier(s: &str) -> Result<(), IdentifierError> {
    let mut chars = s.chars();
    let Some(first) = chars.next() else {
        return Err(IdentifierError::Empty);
    };
    let valid = (first.is_ascii_alphabetic() || first == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(IdentifierError::NotIdentifier);
    }
    if RUST_KEYWORDS.contains(&s) {
        return Err(IdentifierError::Keyword);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keywords_of_every_kind_are_refused() {
        for k in [
            "fn", "Self", "async", "gen", "try", "yield", "abstract", "_",
        ] {
            assert_eq!(check_identifier(k), Err(IdentifierError::Keyword), "{k}");
        }
        // Weak keywords and near misses are identifiers.
        for ok in [
            "union", "raw", "safe", "r#fn2", "fn_", "_fn", "Type", "self_",
        ] {
            let expect = if ok.contains('#') {
                Err(IdentifierError::NotIdentifier)
            } else {
                Ok(())
            };
            assert_eq!(check_identifier(ok), expect, "{ok}");
        }
        assert_eq!(check_identifier(""), Err(IdentifierError::Empty));
        assert_eq!(check_identifier("ärm"), Err(IdentifierError::NotIdentifier));
        assert_eq!(
            check_identifier("9lives"),
            Err(IdentifierError::NotIdentifier)
        );
    }
}
