"""Which unmodelled effect reverses Fig. 5.6-5.7's order (six task axes track worse than three on
the exact plant, better on the realistic one)?

The thesis baselines ``freemotion-3dof`` and ``freemotion-6dof`` in the thesis setting (one
episode, deterministic) on JS10/FreeMotion-v0 with one effect of the realistic plant at a time
(``plant_effects``: a :class:`~js10_env.arm.PlantEffects` with that effect at its default level,
the others zero), then all of them. Per plant and law, the position RMSE (mm), and the RMS over
the policy steps of: the unmodelled joint torque tau (damping and friction: MuJoCo's
``qfrc_passive + qfrc_constraint``, N m) and the tool acceleration it causes, |J A^-1 tau| (m/s^2);
the tool's mobility |J A^-1| (Frobenius); the tool acceleration of the payload's weight,
|J A^-1 J^T m g| (m/s^2).

The two experiments differ in more than the axes (r = 0.2 m at z = 0.9 m against r = 0.3 m at
z = 1.3 m, other start poses), so the 3-axis law also runs the 6-axis experiment (its circle from its
start pose): alone, where its free null space lets joint 4 drift into its limit before the end
(the last column says when), and with the null-space joint-limit potential (gain 200), which keeps
it off the limit without acting on the task (eq. 3.41's projection). That row compares the axis
count alone.

Run: python benchmarks/freemotion_axes_plant_effects.py
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

import gymnasium as gym
import numpy as np

import js10_env  # noqa: F401 - registers the ids
from js10_env.arm import PlantEffects
from js10_env.evaluation import episode_steps, resolve_policy
from js10_env.tasks import Circle

ENV_ID = "JS10/FreeMotion-v0"
DEFAULT = PlantEffects()
ZERO6 = (0.0,) * 6


def plants() -> dict[str, PlantEffects]:
    """One effect at a time at its default level, then the realistic plant."""
    return {
        "exact": PlantEffects.exact(),
        "damping only": PlantEffects(DEFAULT.joint_damping, ZERO6, 0.0, 0.0, 0.0),
        "friction only": PlantEffects(ZERO6, DEFAULT.joint_friction, 0.0, 0.0, 0.0),
        "payload only": PlantEffects(ZERO6, ZERO6, DEFAULT.payload_error, 0.0, 0.0),
        "F/T noise only": PlantEffects(ZERO6, ZERO6, 0.0, DEFAULT.ft_force_noise, DEFAULT.ft_torque_noise),
        "realistic": DEFAULT,
    }


def six_axis_setting() -> tuple[Circle, np.ndarray]:
    """The 6-axis experiment's circle (Fig. 5.6-5.7) and the start pose the env solves for it."""
    env = gym.make(ENV_ID, task_dof=6, thesis_setting=True)
    env.reset(seed=0)
    u: Any = env.unwrapped
    circle, q0 = u.task.nominal, u.physics.state.q.copy()
    env.close()
    return circle, q0


def episode(variant: str, effects: PlantEffects, setting: tuple[Circle, np.ndarray] | None = None, joint_limit_gain: float = 0.0) -> dict[str, Any]:
    """One thesis-setting episode of ``baseline:<variant>`` (see the module docstring for what is
    measured). ``setting``: run on that circle from that pose instead of the variant's own."""
    resolved = resolve_policy(f"baseline:{variant}", ENV_ID)
    kwargs = {**resolved.env_kwargs, "thesis_setting": True, "plant_effects": effects, "joint_limit_gain": joint_limit_gain}
    env = gym.make(ENV_ID, **kwargs)
    agent = resolved.factory(env)
    u: Any = env.unwrapped
    if setting is not None:  # position-only IK from the 6-axis pose returns that pose
        u.task.nominal, u.task.q_seed = setting[0], setting[1].copy()
    weight = np.array([0.0, 0.0, -9.81 * effects.payload_error])  # the payload's weight at the pad (N)
    squares = np.zeros(4)  # tau, |J A^-1 tau|, |J A^-1|, |J A^-1 J^T m g|
    for _ in episode_steps(env, agent, 0):
        d, s = u.physics.plant.data, u.physics.state
        tau = d.qfrc_passive + d.qfrc_constraint  # damping, and the friction loss as a constraint force
        mobility = s.jacobian[:3] @ np.linalg.inv(s.mass_matrix)  # tool acceleration per joint torque
        parts = (tau, mobility @ tau, mobility.reshape(-1), mobility @ s.jacobian[:3].T @ weight)
        squares += [float(p @ p) for p in parts]
    env.close()
    rms = np.sqrt(squares / u.steps)
    return {
        "rmse": float(u.task.metrics(u)["position_rmse_mm"]), "tau": rms[0], "disturbance": rms[1], "mobility": rms[2],
        "payload": rms[3], "ended": u.terminated_reason or "completed", "steps": u.steps,
    }  # fmt: skip


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    warnings.simplefilter("ignore")
    setting = six_axis_setting()
    columns = ("RMSE mm", "|tau| N m", "|JA^-1 tau|", "|JA^-1|", "|JA^-1J^T mg|")
    print(f"{'plant':15s} {'law':36s} " + " ".join(f"{c:>13s}" for c in columns) + "  ended")
    for name, effects in plants().items():
        runs = (
            ("3 axes", episode("freemotion-3dof", effects)),
            ("6 axes", episode("freemotion-6dof", effects)),
            ("3 axes on the 6-axis circle", episode("freemotion-3dof", effects, setting)),
            ("the same, joint-limit potential", episode("freemotion-3dof", effects, setting, joint_limit_gain=200.0)),
        )
        for law, r in runs:
            values = (r["rmse"], r["tau"], r["disturbance"], r["mobility"], r["payload"])
            print(f"{name:15s} {law:36s} " + " ".join(f"{v:13.4f}" for v in values) + f"  {r['ended']} after {r['steps']} steps")


if __name__ == "__main__":
    main()
