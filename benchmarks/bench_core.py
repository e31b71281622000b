"""Speed of the core: raw mj_step, the OSC per call, and controlled physics steps per second.

Run: python benchmarks/bench_core.py [--steps N]. Single process, single thread.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from js10_env.arm import ArmSpec, PlantEffects
from js10_env.control.osc import MotionTarget, OperationalSpaceController, OSCConfig
from js10_env.model import AnalyticModel
from js10_env.plant import Plant

Q0 = np.radians([0.0, -60.0, 130.0, 0.0, -45.0, 0.0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20000)
    steps = parser.parse_args().steps
    spec = ArmSpec.js10()
    plant = Plant(spec, PlantEffects())
    model = AnalyticModel(spec)
    import mujoco

    plant.reset(Q0)
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(plant.model, plant.data)
    raw = steps / (time.perf_counter() - t)
    print(f"raw mj_step:                 {raw:10.0f} steps/s")
    for axes in ((0, 1, 2), (0, 1, 2, 3, 4, 5)):
        ctrl = OperationalSpaceController(OSCConfig(task_axes=axes))
        plant.reset(Q0)
        st = model.update(plant.q, plant.qd)
        target = MotionTarget(st.position + 0.02, st.rotation)
        t = time.perf_counter()
        for _ in range(steps):
            model.update(Q0, np.zeros(6), check=False)
        t_model = (time.perf_counter() - t) / steps
        t = time.perf_counter()
        for _ in range(steps):
            ctrl.compute(st, target)
        t_osc = (time.perf_counter() - t) / steps
        d = plant.data
        t = time.perf_counter()
        for _ in range(steps):
            s = model.update(d.qpos, d.qvel, check=False)
            plant.step(ctrl.compute(s, target).torque)
        rate = steps / (time.perf_counter() - t)
        print(
            f"{len(axes)}-axis task: model update {t_model * 1e6:5.1f} us, OSC {t_osc * 1e6:5.1f} us, "
            f"controlled steps {rate:8.0f} /s ({rate / raw:.2f} of raw mj_step)"
        )


if __name__ == "__main__":
    main()
