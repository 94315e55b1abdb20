//! The lectures' arms as generated code: the build script derives every model in `models/`
//! with armdyn and emits straight-line nalgebra code implementing
//! [`armdyn_runtime::ArmDynamics`]. The same code is committed under `generated/committed/`
//! for review; a test fails when a fresh derivation differs from it.
//!
//! This crate depends on the runtime (nalgebra) only; Symbolica runs in the build script.

/// The neuromechanics lecture's 1-link arm (`models/one_link.toml`).
pub mod one_link {
    include!(concat!(env!("OUT_DIR"), "/one_link.rs"));
}

/// The neuromechanics lecture's 2-link arm (`models/two_link.toml`).
pub mod two_link {
    include!(concat!(env!("OUT_DIR"), "/two_link.rs"));
}

/// The 2-link arm with a hand segment (`models/three_link.toml`).
pub mod three_link {
    include!(concat!(env!("OUT_DIR"), "/three_link.rs"));
}

/// The ME 328 double pendulum: absolute angles, point masses (`models/double_pendulum.toml`).
pub mod double_pendulum {
    include!(concat!(env!("OUT_DIR"), "/double_pendulum.rs"));
}

/// The two-link arm of Uno, Kawato and Suzuki (1989), horizontal plane (`models/uno_1989.toml`).
pub mod uno_1989 {
    include!(concat!(env!("OUT_DIR"), "/uno_1989.rs"));
}

pub use double_pendulum::{DoublePendulum, DoublePendulumParams};
pub use one_link::{OneLinkArm, OneLinkArmParams};
pub use three_link::{ThreeLinkArm, ThreeLinkArmParams};
pub use two_link::{TwoLinkArm, TwoLinkArmParams};
pub use uno_1989::{Uno1989, Uno1989Params};

/// Random chains of 2 to 10 links (`generated/chains/`), generated like the shipped models, for
/// tests and benchmarks.
pub mod chains {
    /// A 2-link chain.
    pub mod chain2 {
        include!(concat!(env!("OUT_DIR"), "/chain2.rs"));
    }
    pub use chain2::{Chain2, Chain2Params};
    /// A 3-link chain.
    pub mod chain3 {
        include!(concat!(env!("OUT_DIR"), "/chain3.rs"));
    }
    pub use chain3::{Chain3, Chain3Params};
    /// A 4-link chain.
    pub mod chain4 {
        include!(concat!(env!("OUT_DIR"), "/chain4.rs"));
    }
    pub use chain4::{Chain4, Chain4Params};
    /// A 5-link chain.
    pub mod chain5 {
        include!(concat!(env!("OUT_DIR"), "/chain5.rs"));
    }
    pub use chain5::{Chain5, Chain5Params};
    /// A 6-link chain.
    pub mod chain6 {
        include!(concat!(env!("OUT_DIR"), "/chain6.rs"));
    }
    pub use chain6::{Chain6, Chain6Params};
    /// A 7-link chain.
    pub mod chain7 {
        include!(concat!(env!("OUT_DIR"), "/chain7.rs"));
    }
    pub use chain7::{Chain7, Chain7Params};
    /// A 8-link chain.
    pub mod chain8 {
        include!(concat!(env!("OUT_DIR"), "/chain8.rs"));
    }
    pub use chain8::{Chain8, Chain8Params};
    /// A 9-link chain.
    pub mod chain9 {
        include!(concat!(env!("OUT_DIR"), "/chain9.rs"));
    }
    pub use chain9::{Chain9, Chain9Params};
    /// A 10-link chain.
    pub mod chain10 {
        include!(concat!(env!("OUT_DIR"), "/chain10.rs"));
    }
    pub use chain10::{Chain10, Chain10Params};
}

/// Operation counts of every generated function of every model, as a Markdown table whose
/// cells read `adds/multiplies/sin-cos`.
pub const OP_COUNTS: &str = include_str!(concat!(env!("OUT_DIR"), "/op_counts.md"));

/// The generated source of every shipped model, as `(file stem, source)`, for the freshness
/// test and for review.
pub const SOURCES: [(&str, &str); 4] = [
    (
        "double_pendulum",
        include_str!(concat!(env!("OUT_DIR"), "/double_pendulum.rs")),
    ),
    (
        "one_link",
        include_str!(concat!(env!("OUT_DIR"), "/one_link.rs")),
    ),
    (
        "three_link",
        include_str!(concat!(env!("OUT_DIR"), "/three_link.rs")),
    ),
    (
        "two_link",
        include_str!(concat!(env!("OUT_DIR"), "/two_link.rs")),
    ),
];
