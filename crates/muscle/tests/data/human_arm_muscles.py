"""Writes the [[muscles]] of models/human_arm.toml from OpenSim's arm26.osim.

Source: github.com/opensim-org/opensim-models, commit 20a888b9655e73fb84963d6e03eee3752cf6074b,
Models/Arm26/arm26.osim: the PathPoint locations, max_isometric_force, optimal_fiber_length,
tendon_slack_length and pennation_angle_at_optimal of TRIlong, TRIlat, TRImed, BIClong,
BICshort and BRA (after Holzbaur, Murray & Delp 2005). Run as
`python3 human_arm_muscles.py arm26.osim` and paste its output after the joints.

Conversion (OpenSim frames: x anterior, y up, z to the right, i.e. lateral for this right
arm; human_arm: x anterior, y to the left, z up):
  * axes: (x, y, z)_human = (x, -z, y)_OpenSim, a proper rotation;
  * base points: relative to the shoulder joint centre, at (-0.017545, -0.007, 0.17) m in
    arm26's base frame (the r_shoulder joint's location in its parent);
  * humerus points: arm26's elbow centre E = (0.0061, -0.2904, -0.0123) m lies off the
    humerus y axis and 0.2904 m below the shoulder; human_arm's elbow is on its link axis
    0.2817 m below (de Leva). Each humerus point p is mapped by the affine map that fixes the
    shoulder and takes E to (0, -0.2817, 0): s = p_y / E_y, p' = (p_x - s E_x, s (-0.2817),
    p_z - s E_z), so that points near the elbow keep their offsets from it;
  * forearm (r_ulna_radius_hand) points: unchanged but for the axes (its frame sits at the
    elbow centre, parallel to the humerus frame at zero flexion, as human_arm's forearm frame).
Dropped: the wrapping surfaces (TRI about a cylinder at the elbow, BIC about the humeral head),
arm26's joint-axis tilts (3.4 degrees at the shoulder, 3.5 at the elbow), and the Thelen 2003
fibre model (De Groote 2016 rigid-tendon musculotendons with OpenSim's parameters; Thelen's
activation law with its default time constants, as models/arm26_paths.toml).
"""

import sys
import xml.etree.ElementTree as ET

SHOULDER = (-0.017545, -0.007, 0.17)
ELBOW = (0.0061, -0.2904, -0.0123)
UPPER_ARM = 0.2817


def axes(p):
    x, y, z = p
    return (x, -z, y)


def convert(body, p):
    if body == "base":
        return "ground", axes(tuple(a - b for a, b in zip(p, SHOULDER)))
    if body == "r_humerus":
        s = p[1] / ELBOW[1]
        return "upper_arm", axes((p[0] - s * ELBOW[0], -s * UPPER_ARM, p[2] - s * ELBOW[2]))
    if body == "r_ulna_radius_hand":
        return "forearm", axes(p)
    raise ValueError(body)


def fmt(v):
    s = f"{v:.6f}"
    return "0.0" if s in ("0.000000", "-0.000000") else s


def main(path):
    root = ET.parse(path).getroot()
    for m in root.iter("Thelen2003Muscle"):
        name = m.get("name")
        print("[[muscles]]")
        print(f'name = "{name}"')
        print(f"max_isometric_force = {float(m.findtext('max_isometric_force')):g}   # N")
        print(f"optimal_fiber_length = {float(m.findtext('optimal_fiber_length')):g}   # m")
        print(f"tendon_slack_length = {float(m.findtext('tendon_slack_length')):g}   # m")
        alpha = float(m.findtext("pennation_angle_at_optimal"))
        print('activation = "thelen2003"')
        if alpha != 0:
            print(f"optimal_pennation_angle = {alpha:.8f}   # rad")
        print("[muscles.path]")
        print("points = [")
        for p in m.iter():
            if not p.tag.endswith("PathPoint"):
                continue
            body = p.findtext("socket_parent_frame").split("/")[-1]
            loc = tuple(float(v) for v in p.findtext("location").split())
            link, at = convert(body, loc)
            xyz = ", ".join(fmt(v) for v in at)
            orig = ", ".join(f"{v:g}" for v in loc)
            print(f'    {{ link = "{link}", at = [{xyz}] }},   # {body} ({orig})')
        print("]")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
