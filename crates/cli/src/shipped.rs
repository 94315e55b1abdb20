//! The models shipped with armdyn, embedded in the binary, and the lookup of a `MODEL`
//! argument (a file path or a shipped name).

use std::path::Path;

use armdyn_model::Model;

use crate::failure::Failure;

/// A model file shipped in the repository's `models/` folder.
pub struct Shipped {
    /// The name it is selected by on the command line (its file stem).
    pub name: &'static str,
    /// The TOML source.
    pub source: &'static str,
}

/// Every shipped model, in the order `armdyn models` lists them.
pub const SHIPPED: [Shipped; 5] = [
    Shipped {
        name: "one_link",
        source: include_str!("../../../models/one_link.toml"),
    },
    Shipped {
        name: "two_link",
        source: include_str!("../../../models/two_link.toml"),
    },
    Shipped {
        name: "three_link",
        source: include_str!("../../../models/three_link.toml"),
    },
    Shipped {
        name: "double_pendulum",
        source: include_str!("../../../models/double_pendulum.toml"),
    },
    Shipped {
        name: "uno_1989",
        source: include_str!("../../../models/uno_1989.toml"),
    },
];

/// The model `derive` uses when none is given: the lectures' two-link arm.
pub const DEFAULT: &str = "two_link";

impl Shipped {
    /// The origin used in messages about this model, e.g. `models/two_link.toml`.
    pub fn origin(&self) -> String {
        format!("models/{}.toml", self.name)
    }

    /// Parses the embedded source.
    pub fn model(&self) -> Result<Model, Failure> {
        Model::from_toml_str(self.source, &self.origin()).map_err(Failure::model)
    }

    /// The description: the first paragraph of the file's leading comment, joined into one
    /// line (the paragraph ends at the first line that is not a comment or is an empty one).
    pub fn description(&self) -> String {
        let mut words: Vec<&str> = Vec::new();
        for line in self.source.lines() {
            let Some(text) = line.trim_start().strip_prefix('#') else {
                break;
            };
            let text = text.trim();
            if text.is_empty() {
                if words.is_empty() {
                    continue;
                }
                break;
            }
            words.extend(text.split_whitespace());
        }
        words.join(" ")
    }
}

/// The shipped model called `name`, if there is one.
pub fn find(name: &str) -> Option<&'static Shipped> {
    SHIPPED.iter().find(|s| s.name == name)
}

/// The shipped names, comma-separated.
pub fn names() -> String {
    SHIPPED
        .iter()
        .map(|s| s.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Loads the model a `MODEL` argument names: a path to an existing file wins over a shipped
/// name; anything else is an input error that lists the shipped names.
pub fn load(arg: &str) -> Result<Model, Failure> {
    let path = Path::new(arg);
    if path.exists() {
        return Model::from_file(path).map_err(Failure::model);
    }
    match find(arg) {
        Some(shipped) => shipped.model(),
        None => Err(Failure::input(format!(
            "`{arg}` is neither a model file nor a shipped model; shipped models: {}",
            names()
        ))),
    }
}
