"""armdyn.plot draws the runs' own arrays (headless, Matplotlib's Agg backend): every line's
data equals the simulated arrays, and the arm's still is the closed-form two-link geometry."""

import gc
import subprocess
import sys

import numpy as np
import pytest

import armdyn

from conftest import peer


@pytest.fixture(scope="module")
def plt():
    mpl = peer("matplotlib")
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    yield plt
    plt.close("all")


@pytest.fixture(scope="module")
def two_link():
    return armdyn.load("two_link")


@pytest.fixture(scope="module")
def run(two_link):
    return two_link.simulate([np.pi / 2, 0.3], 1.0, dt=0.01)


def test_the_package_does_not_import_matplotlib():
    code = "import sys, armdyn, armdyn.plot; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_time_series_lines_are_the_run(plt, run):
    import armdyn.plot

    fig = armdyn.plot.time_series(run, ["q", "total"])
    assert isinstance(fig, plt.Figure)
    q_ax, e_ax = fig.axes
    assert [line.get_label() for line in q_ax.lines] == ["q1", "q2"]
    for j, line in enumerate(q_ax.lines):
        np.testing.assert_array_equal(line.get_xdata(), run["t"])
        np.testing.assert_array_equal(line.get_ydata(), run["q"][:, j])
    np.testing.assert_array_equal(e_ax.lines[0].get_ydata(), run["total"])
    assert e_ax.get_ylabel() == "total energy [J]"
    # On given axes.
    fig2, ax = plt.subplots()
    assert armdyn.plot.time_series(run, "tau", axes=ax) is fig2
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), run["tau"][:, 1])


def test_hand_path_is_the_hand_column(plt, run):
    import armdyn.plot

    fig = armdyn.plot.hand_path(run)
    path, start, end = fig.axes[0].lines
    np.testing.assert_array_equal(path.get_xdata(), run["hand"][:, 0])
    np.testing.assert_array_equal(path.get_ydata(), run["hand"][:, 1])
    np.testing.assert_array_equal(end.get_xydata()[0], run["hand"][-1])
    with pytest.raises(ValueError, match="plane: `xz`"):
        armdyn.plot.hand_path(run, plane="xz")


def two_link_points(q):
    l1, l2 = 0.3384, 0.4554  # models/two_link.toml
    elbow = l1 * np.array([np.sin(q[0]), -np.cos(q[0])])
    hand = elbow + l2 * np.array([np.sin(q[0] + q[1]), -np.cos(q[0] + q[1])])
    return np.array([[0.0, 0.0], elbow, hand])


def test_still_draws_the_two_link_geometry(plt, two_link):
    import armdyn.plot

    q = np.array([0.7, 1.1])
    fig = armdyn.plot.still(two_link, q)
    links = fig.axes[0].lines[0]
    np.testing.assert_allclose(links.get_xydata(), two_link_points(q), atol=1e-14)


def test_spatial_still_projects_the_joint_positions(plt):
    import armdyn.plot

    ur5 = armdyn.load("ur5")
    q = np.array([0.1, -0.8, 1.0, 0.2, 0.4, -0.3])
    fig = armdyn.plot.still(ur5, q, plane="xz")
    xz = fig.axes[0].lines[0].get_xydata()
    np.testing.assert_allclose(xz[-1], ur5.hand_position(q)[[0, 2]], atol=1e-14)
    assert len(xz) == 7


# The animation is checked frame by frame, not rendered.
@pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")
def test_animation_frames_follow_the_run(plt, two_link, run):
    import armdyn.plot
    from matplotlib.animation import FuncAnimation

    anim = armdyn.plot.animate(two_link, run, every=10)
    assert isinstance(anim, FuncAnimation)
    links, trace, title = anim._func(5)
    np.testing.assert_allclose(links.get_xydata(), two_link_points(run["q"][50]), atol=1e-14)
    np.testing.assert_allclose(trace.get_xydata(), run["hand"][:51:10], atol=1e-14)
    assert title.get_text() == "t = 0.50 s"
    # Collected here, where its warning about never being rendered is expected.
    del anim
    gc.collect()


def test_plot_errors(plt, run):
    import armdyn.plot

    with pytest.raises(ValueError, match="run has no `hand_speed`"):
        armdyn.plot.time_series(run, ["hand_speed"])
    with pytest.raises(ValueError, match="keys"):
        armdyn.plot.time_series(run, [])
