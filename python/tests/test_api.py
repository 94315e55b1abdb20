"""Shapes, batches, conversions, errors and the GIL."""

import os
import pathlib
import threading
import time

import numpy as np
import pytest

import armdyn

from conftest import DATA

ONE_STATE = {
    # method: (arguments, shape of the result per state as a function of (n, dim))
    "inverse_dynamics": (3, lambda n, d: (n,)),
    "mass_matrix": (1, lambda n, d: (n, n)),
    "coriolis": (2, lambda n, d: (n,)),
    "coriolis_matrix": (2, lambda n, d: (n, n)),
    "gravity": (1, lambda n, d: (n,)),
    "damping": (1, lambda n, d: (n,)),
    "forward_dynamics": (3, lambda n, d: (n,)),
    "hand_position": (1, lambda n, d: (d,)),
    "jacobian": (1, lambda n, d: (d, n)),
    "tip_pose": (1, lambda n, d: (4, 4)),
    "tip_jacobian": (1, lambda n, d: (6, n)),
    "kinetic_energy": (2, lambda n, d: ()),
    "potential_energy": (1, lambda n, d: ()),
    "total_energy": (2, lambda n, d: ()),
}


@pytest.mark.parametrize("name", ["one_link", "two_link", "three_link", "ur5", "scara"])
@pytest.mark.parametrize("method", sorted(ONE_STATE))
def test_shapes_and_batch_equals_loop(name, method, rng):
    arm = armdyn.load(name)
    n, d = arm.dof, arm.dim
    count, shape = ONE_STATE[method]
    batch = [rng.uniform(-1, 1, (7, n)) for _ in range(count)]
    f = getattr(arm, method)
    out = f(*batch)
    assert isinstance(out, np.ndarray) and out.dtype == np.float64
    assert out.shape == (7,) + shape(n, d)
    for k in range(7):
        one = f(*[b[k] for b in batch])
        if shape(n, d) == ():
            assert isinstance(one, float)
        else:
            assert one.shape == shape(n, d)
        np.testing.assert_array_equal(out[k], one)


def test_an_empty_batch_has_an_empty_result():
    arm = armdyn.load("two_link")
    assert arm.mass_matrix(np.zeros((0, 2))).shape == (0, 2, 2)
    assert arm.total_energy(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)


def test_lists_ints_float32_and_strided_views_are_converted(rng):
    arm = armdyn.load("two_link")
    q = rng.uniform(-1, 1, (5, 2))
    want = arm.mass_matrix(q)
    np.testing.assert_array_equal(arm.mass_matrix(q.tolist()), want)
    wide = np.zeros((5, 4))
    wide[:, ::2] = q
    assert not wide[:, ::2].flags.c_contiguous
    np.testing.assert_array_equal(arm.mass_matrix(wide[:, ::2]), want)
    np.testing.assert_array_equal(arm.mass_matrix(np.asfortranarray(q)), want)
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(arm.mass_matrix(q32), arm.mass_matrix(q32.astype(np.float64)))
    np.testing.assert_array_equal(arm.gravity(np.array([0, 0])), [0.0, 0.0])


def test_wrong_shapes_name_the_argument_and_the_expected_shape():
    arm = armdyn.load("two_link")
    with pytest.raises(ValueError, match=r"^q: shape \(3,\); expected \(2,\) for one state or \(N, 2\)"):
        arm.mass_matrix([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"^q: shape \(4, 3\); expected"):
        arm.gravity(np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"^q: shape \(2, 2, 2\)"):
        arm.gravity(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match=r"^q: shape \(\); expected"):
        arm.gravity(1.0)
    with pytest.raises(ValueError, match=r"^qd: shape \(3, 2\); expected \(4, 2\), the shape of q"):
        arm.coriolis(np.zeros((4, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"^qdd: shape \(2,\); expected \(4, 2\), the shape of q"):
        arm.inverse_dynamics(np.zeros((4, 2)), np.zeros((4, 2)), np.zeros(2))


def test_other_dtypes_and_non_finite_values_are_refused():
    arm = armdyn.load("two_link")
    with pytest.raises(ValueError, match=r"^q: an array of dtype complex128 cannot be used"):
        arm.gravity(np.zeros(2, dtype=complex))
    with pytest.raises(ValueError, match=r"^q: an array of dtype bool cannot be used"):
        arm.gravity(np.zeros(2, dtype=bool))
    with pytest.raises(ValueError, match=r"^q: cannot be read as an array of float64"):
        arm.gravity(["a", "b"])
    with pytest.raises(ValueError, match=r"^qd\[1\] is NaN; expected finite values"):
        arm.coriolis([0.0, 0.0], [0.0, np.nan])
    with pytest.raises(ValueError, match=r"^tau\[2, 0\] is inf; expected finite values"):
        q = np.zeros((3, 2))
        tau = q.copy()
        tau[2, 0] = np.inf
        arm.forward_dynamics(q, q, tau)


def test_overflowing_accelerations_are_a_dynamics_error_naming_the_state():
    arm = armdyn.load("two_link")
    huge = [1e308, -1e308]
    with pytest.raises(armdyn.DynamicsError, match="accelerations are not finite"):
        arm.forward_dynamics([0.3, 0.1], [0.0, 0.0], huge)
    with pytest.raises(armdyn.DynamicsError, match=r"^state 1: "):
        arm.forward_dynamics(np.zeros((3, 2)), np.zeros((3, 2)), [[0.0, 0.0], huge, huge])
    with pytest.raises(armdyn.SimulationError, match=r"stopped at t = 0\.5.*not finite") as e:
        arm.simulate([0.3, 0.1], 1.0, torque=lambda t, q, qd: np.array(huge) * (t > 0.5))
    assert e.value.partial["q"].shape == (50, 2)


def test_a_mass_on_the_axis_of_its_only_joint_is_refused_at_load():
    # M = 0 at every posture: the compiled forward dynamics would divide by zero.
    with pytest.raises(ValueError, match="model.toml: "):
        armdyn.load_str("[[links]]\nmass = 1.0\nlength = 1.0\ncom = 0.0\ninertia = 0.0\n")


def test_model_errors_are_located():
    source = '[[links]]\nmass = 1.0\nlength = 1.0\ncom = 2.0\ninertia = 0.1\n'
    with pytest.raises(armdyn.ModelError) as e:
        armdyn.load_str(source, "arm.toml")
    assert isinstance(e.value, ValueError)
    assert (e.value.file, e.value.line, e.value.column) == ("arm.toml", 4, 7)
    assert str(e.value).startswith("arm.toml:4:7: ")
    assert e.value.problems[0][:2] == (4, 7)


def test_a_bad_model_file_and_a_bad_urdf_are_located(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[[links]]\nmass = 1.0\nlength = -1.0\ncom = 0.5\ninertia = 0.1\n")
    with pytest.raises(armdyn.ModelError) as e:
        armdyn.load(path)
    assert (e.value.file, e.value.line) == (str(path), 3)
    urdf = tmp_path / "bad.urdf"
    urdf.write_text('<robot name="r">\n  <link name="a"/>\n  <joint name="j" type="revolute">\n')
    with pytest.raises(armdyn.ModelError) as e:
        armdyn.load(urdf)
    assert e.value.file == str(urdf) and e.value.line is not None


def test_a_branching_urdf_asks_for_the_tip_and_takes_it():
    path = DATA / "ur5.urdf"
    with pytest.raises(armdyn.ModelError, match=r"tip=LINK"):
        armdyn.load(path)
    assert armdyn.load(path, tip="tool0").dof == 6
    with pytest.raises(armdyn.ModelError, match="nowhere"):
        armdyn.load(path, tip="nowhere")


def test_loading_refuses_unknown_names_and_misplaced_options():
    with pytest.raises(ValueError, match=r"^`no_such_arm` is neither a model file nor a shipped model; shipped models: one_link, two_link"):
        armdyn.load("no_such_arm")
    with pytest.raises(ValueError, match="root and tip select a chain of a URDF file"):
        armdyn.load("two_link", tip="tool0")
    with pytest.raises(ValueError, match="name_or_path: expected a str"):
        armdyn.load(3)
    with pytest.raises(ValueError, match="planar chains of 1 to 10 links are supported"):
        armdyn.load_str("[[links]]\nmass = 1\nlength = 1\nshape = \"rod\"\n" * 11)


def test_every_shipped_model_loads():
    names = armdyn.shipped_models()
    assert {"two_link", "double_pendulum", "ur5", "puma560"} <= set(names)
    for name in names:
        arm = armdyn.load(name)
        assert arm.dof == len(arm.joint_names) >= 1
        assert repr(arm).startswith(f"<armdyn.Arm '{arm.name}': {arm.kind}")


def test_simulate_refuses_bad_options_with_value_errors():
    arm = armdyn.load("two_link")
    with pytest.raises(ValueError, match=r"^method: `euler`; expected one of"):
        arm.simulate([0.1, 0.2], 1.0, method="euler")
    with pytest.raises(ValueError, match="invalid simulation options"):
        arm.simulate([0.1, 0.2], -1.0)
    with pytest.raises(ValueError, match="invalid simulation options"):
        arm.simulate([0.1, 0.2], 1.0, rtol=-1.0)
    with pytest.raises(ValueError, match=r"^q0: shape \(3, 2\); expected \(2,\)"):
        arm.simulate(np.zeros((3, 2)), 1.0)
    with pytest.raises(ValueError, match=r"^qd0: shape \(3,\)"):
        arm.simulate([0.1, 0.2], 1.0, qd0=[0.0, 0.0, 0.0])


def test_the_gil_is_released_during_a_batch():
    arm = armdyn.load("ur5")
    q = np.random.default_rng(1).uniform(-1, 1, (20_000, 6))
    start = time.perf_counter()
    arm.mass_matrix(q)
    per_state = (time.perf_counter() - start) / len(q)
    # A batch of about a third of a second (at most a million states).
    q = np.tile(q, (min(50, max(1, int(0.3 / per_state / len(q)))), 1))
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    time.sleep(0.02)
    begin = time.perf_counter()
    arm.mass_matrix(q)
    end = time.perf_counter()
    stop.set()
    counter.join()
    during = [t for t in ticks if begin < t < end]
    # With the GIL held the counting thread could not run between begin and end.
    assert end - begin > 0.05
    assert len(during) > 0.2 * (end - begin) / 0.002 > 5, (len(during), end - begin)


def test_the_package_is_typed():
    root = pathlib.Path(armdyn.__file__).parent
    assert (root / "py.typed").exists()
    assert (root / "_armdyn.pyi").exists() or os.environ.get("CI") != "true"


def test_a_large_batch_on_every_core_equals_the_loop_and_names_the_first_bad_state(rng):
    arm = armdyn.load("ur5")
    q, qd, qdd = rng.uniform(-1, 1, (3, 9000, 6))
    tau = arm.inverse_dynamics(q, qd, qdd)
    for k in [0, 4095, 4096, 8999]:
        np.testing.assert_array_equal(tau[k], arm.inverse_dynamics(q[k], qd[k], qdd[k]))
    huge = np.ones((9000, 1))
    huge[5000] = 1e308
    with pytest.raises(armdyn.DynamicsError, match=r"^state 5000: "):
        armdyn.load("one_link").forward_dynamics(np.zeros((9000, 1)), np.zeros((9000, 1)), huge)
    good = armdyn.load_str("[[links]]\nmass = 1.0\nlength = 1.0\ncom = 0.5\ninertia = 0.0\n")
    np.testing.assert_allclose(
        good.forward_dynamics(np.zeros((9000, 1)), np.zeros((9000, 1)), np.ones((9000, 1))),
        np.full((9000, 1), 4.0),
    )


def test_equations_are_exported_and_typed():
    assert armdyn.Equations.__module__ == "armdyn._equations"
    eqs = armdyn.load("one_link").equations()
    assert isinstance(eqs, armdyn.Equations) and eqs.M.shape == (1, 1)
    assert repr(eqs).startswith("<armdyn.Equations: 1 coordinates")
