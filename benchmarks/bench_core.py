"""Speed of the core: raw mj_step, the OSC per call, and controlled physics steps per second.

Run: python benchmarks/bench_core.py [--steps N] [--markdown]. Single process, single thread.
``--markdown`` also prints the results as a Markdown table, with the machine, the date and the
command line (for docs/speed.md).
"""

from __future__ import annotations

import argparse
import datetime
import shlex
import sys
import time

import numpy as np
from machine_info import machine  # benchmarks/ (the script's folder is on sys.path)

from js10_env.arm import ArmSpec, PlantEffects
from js10_env.control.osc import MotionTarget, OperationalSpaceController, OSCConfig
from js10_env.model import AnalyticModel
from js10_env.plant import Plant

Q0 = np.radians([0.0, -60.0, 130.0, 0.0, -45.0, 0.0])


def markdown_table(raw: float, rows: list[tuple]) -> str:
    """The results as a Markdown table, headed by the command, the machine and the date."""
    command = "python benchmarks/bench_core.py " + shlex.join(sys.argv[1:])
    lines = [
        f"`{command.strip()}`",
        "",
        f"Machine: {machine()}; {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}; raw `mj_step` {raw:.0f} steps/s.",
        "",
        "| task axes | model update (us) | OSC (us) | controlled physics steps/s | of raw mj_step |",
        "|---|---:|---:|---:|---:|",
    ]
    for axes, t_model, t_osc, rate in rows:
        lines.append(f"| {axes} | {t_model * 1e6:.1f} | {t_osc * 1e6:.1f} | {rate:.0f} | {rate / raw:.2f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--markdown", action="store_true", help="also print a Markdown table with the machine and the date")
    args = parser.parse_args()
    steps = args.steps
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
    rows = []
    for axes in ((0, 1, 2), (0, 1, 2, 3, 4, 5)):
        ctrl = OperationalSpaceController(OSCConfig(task_axes=axes))
        plant.reset(Q0)
        st = model.update(plant.q, plant.qd)
        target = MotionTarget(st.position + 0.02, st.rotation)
        # one untimed call of each first: the first call compiles (or loads from numba's cache)
        model.update(Q0, np.zeros(6), check=False)
        ctrl.compute(st, target)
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
        rows.append((len(axes), t_model, t_osc, rate))
    if args.markdown:
        print()
        print(markdown_table(raw, rows))


if __name__ == "__main__":
    main()
