//! The runtime's reference `SpatialChain` of a spatial model, shared by the generated crate's
//! spatial test and its benches (`#[path]` module): fixed joints merged, each movable joint's
//! origin, axis and damping and its child link's mass, COM and inertia, the model's gravity
//! and tip frame, as the CLI builds it (`armdyn-cli`'s `arms::spatial_chain`).

use armdyn_model::{JointType, Origin, SpatialModel};
use armdyn_runtime::nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use armdyn_runtime::reference::spatial::{JointKind, SpatialChain, SpatialJoint, SpatialLink};

/// The frame `x ↦ R x + p` of an origin.
pub fn isometry(o: &Origin) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::from(Vector3::from(o.xyz)),
        Rotation3::from_matrix_unchecked(o.rotation()),
    )
}

/// The reference chain of `model` (its fixed joints merged first); panics naming the model
/// when it does not have `N` movable joints or the runtime refuses a value.
pub fn chain<const N: usize>(model: &SpatialModel) -> SpatialChain<f64, N> {
    let m = model.merge_fixed();
    assert_eq!(m.joints.len(), N, "{}: {} joints", m.name, m.joints.len());
    let joints = std::array::from_fn(|i| {
        let j = &m.joints[i];
        SpatialJoint {
            kind: match j.kind {
                JointType::Prismatic => JointKind::Prismatic,
                _ => JointKind::Revolute,
            },
            origin: isometry(&j.origin),
            axis: Vector3::from(j.axis),
            damping: j.damping,
        }
    });
    let links = std::array::from_fn(|i| {
        let l = &m.joints[i].link;
        SpatialLink {
            mass: l.mass,
            com: Vector3::from(l.com),
            inertia: l.inertia.matrix(),
        }
    });
    SpatialChain::new(joints, links, Vector3::from(m.gravity), isometry(&m.tip))
        .unwrap_or_else(|e| panic!("{}: {e}", m.name))
}
