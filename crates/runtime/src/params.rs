//! Parameters by identity: what the generated `…Params::from_values` is built on.
//!
//! A generated parameter struct lists its parameters in `PARAMETERS` (and their field names
//! in `NAMES`, in the same order): a [`Parameter`] says what a value is (a mass, a centre of
//! mass component, …), which link or joint it belongs to, and which component it is, so a
//! caller fills an arm from a model by what each value means, not by spelling its name.
//! [`from_parameters`] puts `(parameter, value)` pairs into that order, checking that every
//! parameter is one of them, given once, and that none is missing.

use core::fmt;

/// What a parameter is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamKind {
    /// The gravitational acceleration `g` (m/s²).
    Gravity,
    /// A link's mass (kg).
    Mass,
    /// A planar link's length (m).
    Length,
    /// A centre of mass (m): a planar link's distance from its joint, or a component in a
    /// spatial link's frame.
    Com,
    /// A moment of inertia about the centre of mass (kg·m²): a planar link's, or a component
    /// of a spatial link's tensor.
    Inertia,
    /// A joint's viscous damping (N·m·s/rad, or N·s/m for a prismatic joint).
    Damping,
    /// A translation component of a spatial joint's origin, or of the tip (m).
    Offset,
}

/// Which component of a vector or tensor a parameter is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Component {
    /// Not a component: a scalar (gravity, a mass, a damping, a planar link's values).
    Scalar,
    /// The x component of a vector.
    X,
    /// The y component.
    Y,
    /// The z component.
    Z,
    /// The xx entry of an inertia tensor.
    Xx,
    /// The yy entry.
    Yy,
    /// The zz entry.
    Zz,
    /// The xy product of inertia.
    Xy,
    /// The xz product.
    Xz,
    /// The yz product.
    Yz,
}

impl Component {
    /// The suffix of the parameter's name: `""`, `x` … `z`, `xx` … `yz`.
    pub const fn suffix(self) -> &'static str {
        match self {
            Component::Scalar => "",
            Component::X => "x",
            Component::Y => "y",
            Component::Z => "z",
            Component::Xx => "xx",
            Component::Yy => "yy",
            Component::Zz => "zz",
            Component::Xy => "xy",
            Component::Xz => "xz",
            Component::Yz => "yz",
        }
    }
}

/// A parameter of a generated arm: what it is, the 0-based link (planar) or joint (spatial)
/// it belongs to (`None` for gravity and the tip's offset), and its component.
///
/// Its `Display` is the field name of the generated struct: `g`, then for planar arms `m l r i
/// b` with the 1-based link number (`m1`, `r2`), for spatial arms `mj cjx Ijxx bj pjx` with
/// the 1-based joint number and `ptx` for the tip.
///
/// ```
/// use armdyn_runtime::params::{Component, Parameter};
///
/// assert_eq!(Parameter::GRAVITY.to_string(), "g");
/// assert_eq!(Parameter::com(1).to_string(), "r2");
/// assert_eq!(Parameter::com_component(2, Component::Y).to_string(), "c3y");
/// assert_eq!(Parameter::inertia_component(0, Component::Xz).to_string(), "I1xz");
/// assert_eq!(Parameter::tip(Component::Z).to_string(), "ptz");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Parameter {
    /// What it is.
    pub kind: ParamKind,
    /// The 0-based link or joint; `None` for gravity and the tip.
    pub at: Option<usize>,
    /// The component.
    pub component: Component,
}

impl Parameter {
    /// The gravitational acceleration `g`.
    pub const GRAVITY: Parameter = Parameter {
        kind: ParamKind::Gravity,
        at: None,
        component: Component::Scalar,
    };

    const fn scalar(kind: ParamKind, at: usize) -> Parameter {
        Parameter {
            kind,
            at: Some(at),
            component: Component::Scalar,
        }
    }

    /// The mass of link `at` (0-based; spatial: the link joint `at` moves).
    pub const fn mass(at: usize) -> Parameter {
        Parameter::scalar(ParamKind::Mass, at)
    }

    /// The length of planar link `at`.
    pub const fn length(at: usize) -> Parameter {
        Parameter::scalar(ParamKind::Length, at)
    }

    /// The centre-of-mass distance of planar link `at` from its joint.
    pub const fn com(at: usize) -> Parameter {
        Parameter::scalar(ParamKind::Com, at)
    }

    /// The moment of inertia of planar link `at` about its centre of mass.
    pub const fn inertia(at: usize) -> Parameter {
        Parameter::scalar(ParamKind::Inertia, at)
    }

    /// The damping of joint `at`.
    pub const fn damping(at: usize) -> Parameter {
        Parameter::scalar(ParamKind::Damping, at)
    }

    /// A component (`X`, `Y`, `Z`) of the centre of mass of the link joint `at` moves.
    pub const fn com_component(at: usize, component: Component) -> Parameter {
        Parameter {
            kind: ParamKind::Com,
            at: Some(at),
            component,
        }
    }

    /// An entry (`Xx` … `Yz`) of the inertia tensor of the link joint `at` moves.
    pub const fn inertia_component(at: usize, component: Component) -> Parameter {
        Parameter {
            kind: ParamKind::Inertia,
            at: Some(at),
            component,
        }
    }

    /// A component of the translation of joint `at`'s origin.
    pub const fn offset(at: usize, component: Component) -> Parameter {
        Parameter {
            kind: ParamKind::Offset,
            at: Some(at),
            component,
        }
    }

    /// A component of the tip's translation.
    pub const fn tip(component: Component) -> Parameter {
        Parameter {
            kind: ParamKind::Offset,
            at: None,
            component,
        }
    }

    /// The field name ([`Display`](fmt::Display)).
    pub fn name(&self) -> String {
        self.to_string()
    }
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let scalar = self.component == Component::Scalar;
        let letter = match self.kind {
            ParamKind::Gravity => return f.write_str("g"),
            ParamKind::Mass => "m",
            ParamKind::Length => "l",
            ParamKind::Com if scalar => "r",
            ParamKind::Com => "c",
            ParamKind::Inertia if scalar => "i",
            ParamKind::Inertia => "I",
            ParamKind::Damping => "b",
            ParamKind::Offset => "p",
        };
        match self.at {
            Some(k) => write!(f, "{letter}{}{}", k + 1, self.component.suffix()),
            None => write!(f, "{letter}t{}", self.component.suffix()),
        }
    }
}

/// Why a list of parameter values is not a complete parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamsError {
    /// A parameter the arm does not have.
    Unknown {
        /// The parameter given.
        parameter: Parameter,
    },
    /// A parameter given more than once.
    Duplicate {
        /// The parameter given twice.
        parameter: Parameter,
    },
    /// A parameter without a value.
    Missing {
        /// The parameter.
        parameter: Parameter,
    },
}

impl fmt::Display for ParamsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamsError::Unknown { parameter } => {
                write!(f, "`{parameter}` is not a parameter of the arm")
            }
            ParamsError::Duplicate { parameter } => {
                write!(f, "parameter `{parameter}` is given twice")
            }
            ParamsError::Missing { parameter } => {
                write!(f, "parameter `{parameter}` has no value")
            }
        }
    }
}

impl std::error::Error for ParamsError {}

/// The values of `parameters`, in that order, from `(parameter, value)` pairs in any order.
///
/// # Errors
/// [`ParamsError::Unknown`] for a parameter not in `parameters`, [`ParamsError::Duplicate`]
/// for one given twice, [`ParamsError::Missing`] for the first of `parameters` without a
/// value. Never allocates.
pub fn from_parameters<T: Copy, const K: usize>(
    parameters: &[Parameter; K],
    values: &[(Parameter, T)],
) -> Result<[T; K], ParamsError> {
    let mut slots: [Option<T>; K] = [None; K];
    for &(parameter, value) in values {
        let k = parameters
            .iter()
            .position(|p| *p == parameter)
            .ok_or(ParamsError::Unknown { parameter })?;
        if slots[k].replace(value).is_some() {
            return Err(ParamsError::Duplicate { parameter });
        }
    }
    if let Some(k) = slots.iter().position(Option::is_none) {
        return Err(ParamsError::Missing {
            parameter: parameters[k],
        });
    }
    Ok(slots.map(|v| v.expect("no slot is empty")))
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARAMETERS: [Parameter; 3] =
        [Parameter::GRAVITY, Parameter::mass(0), Parameter::length(0)];

    #[test]
    fn pairs_in_any_order_land_in_the_order_of_the_parameters() {
        let got = from_parameters(
            &PARAMETERS,
            &[
                (Parameter::length(0), 0.3),
                (Parameter::GRAVITY, 9.81),
                (Parameter::mass(0), 2.0),
            ],
        );
        assert_eq!(got, Ok([9.81, 2.0, 0.3]));
    }

    #[test]
    fn unknown_duplicate_and_missing_parameters_are_named() {
        let g = Parameter::GRAVITY;
        let unknown = from_parameters(&PARAMETERS, &[(g, 1.0), (Parameter::mass(1), 2.0)]);
        let unknown = unknown.unwrap_err();
        assert_eq!(
            unknown,
            ParamsError::Unknown {
                parameter: Parameter::mass(1)
            }
        );
        assert_eq!(unknown.to_string(), "`m2` is not a parameter of the arm");
        let twice = from_parameters(&PARAMETERS, &[(g, 1.0), (g, 2.0)]).unwrap_err();
        assert_eq!(twice, ParamsError::Duplicate { parameter: g });
        let missing = from_parameters(&PARAMETERS, &[(g, 1.0), (Parameter::length(0), 2.0)]);
        let missing = missing.unwrap_err();
        assert_eq!(
            missing,
            ParamsError::Missing {
                parameter: Parameter::mass(0)
            }
        );
        assert_eq!(missing.to_string(), "parameter `m1` has no value");
    }

    #[test]
    fn names_are_the_generated_field_names() {
        let cases = [
            (Parameter::inertia(2), "i3"),
            (Parameter::damping(9), "b10"),
            (Parameter::com_component(0, Component::X), "c1x"),
            (Parameter::inertia_component(5, Component::Yz), "I6yz"),
            (Parameter::offset(1, Component::Y), "p2y"),
            (Parameter::tip(Component::X), "ptx"),
        ];
        for (p, name) in cases {
            assert_eq!(p.name(), name);
        }
    }
}
