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

pub use double_pendulum::{DoublePendulum, DoublePendulumParams};
pub use one_link::{OneLinkArm, OneLinkArmParams};
pub use three_link::{ThreeLinkArm, ThreeLinkArmParams};
pub use two_link::{TwoLinkArm, TwoLinkArmParams};

/// Random 4-, 5- and 6-link chains (`generated/chains/`), generated like the shipped models, for
/// tests and benchmarks.
pub mod chains {
    /// A 4-link chain.
    pub mod chain4 {
        include!(concat!(env!("OUT_DIR"), "/chain4.rs"));
    }
    /// A 5-link chain.
    pub mod chain5 {
        include!(concat!(env!("OUT_DIR"), "/chain5.rs"));
    }
    /// A 6-link chain.
    pub mod chain6 {
        include!(concat!(env!("OUT_DIR"), "/chain6.rs"));
    }
    pub use chain4::Chain4;
    pub use chain5::Chain5;
    pub use chain6::Chain6;
}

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
