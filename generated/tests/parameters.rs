//! The generated `…Params` name their parameters by identity (`PARAMETERS`) and by field name
//! (`NAMES`, the derivation's symbol names): the two agree for every generated arm, and an arm
//! is filled from typed values in any order.

use armdyn_generated::chains::Chain3Params;
use armdyn_generated::spatial::{
    HumanArmParams, PandaParams, Puma560Params, ScaraParams, Spatial3Params, Spatial5Params,
    Ur5Params,
};
use armdyn_generated::{DoublePendulumParams, OneLinkArmParams, TwoLinkArmParams};
use armdyn_runtime::ParamsError;
use armdyn_runtime::params::{Component, ParamKind, Parameter};

fn agree<const K: usize>(what: &str, parameters: &[Parameter; K], names: &[&str; K]) {
    for (p, name) in parameters.iter().zip(names) {
        assert_eq!(p.to_string(), *name, "{what}");
    }
    for (k, p) in parameters.iter().enumerate() {
        assert!(!parameters[..k].contains(p), "{what}: {p} twice");
    }
}

#[test]
fn identities_and_names_agree() {
    agree(
        "one_link",
        &OneLinkArmParams::<f64>::PARAMETERS,
        &OneLinkArmParams::<f64>::NAMES,
    );
    agree(
        "two_link",
        &TwoLinkArmParams::<f64>::PARAMETERS,
        &TwoLinkArmParams::<f64>::NAMES,
    );
    agree(
        "double_pendulum",
        &DoublePendulumParams::<f64>::PARAMETERS,
        &DoublePendulumParams::<f64>::NAMES,
    );
    agree(
        "chain3",
        &Chain3Params::<f64>::PARAMETERS,
        &Chain3Params::<f64>::NAMES,
    );
    agree(
        "ur5",
        &Ur5Params::<f64>::PARAMETERS,
        &Ur5Params::<f64>::NAMES,
    );
    agree(
        "panda",
        &PandaParams::<f64>::PARAMETERS,
        &PandaParams::<f64>::NAMES,
    );
    agree(
        "puma560",
        &Puma560Params::<f64>::PARAMETERS,
        &Puma560Params::<f64>::NAMES,
    );
    agree(
        "scara",
        &ScaraParams::<f64>::PARAMETERS,
        &ScaraParams::<f64>::NAMES,
    );
    agree(
        "human_arm",
        &HumanArmParams::<f64>::PARAMETERS,
        &HumanArmParams::<f64>::NAMES,
    );
    agree(
        "spatial3",
        &Spatial3Params::<f64>::PARAMETERS,
        &Spatial3Params::<f64>::NAMES,
    );
    agree(
        "spatial5",
        &Spatial5Params::<f64>::PARAMETERS,
        &Spatial5Params::<f64>::NAMES,
    );
}

#[test]
fn an_arm_is_filled_from_typed_values_in_any_order() {
    let model = Ur5Params::<f64>::model();
    let mut pairs: Vec<(Parameter, f64)> = Ur5Params::<f64>::PARAMETERS
        .into_iter()
        .zip(model.to_array())
        .collect();
    pairs.reverse();
    assert_eq!(Ur5Params::<f64>::from_values(&pairs), Ok(model));
    // The UR5's first link: its mass and the z component of its centre of mass.
    let m1 = Parameter::mass(0);
    let c1z = Parameter::com_component(0, Component::Z);
    assert_eq!(c1z.kind, ParamKind::Com);
    let at = |p: Parameter| {
        Ur5Params::<f64>::PARAMETERS
            .iter()
            .position(|q| *q == p)
            .expect("a parameter of the UR5")
    };
    assert_eq!((model.to_array()[at(m1)], model.m1), (3.7, 3.7));
    assert_eq!(model.to_array()[at(c1z)], model.c1z);
    // A parameter the UR5 does not have (no x component of link 1's centre of mass) and a
    // missing one are named by identity.
    let c1x = Parameter::com_component(0, Component::X);
    pairs.push((c1x, 0.0));
    assert_eq!(
        Ur5Params::<f64>::from_values(&pairs),
        Err(ParamsError::Unknown { parameter: c1x })
    );
    pairs.pop();
    pairs.retain(|(p, _)| *p != m1);
    assert_eq!(
        Ur5Params::<f64>::from_values(&pairs),
        Err(ParamsError::Missing { parameter: m1 })
    );
}
