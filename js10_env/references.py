"""The task's reference, tabulated once per episode at the physics and the policy rate.

The reference of every task depends on the episode's randomization only, so :class:`ReferenceTable`
computes it at reset for every physics step of the episode (for the OSC) and the observation's
look-ahead at every policy step; the times are exactly the ones the steps would compute.
"""

from __future__ import annotations

from typing import Any

import numpy as np

LOOKAHEAD = np.array([0.0, 0.1, 0.2])
"""Times ahead (s) of the reference positions in the observation."""


class ReferenceTable:
    """The reference of ``task`` at the physics rate (``physics_dt``) over ``max_steps`` policy
    steps of ``frame_skip`` physics steps, and its look-ahead at the policy rate.

    The observed look-ahead is taken at the policy step's end time t, or, with
    ``at_measurement``, at the time of the measured state the observation holds: the last
    control step's, t - ``physics_dt`` after a step (t = 0 at reset). With it, the observed
    position error is the tracking error the task's metrics score (state and reference at the
    same instant); at t it also holds the reference's motion over one physics step, v dt
    (``EnvConfig.observation_reference_time``)."""

    def __init__(self, task: Any, frame_skip: int, physics_dt: float, max_steps: int, at_measurement: bool = False) -> None:
        self.task = task
        self.at_measurement = at_measurement
        self.frame_skip = frame_skip
        self.physics_dt = physics_dt
        self.max_steps = max_steps
        self._table: tuple[np.ndarray, ...] = ()
        self._lookahead: np.ndarray = np.zeros((0, 3, 3))

    def tabulate(self) -> None:
        """Compute the tables for the task's present episode (call after ``task.reset``)."""
        fs, dt, n = self.frame_skip, self.physics_dt, self.max_steps
        starts = (np.arange(n + 1) * fs) * dt  # physics_step_count * dt at each policy step
        times = starts[:n, None] + dt * np.arange(fs)
        rows = self.rows(times.reshape(-1))
        self._table = (times, *(r.reshape(n, fs, -1) for r in rows[1:]))
        observed = np.maximum(starts - dt, 0.0) if self.at_measurement else starts
        self._lookahead = self.task.reference_batch((observed[:, None] + LOOKAHEAD).reshape(-1))[0].reshape(n + 1, -1, 3)

    def physics(self, physics_step_count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Times, positions (fs, 3), velocities and accelerations (fs, 6; rotational part zero)
        of the reference over the ``frame_skip`` physics steps from ``physics_step_count``."""
        step, rest = divmod(physics_step_count, self.frame_skip)
        table = self._table
        if rest == 0 and step < len(table[0]):
            return table[0][step], table[1][step], table[2][step], table[3][step]
        dt = self.physics_dt  # beyond the episode's duration
        return self.rows(physics_step_count * dt + dt * np.arange(self.frame_skip))

    def rows(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """times, positions (m, 3) and 6-wide velocities and accelerations (rotational part zero)."""
        pos, vel, acc = self.task.reference_batch(times)
        vel6 = np.zeros((len(times), 6))
        vel6[:, :3] = vel
        acc6 = np.zeros((len(times), 6))
        acc6[:, :3] = acc
        return times, pos, vel6, acc6

    def observed(self, physics_step_count: int, time: float) -> np.ndarray:
        """The reference position now and at the look-ahead times (3, 3)."""
        step, rest = divmod(physics_step_count, self.frame_skip)
        if rest == 0 and step < len(self._lookahead):
            return self._lookahead[step]
        if self.at_measurement and physics_step_count > 0:
            time = time - self.physics_dt
        return self.task.reference_batch(time + LOOKAHEAD)[0]
