"""Why the Polishing workpiece is frictionless in MuJoCo and the plant applies the friction.

A sphere pad (10 kg, about the arm's task inertia) on two slide joints (x, z), pressed down by
5 N and dragged at 0.1 m/s over a rigid box, with no arm and no controller. With MuJoCo's own
contact friction (mu 0.3) the normal force chatters between 0 and tens of N instead of resting at
5 N, for every integrator and both friction cones; frictionless, it rests at 5 N.

Run: python benchmarks/sliding_friction_chatter.py
"""

from __future__ import annotations

import mujoco
import numpy as np


def normal_force(friction: float, condim: int, integrator: str, cone: str) -> np.ndarray:
    xml = f"""<mujoco><option timestep="0.001" gravity="0 0 0" integrator="{integrator}" cone="{cone}"/>
    <worldbody><geom type="box" size="1 1 0.05" pos="0 0 -0.05" condim="{condim}" friction="{friction} 0.005 0.0001"
      solref="0.005 1" solimp="0.95 0.99 0.001 0.5 2"/>
    <body pos="0 0 0.0151"><joint name="x" type="slide" axis="1 0 0"/><joint type="slide" axis="0 0 1"/>
    <geom type="sphere" size="0.015" mass="10" condim="{condim}" friction="{friction} 0.005 0.0001"/></body></worldbody>
    <actuator><velocity joint="x" kv="2000"/></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    out, buf = [], np.zeros(6)
    for _ in range(2000):
        d.ctrl[0] = 0.1
        d.qfrc_applied[1] = -5.0
        mujoco.mj_step(m, d)
        total = 0.0
        for i in range(d.ncon):
            mujoco.mj_contactForce(m, d, i, buf)
            total += buf[0]
        out.append(total)
    return np.array(out[1000:])


def main() -> None:
    print(f"{'contact':28s} {'integrator':13s} {'cone':10s} {'mean N':>7s} {'std N':>7s} {'max N':>7s} {'no contact':>10s}")
    for label, friction, condim in (("MuJoCo friction mu 0.3", 0.3, 3), ("frictionless (condim 1)", 0.0, 1)):
        for integrator in ("Euler", "implicitfast", "RK4"):
            for cone in ("pyramidal", "elliptic"):
                f = normal_force(friction, condim, integrator, cone)
                print(f"{label:28s} {integrator:13s} {cone:10s} {f.mean():7.2f} {f.std():7.2f} {f.max():7.1f} {np.mean(f <= 0):10.0%}")


if __name__ == "__main__":
    main()
