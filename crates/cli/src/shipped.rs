//! The models shipped with armdyn, embedded in the binary, and the lookup of a `MODEL`
//! argument (a file path or a shipped name).

use armdyn_model::{AnyModel, Model, SpatialModel};

use crate::failure::Failure;

/// A model file shipped in the repository's `models/` folder.
pub struct Shipped {
    /// The name it is selected by on the command line (its file stem).
    pub name: &'static str,
    /// The TOML source.
    pub source: &'static str,
}

/// Every shipped model, in the order `armdyn models` lists them.
pub const SHIPPED: [Shipped; 7] = [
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
    Shipped {
        name: "arm26",
        source: include_str!("../../../models/arm26.toml"),
    },
    Shipped {
        name: "arm26_paths",
        source: include_str!("../../../models/arm26_paths.toml"),
    },
];

/// Every shipped spatial chain (`[[joints]]` or a DH table), in the order `armdyn models`
/// lists them.
pub const SPATIAL: [Shipped; 4] = [
    Shipped {
        name: "human_arm",
        source: include_str!("../../../models/human_arm.toml"),
    },
    Shipped {
        name: "scara",
        source: include_str!("../../../models/scara.toml"),
    },
    Shipped {
        name: "puma560",
        source: include_str!("../../../models/puma560.toml"),
    },
    Shipped {
        name: "ur5",
        source: include_str!("../../../models/ur5.toml"),
    },
];

/// The model `derive` uses when none is given: the lectures' two-link arm.
pub const DEFAULT: &str = "two_link";

impl Shipped {
    /// The origin used in messages about this model, e.g. `models/two_link.toml`.
    pub fn origin(&self) -> String {
        format!("models/{}.toml", self.name)
    }

    /// Parses the embedded source of a planar model.
    pub fn model(&self) -> Result<Model, Failure> {
        Model::from_toml_str(self.source, &self.origin()).map_err(Failure::model)
    }

    /// Parses the embedded source of a spatial model.
    pub fn spatial_model(&self) -> Result<SpatialModel, Failure> {
        SpatialModel::from_toml_str(self.source, &self.origin()).map_err(Failure::model)
    }

    /// Parses the embedded source, of either kind.
    pub fn any_model(&self) -> Result<AnyModel, Failure> {
        AnyModel::from_toml_str(self.source, &self.origin()).map_err(Failure::model)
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

/// The shipped model (planar or spatial) called `name`, if there is one.
pub fn find(name: &str) -> Option<&'static Shipped> {
    SHIPPED.iter().chain(&SPATIAL).find(|s| s.name == name)
}

/// The shipped names, planar then spatial, comma-separated.
pub fn names() -> String {
    SHIPPED
        .iter()
        .chain(&SPATIAL)
        .map(|s| s.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Loads the model a `MODEL` argument names, of either kind ([`armdyn::read`] without chain
/// options): a path to an existing file wins over a shipped name (a `.urdf` file is imported
/// with its default root and tip); anything else is an input error that lists the shipped
/// names.
pub fn load_any(arg: &str) -> Result<AnyModel, Failure> {
    match armdyn::read(arg, &armdyn::LoadOptions::default()) {
        Ok(read) => Ok(read.model),
        // The commands that call this take no --root or --tip: no hint to give them.
        Err(armdyn::LoadError::Model(e)) => Err(Failure::model(e)),
        Err(e) => Err(crate::arms::refused(arg, "", e)),
    }
}

/// Loads the planar model a `MODEL` argument names (see [`load_any`]); a spatial model is an
/// input error, since the command that asks works on planar arms. (No command is planar-only
/// at the moment; the tests load planar models with it.)
#[cfg_attr(not(test), allow(dead_code))]
pub fn load(arg: &str) -> Result<Model, Failure> {
    match load_any(arg)? {
        AnyModel::Planar(model) => Ok(model),
        AnyModel::Spatial(model) => Err(Failure::input(format!(
            "`{arg}` is a spatial model ({} joints in 3-D); this command takes planar arms \
             (planar shipped models: {})",
            model.dof(),
            SHIPPED
                .iter()
                .map(|s| s.name)
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

#[cfg(test)]
mod tests {
    /// The library reads the models this binary lists, under the same names and in the same
    /// order (its unknown-name error lists them), from the same files.
    #[test]
    fn the_library_ships_the_models_listed_here() {
        let here: Vec<(&str, &str)> = super::SHIPPED
            .iter()
            .chain(&super::SPATIAL)
            .map(|s| (s.name, s.source))
            .collect();
        assert_eq!(here, armdyn::SHIPPED.to_vec());
    }
}
