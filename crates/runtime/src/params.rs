//! Parameters by name: what the generated `…Params::from_values` is built on.
//!
//! A generated parameter struct lists its field names in `NAMES` (`g`, then per link `m l r i
//! b` with the 1-based link number, as the symbol table of the derivation names them).
//! [`from_named`] puts `(name, value)` pairs into that order, checking that every name is one
//! of them, given once, and that none is missing.

use core::fmt;

/// Why a list of named values is not a complete parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamsError<'a> {
    /// A name that is not a parameter of the arm.
    Unknown {
        /// The name given.
        name: &'a str,
    },
    /// A name given more than once.
    Duplicate {
        /// The name given twice.
        name: &'a str,
    },
    /// A parameter without a value.
    Missing {
        /// The parameter's name.
        name: &'static str,
    },
}

impl fmt::Display for ParamsError<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamsError::Unknown { name } => write!(f, "`{name}` is not a parameter of the arm"),
            ParamsError::Duplicate { name } => write!(f, "parameter `{name}` is given twice"),
            ParamsError::Missing { name } => write!(f, "parameter `{name}` has no value"),
        }
    }
}

impl std::error::Error for ParamsError<'_> {}

/// The values of `names`, in that order, from `(name, value)` pairs in any order.
///
/// # Errors
/// [`ParamsError::Unknown`] for a name not in `names`, [`ParamsError::Duplicate`] for a name
/// given twice, [`ParamsError::Missing`] for the first of `names` without a value. Never
/// allocates.
pub fn from_named<'a, T: Copy, const K: usize>(
    names: &[&'static str; K],
    values: &[(&'a str, T)],
) -> Result<[T; K], ParamsError<'a>> {
    let mut slots: [Option<T>; K] = [None; K];
    for &(name, value) in values {
        let k = names
            .iter()
            .position(|n| *n == name)
            .ok_or(ParamsError::Unknown { name })?;
        if slots[k].replace(value).is_some() {
            return Err(ParamsError::Duplicate { name });
        }
    }
    if let Some(k) = slots.iter().position(Option::is_none) {
        return Err(ParamsError::Missing { name: names[k] });
    }
    Ok(slots.map(|v| v.expect("no slot is empty")))
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 3] = ["g", "m1", "l1"];

    #[test]
    fn pairs_in_any_order_land_in_the_order_of_the_names() {
        let got = from_named(&NAMES, &[("l1", 0.3), ("g", 9.81), ("m1", 2.0)]);
        assert_eq!(got, Ok([9.81, 2.0, 0.3]));
    }

    #[test]
    fn unknown_duplicate_and_missing_names_are_named() {
        let unknown = from_named(&NAMES, &[("g", 1.0), ("x1", 2.0)]).unwrap_err();
        assert_eq!(unknown, ParamsError::Unknown { name: "x1" });
        assert_eq!(unknown.to_string(), "`x1` is not a parameter of the arm");
        let twice = from_named(&NAMES, &[("g", 1.0), ("g", 2.0)]).unwrap_err();
        assert_eq!(twice, ParamsError::Duplicate { name: "g" });
        let missing = from_named(&NAMES, &[("g", 1.0), ("l1", 2.0)]).unwrap_err();
        assert_eq!(missing, ParamsError::Missing { name: "m1" });
        assert_eq!(missing.to_string(), "parameter `m1` has no value");
    }
}
