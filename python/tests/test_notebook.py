"""The example notebook (python/examples/lecture.ipynb) runs: its code cells are executed in
order in one namespace, as a kernel would, with Matplotlib headless, and what they print is
checked against closed forms (the two-link mass matrix, the minimum-jerk peak speed
1.875 D/T, the elbow's interaction torque), conservation of energy and Pinocchio (the URDF
arm)."""

import ast
import contextlib
import io
import json
import os
import pathlib
import re

import numpy as np
import pytest

from conftest import DATA, REPO, peer

NOTEBOOK = REPO / "python" / "examples" / "lecture.ipynb"

# models/two_link.toml
M1, L1, C1, I1 = 2.1, 0.3384, 0.1692, 0.025
M2, L2, C2, I2 = 1.65, 0.4554, 0.2277, 0.075
G = 9.81


def two_link_mass(q2):
    m11 = I1 + I2 + M1 * C1**2 + M2 * (L1**2 + C2**2 + 2 * L1 * C2 * np.cos(q2))
    m12 = I2 + M2 * (C2**2 + L1 * C2 * np.cos(q2))
    return np.array([[m11, m12], [m12, I2 + M2 * C2**2]])


@pytest.fixture(scope="module")
def executed():
    peer("sympy")
    mpl = peer("matplotlib")
    mpl.use("Agg")
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    assert notebook["nbformat"] == 4
    cells = [c for c in notebook["cells"] if c["cell_type"] == "code"]
    # Kept without outputs, so that the diff of a change shows the code only.
    assert all(not c["outputs"] and c["execution_count"] is None for c in cells)
    namespace = {"__name__": "__main__"}
    printed = []
    cwd = os.getcwd()
    os.chdir(NOTEBOOK.parent)
    try:
        for k, cell in enumerate(cells):
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                exec(compile("".join(cell["source"]), f"{NOTEBOOK.name}[{k}]", "exec"),
                     namespace)
            printed.append(out.getvalue())
    finally:
        os.chdir(cwd)
        import matplotlib.pyplot as plt

        plt.close("all")
    return namespace, "".join(printed)


def value(text, label):
    """The Python literal printed after `label`."""
    m = re.search(re.escape(label) + r"\s*(.+)", text)
    assert m, f"the notebook printed no `{label}`:\n{text}"
    return m.group(1)


def number(text, pattern):
    m = re.search(pattern, text)
    assert m, f"the notebook printed nothing like `{pattern}`:\n{text}"
    return [float(g) for g in m.groups()]


def test_the_equations_are_the_two_link_closed_form(executed):
    ns, text = executed
    assert "<armdyn.Arm 'two_link_arm': planar, 2 joints>" in text
    for q2, label in [(0.0, "M at q = (0, 0):"), (np.pi / 2, "M at q = (0, pi/2):")]:
        m = np.array(ast.literal_eval(value(text, label)))
        np.testing.assert_allclose(m, two_link_mass(q2), rtol=1e-12)
    # The printed SymPy matrix is the closed form at any posture.
    sp = peer("sympy")
    for q in [(0.3, -1.2), (2.0, 0.7)]:
        at = dict(zip(ns["eqs"].q, q))
        np.testing.assert_allclose(
            np.array(ns["M"].subs(at).evalf(), dtype=float), two_link_mass(q[-1]), rtol=1e-10
        )
    assert isinstance(ns["M"], sp.MatrixBase)


def test_the_simulation_conserves_energy_and_is_plotted(executed):
    ns, text = executed
    assert "rows: 1001, t_end = 10.00 s" in text
    (drift,) = number(text, r"energy drift: (\S+) J")
    assert 0 <= drift < 1e-6
    run = ns["run"]
    np.testing.assert_array_equal(ns["fig_motion"].axes[0].lines[1].get_ydata(), run["q"][:, 1])
    np.testing.assert_array_equal(ns["fig_hand"].axes[0].lines[0].get_xdata(), run["hand"][:, 0])


def test_the_interaction_torque_is_the_closed_form(executed):
    ns, text = executed
    plan, k = ns["plan"], ns["k"]
    q1, q2 = plan["q"][k]
    qd1 = plan["qd"][k, 0]
    qdd1 = plan["qdd"][k, 0]
    # The elbow held (q̇₂ = q̈₂ = 0): τ₂ = M₂₁ q̈₁ + m₂ l₁ c₂ sin q₂ q̇₁² + m₂ g c₂ sin(q₁ + q₂).
    m21 = two_link_mass(q2)[1, 0]
    tau2 = m21 * qdd1 + M2 * L1 * C2 * np.sin(q2) * qd1**2 + M2 * G * C2 * np.sin(q1 + q2)
    printed, coupling = number(text, r"elbow torque there: (\S+) N·m, of which M21·qdd1 = (\S+)")
    assert printed == pytest.approx(tau2, abs=6e-5)
    assert coupling == pytest.approx(m21 * qdd1, abs=6e-5)
    # The quintic's peak acceleration: 10 D / (√3 T²) at t = T (1/2 − √3/6).
    assert qdd1 == pytest.approx(10 / np.sqrt(3) / 0.25, rel=2e-3)


def test_minimum_jerk_and_minimum_torque_change(executed):
    _, text = executed
    distance = np.hypot(0.75, 0.45)
    dev, peak, when = number(
        text, r"minimum jerk: deviation (\S+) %, peak speed (\S+) m/s at t = (\S+) s"
    )
    assert abs(dev) < 1e-6
    assert peak == pytest.approx(1.875 * distance / 0.6, abs=1e-4)
    assert when == pytest.approx(0.3)
    dev, _, _ = number(
        text, r"minimum torque change: deviation (\S+) %, peak speed (\S+) m/s at t = (\S+) s"
    )
    assert dev == pytest.approx(7.3, abs=0.2)
    jerk, optimal = number(text, r"torque-change cost: (\S+) \(minimum jerk\), (\S+) \(optimal\)")
    assert optimal < 0.5 * jerk


def test_the_urdf_arm_matches_pinocchio(executed):
    pin = peer("pinocchio")
    ns, text = executed
    model = pin.buildModelFromUrdf(str(DATA / "ur5.urdf"))
    data = model.createData()
    q = ns["q"]
    pin.framesForwardKinematics(model, data, q)
    tool = data.oMf[model.getFrameId("tool0")].translation
    np.testing.assert_allclose(ast.literal_eval(value(text, "tool0 at q:")), tool, atol=1e-9)
    np.testing.assert_allclose(
        ast.literal_eval(value(text, "gravity torques at q:")),
        pin.computeGeneralizedGravity(model, data, q),
        rtol=1e-7,
        atol=1e-7,
    )
