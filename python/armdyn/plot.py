"""Matplotlib figures of armdyn motions, for notebooks (Matplotlib is optional: it is imported
when a function here is called, never with the package).

Every function takes the dict of arrays that `Arm.simulate`, `Arm.plan`, `Arm.track` and
`Arm.optimize` return (a "run"), draws on `ax` when given (else on a new figure) and returns
the Figure; the data of every line is the run's arrays, unchanged.

>>> import armdyn, armdyn.plot
>>> arm = armdyn.load("two_link")
>>> run = arm.simulate([3.14159, 0.01745], 10.0)
>>> armdyn.plot.time_series(run, ["q", "total"])     # one panel per key against t
>>> armdyn.plot.hand_path(run)                       # the hand's path, equal axes
>>> armdyn.plot.still(arm, run["q"][-1])             # the arm drawn at one posture
>>> armdyn.plot.animate(arm, run)                    # a FuncAnimation of the motion
"""

import numpy as np

#: Axis labels of the run's keys.
LABELS = {
    "q": "q [rad]",
    "qd": "q̇ [rad/s]",
    "qdd": "q̈ [rad/s²]",
    "tau": "τ [N·m]",
    "kinetic": "kinetic energy [J]",
    "potential": "potential energy [J]",
    "total": "total energy [J]",
    "hand": "hand position [m]",
    "hand_speed": "hand speed [m/s]",
    "q_d": "planned q [rad]",
    "qd_d": "planned q̇ [rad/s]",
}

AXES = "xyz"


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "armdyn.plot needs Matplotlib: python3 -m pip install matplotlib"
        ) from e
    return plt


def _column(run, key):
    if key not in run:
        raise ValueError(
            f"run has no `{key}`; its keys: {', '.join(k for k in run if k != 'report')}"
        )
    values = np.asarray(run[key], dtype=float)
    if values.shape[:1] != np.shape(run["t"]):
        raise ValueError(
            f"run[{key!r}]: shape {values.shape}; expected one row per time ({len(run['t'])})"
        )
    return values


def _labels(key, width):
    if key == "hand":
        return [AXES[j] for j in range(width)]
    base = {"q": "q", "qd": "q̇", "qdd": "q̈", "tau": "τ", "q_d": "q_d", "qd_d": "q̇_d"}
    name = base.get(key, key)
    return [f"{name}{j + 1}" for j in range(width)]


def time_series(run, keys=("q", "tau"), axes=None):
    """One panel per key of `run` (e.g. "q", "qd", "tau", "total", "hand_speed") against the
    time `t`, one line per column (labelled q1, q2, … or x, y, z), in a column of panels
    sharing the time axis; `axes` (one Axes per key) draws on existing axes."""
    if isinstance(keys, str):
        keys = [keys]
    keys = list(keys)
    if not keys:
        raise ValueError("keys: give at least one key of the run")
    t = np.asarray(run["t"], dtype=float)
    columns = [_column(run, k) for k in keys]
    if axes is None:
        plt = _pyplot()
        fig, axes = plt.subplots(len(keys), 1, sharex=True, squeeze=False,
                                 figsize=(7, 2.2 * len(keys) + 0.6))
        axes = list(axes[:, 0])
    else:
        axes = list(np.atleast_1d(axes))
        if len(axes) != len(keys):
            raise ValueError(f"axes: {len(axes)} Axes for {len(keys)} keys")
        fig = axes[0].figure
    for ax, key, values in zip(axes, keys, columns):
        if values.ndim == 1:
            ax.plot(t, values, label=key)
        else:
            for j, label in enumerate(_labels(key, values.shape[1])):
                ax.plot(t, values[:, j], label=label)
        ax.set_ylabel(LABELS.get(key, key))
        ax.grid(True, alpha=0.3)
        if values.ndim == 2 and values.shape[1] > 1:
            ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("t [s]")
    return fig


def hand_path(run, ax=None, plane="xy", label=None):
    """The hand's path: column `plane[0]` of `run["hand"]` against column `plane[1]` (for
    spatial arms pick the projection: "xy", "xz", "yz"), start and end marked, equal axes."""
    if len(plane) != 2 or any(c not in AXES for c in plane):
        raise ValueError(f"plane: `{plane}`; expected two of x, y, z such as \"xy\"")
    hand = _column(run, "hand")
    i, j = (AXES.index(c) for c in plane)
    if max(i, j) >= hand.shape[1]:
        raise ValueError(
            f"plane: `{plane}`; the hand has {hand.shape[1]} coordinates ({AXES[:hand.shape[1]]})"
        )
    if ax is None:
        fig, ax = _pyplot().subplots(figsize=(5, 5))
    else:
        fig = ax.figure
    ax.plot(hand[:, i], hand[:, j], label=label or "hand path")
    ax.plot(hand[:1, i], hand[:1, j], "o", color="tab:green", label="start")
    ax.plot(hand[-1:, i], hand[-1:, j], "s", color="tab:red", label="end")
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    return fig


def arm_points(arm, q, plane="xy"):
    """The polyline of the arm at posture q: the base (the origin) and the distal end of every
    link (the last is the hand), projected on `plane`: an array (n + 1, 2), m."""
    points = np.asarray(arm.joint_positions(q))
    if points.ndim != 2:
        raise ValueError(f"q: shape {np.shape(q)}; expected ({arm.dof},), one posture")
    i, j = (AXES.index(c) for c in plane)
    if max(i, j) >= arm.dim:
        raise ValueError(f"plane: `{plane}`; the arm's hand has {arm.dim} coordinates")
    return np.vstack([np.zeros(2), points[:, [i, j]]])


def still(arm, q, ax=None, plane="xy", color="tab:blue"):
    """The arm drawn at posture q (n,): its links as a line through the base and the links'
    distal ends, the joints as dots, the hand as a square."""
    points = arm_points(arm, q, plane)
    if ax is None:
        fig, ax = _pyplot().subplots(figsize=(5, 5))
    else:
        fig = ax.figure
    ax.plot(points[:, 0], points[:, 1], "-o", color=color, lw=3, label=arm.name)
    ax.plot(points[-1:, 0], points[-1:, 1], "s", color="k", label="hand")
    reach = np.abs(points).max() * 1.1 or 1.0
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    ax.grid(True, alpha=0.3)
    return fig


def animate(arm, run, ax=None, plane="xy", every=1, interval=None):
    """A `matplotlib.animation.FuncAnimation` of the arm through the rows of `run` (every
    `every`-th row; `interval` ms between frames, default the run's time step), with the
    hand's trace. In a notebook display it with `IPython.display.HTML(anim.to_jshtml())`."""
    plt = _pyplot()
    from matplotlib import animation

    if every < 1:
        raise ValueError(f"every: {every}; expected a positive integer")
    q = _column(run, "q")[::every]
    t = np.asarray(run["t"], dtype=float)[::every]
    frames = [arm_points(arm, x, plane) for x in q]
    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 5))
    else:
        fig = ax.figure
    reach = max(np.abs(f).max() for f in frames) * 1.1 or 1.0
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    (links,) = ax.plot([], [], "-o", lw=3, color="tab:blue")
    (trace,) = ax.plot([], [], "-", lw=1, color="tab:orange")
    title = ax.set_title("")

    def draw(k):
        links.set_data(frames[k][:, 0], frames[k][:, 1])
        hand = np.array([f[-1] for f in frames[: k + 1]])
        trace.set_data(hand[:, 0], hand[:, 1])
        title.set_text(f"t = {t[k]:.2f} s")
        return links, trace, title

    if interval is None:
        interval = 1000 * (t[1] - t[0]) if len(t) > 1 else 100
    return animation.FuncAnimation(fig, draw, frames=len(frames), interval=interval, blit=False)
