//! The lectures' arms as generated code: the build script derives every model in `models/`
//! with armdyn and emits straight-line nalgebra code implementing
//! [`armdyn_runtime::ArmDynamics`]. The same code is committed under `generated/committed/`
//! for review; a test fails when a fresh derivation differs from it.
//!
//! This crate depends on the runtime (nalgebra) and the model types only; Symbolica runs in
//! the build script. [`select`] picks the generated arm of a planar model's structure.

pub mod select;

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

/// MotorNet's arm26, horizontal plane (`models/arm26.toml`): the skeleton and its six
/// rigid-tendon De Groote (2016) muscles on polynomial paths, as one generated
/// [`armdyn_runtime::Musculoskeletal`] arm (`x = (q, q̇, a)`, 10 entries).
pub mod arm26 {
    include!(concat!(env!("OUT_DIR"), "/arm26.rs"));
}

/// OpenSim's Arm26 skeleton with six muscles on geometric paths (`models/arm26_paths.toml`):
/// `l(q)` and its derivatives derived in closed form, as a generated
/// [`armdyn_runtime::Musculoskeletal`] arm.
pub mod arm26_paths {
    include!(concat!(env!("OUT_DIR"), "/arm26_paths.rs"));
}

pub use arm26::{Arm26, Arm26Params};
pub use arm26_paths::{Arm26Paths, Arm26PathsParams};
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
    /// arm26 with elastic tendons (`generated/chains/arm26_elastic.toml`).
    pub mod arm26_elastic {
        include!(concat!(env!("OUT_DIR"), "/arm26_elastic.rs"));
    }
    pub use arm26_elastic::{Arm26Elastic, Arm26ElasticParams};
    /// One link and one muscle at its optimal fibre length at `q = 0`
    /// (`generated/chains/muscle1.toml`).
    pub mod muscle1 {
        include!(concat!(env!("OUT_DIR"), "/muscle1.rs"));
    }
    pub use muscle1::{Muscle1, Muscle1Params};
}

/// The shipped spatial chains (`models/`), the Panda (its URDF, base to the tool centre point)
/// and test chains with prismatic joints and general axes (`generated/chains/spatial*.toml`),
/// generated from `armdyn-spatial`'s structured Newton–Euler equations. Each arm implements
/// `ArmDynamics`, `HandKinematics<T, N, 3>` and `TipPose`, and has every quantity as an
/// inherent method too.
pub mod spatial {
    /// A human arm: three-axis shoulder and elbow (`models/human_arm.toml`), with its six
    /// rigid-tendon De Groote (2016) muscles on 3-D geometric paths: the arm implements
    /// [`armdyn_runtime::Musculoskeletal`] and [`armdyn_runtime::SimdMusculoskeletal`]
    /// (`x = (q, q̇, a)`, 14 entries; the muscles' code in `human_arm_muscles.rs`).
    pub mod human_arm {
        include!(concat!(env!("OUT_DIR"), "/human_arm.rs"));
        include!(concat!(env!("OUT_DIR"), "/human_arm_muscles.rs"));
    }
    /// A SCARA (RRPR) from the Cobra 600 DH table (`models/scara.toml`).
    pub mod scara {
        include!(concat!(env!("OUT_DIR"), "/scara.rs"));
    }
    /// The PUMA 560 (`models/puma560.toml`).
    pub mod puma560 {
        include!(concat!(env!("OUT_DIR"), "/puma560.rs"));
    }
    /// The UR5 (`models/ur5.toml`).
    pub mod ur5 {
        include!(concat!(env!("OUT_DIR"), "/ur5.rs"));
    }
    /// The Franka Emika Panda (`crates/model/tests/data/panda.urdf`, to `panda_hand_tcp`).
    pub mod panda {
        include!(concat!(env!("OUT_DIR"), "/panda.rs"));
    }
    /// A test chain RPR with general axes (`generated/chains/spatial3.toml`).
    pub mod spatial3 {
        include!(concat!(env!("OUT_DIR"), "/spatial3.rs"));
    }
    /// A test chain RPRRP with a merged fixed joint (`generated/chains/spatial5.toml`).
    pub mod spatial5 {
        include!(concat!(env!("OUT_DIR"), "/spatial5.rs"));
    }
    pub use human_arm::{HumanArm, HumanArmParams};
    pub use panda::{Panda, PandaParams};
    pub use puma560::{Puma560, Puma560Params};
    pub use scara::{Scara, ScaraParams};
    pub use spatial3::{Spatial3, Spatial3Params};
    pub use spatial5::{Spatial5, Spatial5Params};
    pub use ur5::{Ur5, Ur5Params};
}

/// Generated regressors (`armdyn_runtime::ArmRegressor`: `τ = Y(q, q̇, q̈) π = Y_b π_b` in the
/// standard inertial parameters with the joints' damping, and the base parameters) of the
/// lecture's two-link arm, the UR5 and the Panda, from `armdyn-identify`'s regressor.
pub mod regressors {
    /// The two-link arm's (`models/two_link.toml`): per link `m mr zz b`.
    pub mod two_link {
        include!(concat!(env!("OUT_DIR"), "/regressor_two_link.rs"));
    }
    /// The UR5's (`models/ur5.toml`).
    pub mod ur5 {
        include!(concat!(env!("OUT_DIR"), "/regressor_ur5.rs"));
    }
    /// The Panda's (`crates/model/tests/data/panda.urdf`, to `panda_hand_tcp`).
    pub mod panda {
        include!(concat!(env!("OUT_DIR"), "/regressor_panda.rs"));
    }
    pub use panda::PandaRegressor;
    pub use two_link::TwoLinkArmRegressor;
    pub use ur5::Ur5Regressor;
}

/// The generated regressors' sources, as [`SOURCES`] (file stems `regressor_<model>`).
pub const REGRESSOR_SOURCES: [(&str, &str); 3] = [
    (
        "regressor_two_link",
        include_str!(concat!(env!("OUT_DIR"), "/regressor_two_link.rs")),
    ),
    (
        "regressor_ur5",
        include_str!(concat!(env!("OUT_DIR"), "/regressor_ur5.rs")),
    ),
    (
        "regressor_panda",
        include_str!(concat!(env!("OUT_DIR"), "/regressor_panda.rs")),
    ),
];

/// Operation counts of the generated muscle path functions of the spatial chains with
/// muscles (`muscle_paths`: `l(q)` and `r(q)`; `muscle_path_derivatives`: with `∂r/∂q`), as a
/// Markdown table.
pub const SPATIAL_MUSCLE_OP_COUNTS: &str =
    include_str!(concat!(env!("OUT_DIR"), "/spatial_muscle_op_counts.md"));

/// Operation counts of every generated function of every model, as a Markdown table whose
/// cells read `adds/multiplies/sin-cos`.
pub const OP_COUNTS: &str = include_str!(concat!(env!("OUT_DIR"), "/op_counts.md"));

/// The generated source of every shipped model (planar, spatial, and the Panda), as
/// `(file stem, source)`, for the freshness test and for review.
pub const SOURCES: [(&str, &str); 12] = [
    ("arm26", include_str!(concat!(env!("OUT_DIR"), "/arm26.rs"))),
    (
        "arm26_paths",
        include_str!(concat!(env!("OUT_DIR"), "/arm26_paths.rs")),
    ),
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
    (
        "human_arm",
        include_str!(concat!(env!("OUT_DIR"), "/human_arm.rs")),
    ),
    (
        "human_arm_muscles",
        include_str!(concat!(env!("OUT_DIR"), "/human_arm_muscles.rs")),
    ),
    ("scara", include_str!(concat!(env!("OUT_DIR"), "/scara.rs"))),
    (
        "puma560",
        include_str!(concat!(env!("OUT_DIR"), "/puma560.rs")),
    ),
    ("ur5", include_str!(concat!(env!("OUT_DIR"), "/ur5.rs"))),
    ("panda", include_str!(concat!(env!("OUT_DIR"), "/panda.rs"))),
];
