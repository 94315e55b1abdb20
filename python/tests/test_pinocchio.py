"""The UR5 URDF against Pinocchio: RNEA, CRBA, ABA and generalized gravity (to 1e-7: on
random states the two differ by up to about 2e-9 relative), the tip frame's placement and
Jacobian, and the RNEA derivatives."""

import numpy as np
import pytest

import armdyn

from conftest import DATA, peer

PATH = str(DATA / "ur5.urdf")


@pytest.fixture(scope="module")
def ur5():
    pin = peer("pinocchio")
    model = pin.buildModelFromUrdf(PATH)
    return pin, armdyn.load(PATH, tip="tool0"), model, model.createData()


def test_ur5_urdf_matches_pinocchio(ur5, rng):
    pin, arm, model, data = ur5
    assert (arm.kind, arm.dof, model.nv) == ("spatial", 6, 6)
    q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 20, 6))
    tau = arm.inverse_dynamics(q, qd, qdd)
    mass = arm.mass_matrix(q)
    grav = arm.gravity(q)
    acc = arm.forward_dynamics(q, qd, tau)
    for k in range(20):
        np.testing.assert_allclose(
            tau[k], pin.rnea(model, data, q[k], qd[k], qdd[k]), rtol=1e-7, atol=1e-7
        )
        m = pin.crba(model, data, q[k])
        m = np.triu(m) + np.triu(m, 1).T
        np.testing.assert_allclose(mass[k], m, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(
            grav[k], pin.computeGeneralizedGravity(model, data, q[k]), rtol=1e-7, atol=1e-7
        )
        np.testing.assert_allclose(
            acc[k], pin.aba(model, data, q[k], qd[k], tau[k]), rtol=1e-7, atol=1e-7
        )


def test_tip_pose_and_jacobian_match_pinocchios_frame(ur5, rng):
    pin, arm, model, data = ur5
    frame = model.getFrameId("tool0")
    q = rng.uniform(-np.pi, np.pi, (10, 6))
    poses = arm.tip_pose(q)
    jacobians = arm.tip_jacobian(q)
    assert poses.shape == (10, 4, 4) and jacobians.shape == (10, 6, 6)
    for k in range(10):
        pin.forwardKinematics(model, data, q[k])
        pin.updateFramePlacements(model, data)
        placement = data.oMf[frame]
        np.testing.assert_allclose(poses[k][:3, :3], placement.rotation, atol=1e-9)
        np.testing.assert_allclose(poses[k][:3, 3], placement.translation, atol=1e-9)
        np.testing.assert_array_equal(poses[k][3], [0.0, 0.0, 0.0, 1.0])
        j = pin.computeFrameJacobian(
            model, data, q[k], frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        np.testing.assert_allclose(jacobians[k], j, atol=1e-9)
        # The hand is the tip's origin and its Jacobian the linear rows.
        np.testing.assert_allclose(arm.hand_position(q[k]), placement.translation, atol=1e-9)
        np.testing.assert_allclose(arm.jacobian(q[k]), j[:3], atol=1e-9)


def test_inverse_dynamics_derivatives_match_pinocchios_rnea_derivatives(ur5, rng):
    pin, arm, model, data = ur5
    q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 10, 6))
    dq, dqd, mass = arm.inverse_dynamics_derivatives(q, qd, qdd)
    assert dq.shape == dqd.shape == mass.shape == (10, 6, 6)
    np.testing.assert_array_equal(mass, arm.mass_matrix(q))
    for k in range(10):
        pdq, pdqd, pm = pin.computeRNEADerivatives(model, data, q[k], qd[k], qdd[k])
        np.testing.assert_allclose(dq[k], pdq, rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose(dqd[k], pdqd, rtol=1e-7, atol=1e-7)
        one = arm.inverse_dynamics_derivatives(q[k], qd[k], qdd[k])
        np.testing.assert_array_equal(one[0], dq[k])
        np.testing.assert_array_equal(one[1], dqd[k])
