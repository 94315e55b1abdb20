"""Lengths and moment arms of models/human_arm.toml's muscles in OpenSim 4.6 (pip `opensim`).

Builds the human_arm chain in OpenSim: four PinJoints (each joint frame turned so that its z
axis is the human_arm joint's axis: shoulder flexion about -y, abduction about -x, rotation
about +z, elbow flexion about -y, the elbow 0.2817 m down the upper arm), the six muscles as
PathActuators through the same points (read from the model file), and writes, at fixed
postures, every path's GeometryPath length and computeMomentArm about each coordinate
(OpenSim's sign, r = -dl/dq, as armdyn's) to human_arm_opensim.csv, which
tests/spatial_path.rs compares with armdyn's paths. Run from this directory:
`python3 human_arm_opensim.py ../../../../models/human_arm.toml`.
"""

import math
import sys
import tomllib

import opensim as osim


def main(path):
    spec = tomllib.load(open(path, "rb"))
    model = osim.Model()
    model.setGravity(osim.Vec3(0, 0, -9.81))
    ground = model.getGround()
    half = math.pi / 2
    # The rotation taking z to the joint axis, as OpenSim's XYZ body-fixed angles.
    turn = {(0, -1, 0): (half, 0, 0), (-1, 0, 0): (0, -half, 0), (0, 0, 1): (0, 0, 0)}
    bodies = {"ground": ground, spec.get("base", "base"): ground}
    parent = ground
    coords = []
    for j in spec["joints"]:
        name = j["link"]["name"]
        if j["type"] == "fixed":
            continue
        body = osim.Body(name, 1.0, osim.Vec3(0), osim.Inertia(0.01, 0.01, 0.01))
        model.addBody(body)
        xyz = j.get("origin", {}).get("xyz", [0, 0, 0])
        o = turn[tuple(int(a) for a in j["axis"])]
        joint = osim.PinJoint(
            j["name"], parent, osim.Vec3(*xyz), osim.Vec3(*o), body, osim.Vec3(0), osim.Vec3(*o)
        )
        model.addJoint(joint)
        coords.append(joint.getCoordinate())
        bodies[name] = body
        parent = body
    actuators = []
    for m in spec["muscles"]:
        pa = osim.PathActuator()
        pa.setName(m["name"])
        for k, p in enumerate(m["path"]["points"]):
            pa.addNewPathPoint(f"{m['name']}-P{k + 1}", bodies[p["link"]], osim.Vec3(*p["at"]))
        model.addForce(pa)
        actuators.append(pa)
    state = model.initSystem()
    postures = [
        (0, 0, 0, 0),
        (0, 0, 0, half),
        (0.5, 0, 0, 1.0),
        (1.2, 0.3, -0.4, 0.6),
        (-0.4, 0.8, 0.9, 2.0),
        (0.9, -0.2, 0.5, 0.2),
        (1.5, 1.0, -1.0, 1.4),
        (-0.8, 0.4, 0.2, 2.4),
    ]
    names = [c.getName() for c in coords]
    header = names[:]
    for pa in actuators:
        header.append(f"l_{pa.getName()}")
        header += [f"r_{pa.getName()}_{n}" for n in names]
    out = open("human_arm_opensim.csv", "w")
    out.write(",".join(header) + "\n")
    for q in postures:
        for c, v in zip(coords, q):
            c.setValue(state, v, False)
        model.assemble(state)
        model.realizePosition(state)
        row = [repr(float(v)) for v in q]
        for pa in actuators:
            gp = pa.getGeometryPath()
            row.append(repr(gp.getLength(state)))
            row += [repr(gp.computeMomentArm(state, c)) for c in coords]
        out.write(",".join(row) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])
