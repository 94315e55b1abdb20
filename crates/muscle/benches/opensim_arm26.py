"""OpenSim's own arm26 (opensim-models, Models/Arm26/arm26.osim: six Thelen 2003 muscles with
compliant tendons on wrapping paths), simulated for 1 s from its equilibrated default pose at a
constant excitation of 0.05 with RK-Merson at accuracy 1e-5 and 1e-8: what a user runs instead
of armdyn. Prints the median wall time of 3 runs per accuracy as JSON on a last line that
starts with `result `.

Usage: python3 opensim_arm26.py PATH/TO/arm26.osim
"""
import json
import sys
import time

import opensim as osim


def main():
    model = osim.Model(sys.argv[1])
    controller = osim.PrescribedController()
    muscles = model.getMuscles()
    for i in range(muscles.getSize()):
        controller.addActuator(muscles.get(i))
        controller.prescribeControlForActuator(muscles.get(i).getName(), osim.Constant(0.05))
    model.addController(controller)
    state = model.initSystem()
    model.equilibrateMuscles(state)
    out = {"version": osim.GetVersion()}
    for accuracy in (1e-5, 1e-8):
        runs = []
        for _ in range(3):
            s = osim.State(state)
            manager = osim.Manager(model)
            manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
            manager.setIntegratorAccuracy(accuracy)
            s.setTime(0.0)
            manager.initialize(s)
            t = time.perf_counter()
            manager.integrate(1.0)
            runs.append(time.perf_counter() - t)
        out[f"seconds_{accuracy:g}"] = sorted(runs)[1]
    # OpenSim logs to standard output too: the result is the last line, marked.
    print("result " + json.dumps(out))


if __name__ == "__main__":
    main()
