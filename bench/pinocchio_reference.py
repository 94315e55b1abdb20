#!/usr/bin/env python3
"""Pinocchio's M(q), G(q) and tip pose for the URDF arms the repository holds, written once
as test data (crates/model/tests/data/pinocchio_reference.json) for
crates/spatial/tests/pinocchio.rs, which compares armdyn's imported chains with it without
needing Pinocchio at test time.

Each arm is Pinocchio's URDF model (`buildModelFromUrdf`: fixed joints merged into their parent
body, as every URDF consumer does), reduced to the chain from the root to the tip with
`buildReducedModel`: every joint off that chain (finger joints, an antenna) is locked at the
neutral configuration (q = 0), or at the position given, and its subtree merged into the body
it hangs from. Gravity is
Pinocchio's default, (0, 0, -9.81) m/s^2, which is also the gravity armdyn gives a URDF.

Per arm and configuration: q (one coordinate per joint; a continuous joint's angle, which
Pinocchio stores as cos, sin), M (row-major, n x n, both triangles), G = RNEA(q, 0, 0), and the
tip frame's pose in the root frame (position, rotation row-major).

Rerun (pip package `pin`) and commit the result:
    python3 bench/pinocchio_reference.py > crates/model/tests/data/pinocchio_reference.json
"""

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

DATA = Path(__file__).resolve().parent.parent / "crates" / "model" / "tests" / "data"

# (file, tip frame, configurations: one angle or length per chain joint[, positions of joints
# off the chain other than 0]).
ARMS = [
    (
        "side_branches.urdf",
        "tcp",
        [
            [0.0, 0.0, 0.0, 0.0],
            [0.7, -0.4, 0.12, 2.5],
            [-2.1, 1.3, -0.05, -0.9],
        ],
    ),
    # The same arm with its side-branch joints locked at given positions (rad, m).
    (
        "side_branches.urdf",
        "tcp",
        [
            [0.0, 0.0, 0.0, 0.0],
            [0.7, -0.4, 0.12, 2.5],
            [-2.1, 1.3, -0.05, -0.9],
        ],
        {"antenna_joint": 0.8, "finger_left_joint": 0.03, "finger_right_joint": -0.4},
    ),
    (
        "ur5.urdf",
        "tool0",
        [
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.3, -1.1, 1.4, -0.6, 1.2, 0.4],
            [-2.0, 0.5, -0.8, 2.2, -1.7, 3.0],
        ],
    ),
    (
        "scara.urdf",
        None,
        [
            [0.0, 0.0, 0.0, 0.0],
            [0.9, -1.3, 0.05, 0.6],
            [-0.4, 2.1, -0.1, -2.8],
        ],
    ),
    (
        "panda.urdf",
        "panda_hand_tcp",
        [
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.2, -0.6, 0.4, -2.0, 0.3, 1.6, 0.7],
            [-1.5, 1.1, -2.2, -0.8, 2.5, 3.0, -2.0],
        ],
    ),
]


def chain_joints(model, tip_frame):
    """The joint ids from the root to the tip frame's joint."""
    ids = []
    j = model.frames[tip_frame].parentJoint
    while j != 0:
        ids.append(j)
        j = model.parents[j]
    return list(reversed(ids))


def configuration(model, angles):
    """Pinocchio's q for one coordinate per joint (cos, sin for a continuous joint)."""
    q = pin.neutral(model)
    for j, x in zip(range(1, model.njoints), angles):
        joint = model.joints[j]
        if joint.nq == 1:
            q[joint.idx_q] = x
        elif joint.nq == 2 and joint.nv == 1:
            q[joint.idx_q] = math.cos(x)
            q[joint.idx_q + 1] = math.sin(x)
        else:
            raise SystemExit(f"joint {model.names[j]}: nq {joint.nq} is not one coordinate")
    return q


def urdf_text(file):
    """The file's text with the products of inertia it leaves out written as 0 (URDF requires
    all six; armdyn, like most readers, takes a missing one as 0, urdfdom drops the inertial)."""

    def complete(match):
        tag = match.group(0)
        for a in ("ixy", "ixz", "iyz"):
            if not re.search(rf"\b{a}\s*=", tag):
                tag = tag.replace("<inertia", f'<inertia {a}="0"', 1)
        return tag

    return re.sub(r"<inertia\b[^>]*>", complete, (DATA / file).read_text())


def arm(file, tip, configurations, locked_at=None):
    full = pin.buildModelFromXML(urdf_text(file))
    if tip is None:
        # The URDF's only leaf: the last frame of the last joint.
        tip = full.frames[len(full.frames) - 1].name
    keep = chain_joints(full, full.getFrameId(tip))
    lock = [j for j in range(1, full.njoints) if j not in keep]
    reference = pin.neutral(full)
    for name, x in (locked_at or {}).items():
        joint = full.joints[full.getJointId(name)]
        assert joint.nq == 1, name
        reference[joint.idx_q] = x
    model = pin.buildReducedModel(full, lock, reference)
    data = model.createData()
    frame = model.getFrameId(tip)
    states = []
    for angles in configurations:
        assert len(angles) == model.njoints - 1, (file, len(angles), model.njoints - 1)
        q = configuration(model, angles)
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        pose = data.oMf[frame]
        states.append(
            {
                "q": angles,
                "M": [float(x) for x in m.reshape(-1)],
                "G": [float(x) for x in g],
                "tip_position": [float(x) for x in pose.translation],
                "tip_rotation": [float(x) for x in pose.rotation.reshape(-1)],
            }
        )
    return {
        "file": file,
        "tip": tip,
        "joints": [model.names[j] for j in range(1, model.njoints)],
        "locked": [full.names[j] for j in lock],
        "locked_at": locked_at or {},
        "moving_mass": float(sum(model.inertias[j].mass for j in range(1, model.njoints))),
        "states": states,
    }


def main():
    out = {
        "generator": "bench/pinocchio_reference.py",
        "pinocchio": pin.__version__,
        "gravity": [float(x) for x in pin.Model().gravity.linear],
        "arms": [arm(*a) for a in ARMS],
    }
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
