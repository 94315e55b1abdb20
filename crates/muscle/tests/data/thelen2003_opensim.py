"""Reference forces of OpenSim 4.6's Thelen2003Muscle at many states, for
crates/muscle/tests/thelen2003.rs. Run from this directory with `python3
thelen2003_opensim.py` (needs `pip install opensim`); it rewrites
thelen2003_opensim.csv.

One muscle runs from the ground origin to a body on a slider along x, so the
musculotendon length is the slider's coordinate and its lengthening speed the
coordinate's speed. For each parameter set and state the script sets the
coordinate, its speed, the activation and the fibre length (m), realizes the
model to accelerations and records:

* elastic tendon (OpenSim's only formulation): the tendon force and the fibre
  velocity (m/s, positive lengthening), i.e. the fibre-length state's rate;
* rigid tendon: OpenSim's calcInextensibleTendonActiveFiberForce (active fibre
  force along the tendon at the rigid-tendon fibre length and velocity) and,
  with the fibre length set to the rigid one, the passive fibre force along the
  tendon.
"""

import csv
import math
import random

import opensim as osim

PARAMS = [
    # F_max (N), l_opt (m), l_slack (m), alpha_opt (rad), v_max (l_opt/s)
    (500.0, 0.10, 0.20, 0.0, 10.0),
    (800.0, 0.08, 0.25, 0.3, 10.0),
    (1200.0, 0.12, 0.15, 0.15, 6.0),
]


def model(fmax, lopt, lts, alpha, vmax):
    m = osim.Model()
    m.setGravity(osim.Vec3(0))
    body = osim.Body("b", 1.0, osim.Vec3(0), osim.Inertia(1))
    m.addBody(body)
    joint = osim.SliderJoint("j", m.getGround(), osim.Vec3(0), osim.Vec3(0),
                             body, osim.Vec3(0), osim.Vec3(0))
    m.addJoint(joint)
    mus = osim.Thelen2003Muscle("m", fmax, lopt, lts, alpha)
    mus.setMaxContractionVelocity(vmax)
    mus.addNewPathPoint("origin", m.getGround(), osim.Vec3(0))
    mus.addNewPathPoint("insertion", body, osim.Vec3(0))
    m.addForce(mus)
    state = m.initSystem()
    return m, joint.getCoordinate(), mus, state


def main():
    rng = random.Random(2003)
    rows = []
    for case, (fmax, lopt, lts, alpha, vmax) in enumerate(PARAMS):
        m, coord, mus, s = model(fmax, lopt, lts, alpha, vmax)
        h = lopt * math.sin(alpha)
        for i in range(60):
            lm_norm = rng.uniform(0.45, 1.7)
            if i < 3:
                lm_norm = [0.005, 0.3, 1.0][i]
            lm = lm_norm * lopt
            along = math.sqrt(max(lm * lm - h * h, 0.0))
            # Tendon strains from slack to past the toe region.
            lmt = along + lts * rng.uniform(0.995, 1.06)
            vmt = rng.uniform(-1.2, 1.2) * vmax * lopt
            a = rng.choice([0.0, 0.005, 1.0, rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0)])
            coord.setValue(s, lmt, False)
            coord.setSpeedValue(s, vmt)
            mus.setActivation(s, a)
            mus.setFiberLength(s, lm)
            m.realizeAcceleration(s)
            tendon = mus.getTendonForce(s)
            fiber_velocity = mus.getFiberVelocity(s)
            rigid_active = mus.calcInextensibleTendonActiveFiberForce(s, a)
            rigid_lm = math.sqrt((lmt - lts) ** 2 + h * h) if lmt > lts else float("nan")
            rigid_passive = float("nan")
            if lmt > lts:
                mus.setFiberLength(s, rigid_lm)
                m.realizeAcceleration(s)
                rigid_passive = mus.getPassiveFiberForceAlongTendon(s)
            rows.append([case, fmax, lopt, lts, alpha, vmax, lmt, vmt, a, lm_norm,
                         tendon, fiber_velocity, rigid_active, rigid_passive])
    with open("thelen2003_opensim.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "fmax", "lopt", "lts", "alpha", "vmax", "lmt", "vmt", "a",
                    "lm_norm", "tendon_force", "fiber_velocity", "rigid_active",
                    "rigid_passive"])
        for r in rows:
            w.writerow([repr(x) if isinstance(x, float) else x for x in r])


if __name__ == "__main__":
    main()
