//! A chain with other values of its derived parameters: the inverse of reading a parameter's
//! value off the model, so that a value set on the compiled code (a batch row, a parameter
//! study) can be checked against the model's rules ([`SpatialModel::validate`]).

use armdyn_model::SpatialModel;

use crate::{Parameter, ParameterKind};

/// The index in `merged.joints` of each movable joint, in order: the derivation's joint
/// numbers (`Parameter::joint`) mapped to the chain's joints.
pub fn movable_positions(merged: &SpatialModel) -> Vec<usize> {
    merged
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind.is_movable())
        .map(|(k, _)| k)
        .collect()
}

/// `merged` (a chain with its fixed joints merged, as [`SpatialModel::merge_fixed`] gives it)
/// with the values `values` of its derived `parameters`, each set on the field its symbol
/// stands for: `g` scales the gravity vector (its direction kept; a chain without gravity
/// keeps none), masses, centres of mass and inertias (about the centre of mass) the moved
/// link's, dampings and origin translations the joint's, a joint-less translation the tip's.
/// Deriving the result gives parameters whose model values are `values`.
pub fn model_with_values(
    merged: &SpatialModel,
    parameters: &[Parameter],
    values: &[f64],
) -> SpatialModel {
    let mut varied = merged.clone();
    let positions = movable_positions(merged);
    let axis = |c: &str| match c {
        "y" => 1,
        "z" => 2,
        _ => 0,
    };
    for (p, &v) in parameters.iter().zip(values) {
        let joint = p.joint.and_then(|j| positions.get(j).copied());
        match (p.kind, joint) {
            (ParameterKind::Gravity, _) => {
                let norm = varied.gravity.iter().map(|g| g * g).sum::<f64>().sqrt();
                if norm > 0.0 {
                    varied.gravity = varied.gravity.map(|g| g / norm * v);
                }
            }
            (ParameterKind::Length, None) => varied.tip.xyz[axis(p.component)] = v,
            (_, None) => {}
            (ParameterKind::Mass, Some(j)) => varied.joints[j].link.mass = v,
            (ParameterKind::Com, Some(j)) => varied.joints[j].link.com[axis(p.component)] = v,
            (ParameterKind::Inertia, Some(j)) => {
                let i = &mut varied.joints[j].link.inertia;
                match p.component {
                    "xx" => i.ixx = v,
                    "yy" => i.iyy = v,
                    "zz" => i.izz = v,
                    "xy" => i.ixy = v,
                    "xz" => i.ixz = v,
                    _ => i.iyz = v,
                }
            }
            (ParameterKind::Damping, Some(j)) => varied.joints[j].damping = v,
            (ParameterKind::Length, Some(j)) => {
                varied.joints[j].origin.xyz[axis(p.component)] = v;
            }
        }
    }
    varied
}
