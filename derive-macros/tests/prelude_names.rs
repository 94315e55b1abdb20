//! Arms named like items of Rust's prelude — `Result` and `Default`, as `armdyn codegen` names
//! the models `result` and `default`, and `Option`, `Some`, `Copy` — compile and answer the
//! one-link pendulum's closed form: the generated code (`armdyn-codegen`, which both the macro
//! and `armdyn codegen` use) names the prelude's items by their full paths, so a struct that
//! shadows one of them changes nothing.
//!
//! Compiling this file is the test: before the paths were qualified, `pub struct Result` made
//! the generated `Result<Self, ParamsError>` refer to the arm and failed to compile.

/// Mass (kg), centre of mass (m), inertia about it (kg·m²) and gravity (m/s²) of every arm.
const M: f64 = 2.0;
const R: f64 = 0.25;
const I: f64 = 0.03;
const G: f64 = 9.81;

mod planar {
    armdyn::arm_dynamics! {
        pub struct Result {
            gravity: 9.81,
            links: [{ mass: 2.0, length: 0.6, com: 0.25, inertia: 0.03 }],
        }
    }
}

mod planar_default {
    armdyn::arm_dynamics! {
        pub struct Default {
            gravity: 9.81,
            links: [{ mass: 2.0, length: 0.6, com: 0.25, inertia: 0.03 }],
        }
    }
}

mod planar_constants {
    armdyn::arm_dynamics! {
        #[armdyn(constants)]
        pub struct Option {
            gravity: 9.81,
            links: [{ mass: 2.0, length: 0.6, com: 0.25, inertia: 0.03 }],
        }
    }
}

mod spatial {
    // A pitch joint about y under gravity along −z, the link's centre of mass on x.
    armdyn::arm_dynamics! {
        pub struct Some {
            gravity: [0.0, 0.0, -9.81],
            joints: [
                { name: pitch, type: revolute, axis: [0, 1, 0],
                  link: { mass: 2.0, com: [0.25, 0, 0],
                          inertia: { ixx: 0.01, iyy: 0.03, izz: 0.03 } } },
            ],
        }
    }
}

mod spatial_constants {
    armdyn::arm_dynamics! {
        #[armdyn(constants)]
        pub struct Copy {
            gravity: [0.0, 0.0, -9.81],
            joints: [
                { name: pitch, type: revolute, axis: [0, 1, 0],
                  link: { mass: 2.0, com: [0.25, 0, 0],
                          inertia: { ixx: 0.01, iyy: 0.03, izz: 0.03 } } },
            ],
        }
    }
}

// Arms named like the names the generated items themselves use unqualified — the scalar
// parameter `T` and the primitive `f64` — and like other one-letter generic names (`S`, `N`):
// `armdyn-codegen` renames what such an arm would shadow, so they compile as any other.
mod scalar_named {
    armdyn::arm_dynamics! {
        pub struct T {
            gravity: 9.81,
            links: [{ mass: 2.0, length: 0.6, com: 0.25, inertia: 0.03 }],
        }
    }
}

mod spatial_scalar_named {
    armdyn::arm_dynamics! {
        #[armdyn(constants)]
        pub struct T {
            gravity: [0.0, 0.0, -9.81],
            joints: [
                { name: pitch, type: revolute, axis: [0, 1, 0],
                  link: { mass: 2.0, com: [0.25, 0, 0],
                          inertia: { ixx: 0.01, iyy: 0.03, izz: 0.03 } } },
            ],
        }
    }
}

mod one_letter {
    armdyn::arm_dynamics! {
        pub struct S {
            gravity: 9.81,
            links: [{ mass: 2.0, length: 0.6, com: 0.25, inertia: 0.03 }],
        }
    }
    armdyn::arm_dynamics! {
        pub struct N {
            gravity: [0.0, 0.0, -9.81],
            joints: [
                { name: pitch, type: revolute, axis: [0, 1, 0],
                  link: { mass: 2.0, com: [0.25, 0, 0],
                          inertia: { ixx: 0.01, iyy: 0.03, izz: 0.03 } } },
            ],
        }
    }
}

#[allow(non_camel_case_types)]
mod primitive_named {
    armdyn::arm_dynamics! {
        pub struct f64 {
            gravity: 9.81,
            links: [{ mass: 2.0, length: 0.6, com: 0.25, inertia: 0.03 }],
        }
    }
}

use armdyn::prelude::*;

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
        "{what}: {a} vs {b}"
    );
}

/// A planar pendulum hanging at q = 0: `M = I + m r²`, `G = m g r sin q`.
fn planar_pendulum<A: ArmDynamics<f64, 1>>(arm: &A, what: &str) {
    for q in [0.0, 0.4, -1.9] {
        let q = SVector::<f64, 1>::new(q);
        close(arm.mass_matrix(&q)[(0, 0)], I + M * R * R, what);
        close(arm.gravity(&q)[0], M * G * R * q[0].sin(), what);
    }
}

/// The pitch joint: the centre of mass at `(r cos q, 0, −r sin q)`, so `U = −m g r sin q`,
/// `G = ∂U/∂q = −m g r cos q`, and `M = I_yy + m r²`.
fn spatial_pendulum<A: ArmDynamics<f64, 1>>(arm: &A, what: &str) {
    for q in [0.0, 0.4, -1.9] {
        let q = SVector::<f64, 1>::new(q);
        close(arm.mass_matrix(&q)[(0, 0)], I + M * R * R, what);
        close(arm.gravity(&q)[0], -M * G * R * q[0].cos(), what);
    }
}

#[test]
fn arms_named_like_prelude_items_compile_and_answer_the_closed_form() {
    planar_pendulum(
        &<planar::Result as ::core::default::Default>::default(),
        "Result",
    );
    planar_pendulum(
        &<planar_default::Default as ::core::default::Default>::default(),
        "Default",
    );
    planar_pendulum(&planar_constants::Option::new(), "Option");
    spatial_pendulum(
        &<spatial::Some as ::core::default::Default>::default(),
        "Some",
    );
    spatial_pendulum(&spatial_constants::Copy::new(), "Copy");
    planar_pendulum(
        &<scalar_named::T as ::core::default::Default>::default(),
        "T",
    );
    spatial_pendulum(&spatial_scalar_named::T::new(), "T (spatial)");
    planar_pendulum(&<one_letter::S as ::core::default::Default>::default(), "S");
    spatial_pendulum(&<one_letter::N as ::core::default::Default>::default(), "N");
    planar_pendulum(
        &<primitive_named::f64 as ::core::default::Default>::default(),
        "f64",
    );
    // The arm `T`'s parameters are generic over the renamed scalar.
    let t = scalar_named::TParams::<f32>::model();
    assert_eq!(
        t.to_array().len(),
        scalar_named::TParams::<f64>::NAMES.len()
    );
    // The parameter struct's constructor from typed values returns the prelude's `Result`.
    let model = planar::ResultParams::<f64>::model();
    let pairs: Vec<_> = planar::ResultParams::<f64>::PARAMETERS
        .iter()
        .copied()
        .zip(model.to_array())
        .collect();
    let params = planar::ResultParams::<f64>::from_values(&pairs).expect("every parameter once");
    assert_eq!(params, model);
}
