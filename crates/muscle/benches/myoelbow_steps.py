"""MyoSuite's myoElbow (2 DOF, 6 muscles, MuJoCo), for benches/arm26_batch.rs.

Prints on stdout the MuJoCo steps per second of the environment's model: mujoco.mj_step on
one thread in blocks of 100 steps (`nstep`, so that Python's per-call cost stays out), a new
random control in [0, 1] per block, at the model's own timestep; the best of five runs. On
stderr: the timestep, the rate with one Python call per step, and the gym environment's
env.step (which adds MyoSuite's Python per step and its frame skip).
"""

import sys
import time

import numpy as np


def main():
    import mujoco
    from myosuite.utils import gym

    env = gym.make("myoElbowPose1D6MRandom-v0")
    env.reset()
    model, data = env.unwrapped.mj_model, env.unwrapped.mj_data
    rng = np.random.default_rng(0)
    controls = rng.uniform(0.0, 1.0, size=(2000, model.nu))
    for _ in range(200):
        mujoco.mj_step(model, data)
    fast = 0.0
    for _ in range(5):
        start = time.perf_counter()
        for u in controls[:200]:
            data.ctrl[:] = u
            mujoco.mj_step(model, data, nstep=100)
        fast = max(fast, 200 * 100 / (time.perf_counter() - start))
    best = 0.0
    for _ in range(5):
        start = time.perf_counter()
        for u in controls:
            data.ctrl[:] = u
            mujoco.mj_step(model, data)
        best = max(best, len(controls) / (time.perf_counter() - start))
    actions = rng.uniform(0.0, 1.0, size=(300, env.action_space.shape[0]))
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    env_rate = len(actions) / (time.perf_counter() - start)
    print(
        f"timestep {model.opt.timestep} s; one call per step {best:.0f}/s; "
        f"env.step {env_rate:.0f}/s",
        file=sys.stderr,
    )
    print(f"{fast:.1f}")


if __name__ == "__main__":
    main()
