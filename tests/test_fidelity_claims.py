"""Property tests of the fidelity claims (docs/baselines.md, "Where our simulation agrees with the
thesis"), each checked against an expectation computed here, not by the code path under test:

1. Fig. 5.7 on the exact plant: the 6-axis FreeMotion task tracks worse than the 3-axis one (as the
   thesis reports); on the default realistic plant the order reverses, also with both laws on the
   6-axis circle.
2. Without null-space bias compensation (the literal Gamma = J^T F + N^T Gamma_0) the redundant
   joints sag under gravity: the 3-axis tasks hit the pedestal within 2 s; the default runs the
   episode out, and the 6-axis task (no null space) does not care.
3. The robust Lambda inverse is dynamically consistent only where the eigenvalue floor does not
   act: J A^-1 N^T = 0 for the plain inverse, != 0 for the robust one exactly where an eigenvalue
   of J A^-1 J^T (numpy's, computed here) is below the floor.
4. The one-sided eq. 4.4: grad V_0 is zero where |cos q3| >= S_0 and |sin q5| >= S_0, and equals
   a finite difference of V_0 = sum 1/2 k (|S| - S_0)^2 (written here) where |S| < S_0.

The measured sizes are printed by benchmarks/fidelity_figures.py, not here.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.arm import ArmSpec
from js10_env.baselines import BASELINES, ThesisPolicy
from js10_env.control.kernels import singularity_escape_gradient
from js10_env.control.osc import OSCConfig, dynamically_consistent_inverse, null_space_projector, singularity_escape_torque, task_inertia
from js10_env.evaluation import evaluate
from js10_env.model import AnalyticModel

pytestmark = pytest.mark.filterwarnings("ignore:.*out of date:DeprecationWarning")  # the v0 ids' notice


def _episode(variant: str, **overrides: object) -> tuple[dict[str, float], dict, float, bool, bool]:
    """One thesis-setting episode of a baseline variant with ``overrides`` on its env kwargs:
    (episode metrics, last info, sim time at the end, terminated, truncated)."""
    var = BASELINES[variant]
    env = gym.make(var.env_id, **{**var.env_kwargs, "thesis_setting": True, **overrides})
    try:
        policy = ThesisPolicy(env, **var.gains)
        obs, _ = env.reset(seed=0)
        while True:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            if terminated or truncated:
                break
        return info["episode_metrics"], info, float(env.unwrapped.time), terminated, truncated
    finally:
        env.close()


# ------------------------------------------------------------------ 1. Fig. 5.7 ordering


def _rmse_mm(variant: str, exact: bool) -> float:
    record = evaluate(None, f"baseline:{variant}", episodes=1, env_kwargs={"thesis_setting": True, "exact_plant": exact})
    assert record.per_episode["terminated"] == [0.0], f"{variant} ended early"
    return record.metrics["position_rmse_mm"]["mean"]


def test_fig_5_7_six_axes_worse_on_exact_plant_better_on_realistic() -> None:
    exact3, exact6 = _rmse_mm("freemotion-3dof", True), _rmse_mm("freemotion-6dof", True)
    real3, real6 = _rmse_mm("freemotion-3dof", False), _rmse_mm("freemotion-6dof", False)
    # the thesis's order on the exact plant (measured 0.0098 mm vs 0.0160 mm), clearly apart
    assert exact6 > 1.3 * exact3, (exact3, exact6)
    assert 0.005 < exact3 < 0.02 and 0.008 < exact6 < 0.03, (exact3, exact6)
    # reversed on the realistic plant (measured 0.61 mm vs 0.22 mm)
    assert real6 < 0.6 * real3, (real3, real6)
    assert 0.3 < real3 < 1.2 and 0.1 < real6 < 0.6, (real3, real6)
    # the realistic plant's friction and damping dominate the tracking error
    assert real3 > 10 * exact3 and real6 > 5 * exact6


def _three_axes_on_the_six_axis_circle(exact: bool) -> tuple[float, int]:
    """The 3-axis law on the 6-axis experiment (its circle from its start pose) with the null-space
    joint-limit potential: (position RMSE mm, policy steps)."""
    six = gym.make("JS10/FreeMotion-v0", task_dof=6, thesis_setting=True)
    six.reset(seed=0)
    circle, q0 = six.unwrapped.task.nominal, six.unwrapped.physics.state.q.copy()
    var = BASELINES["freemotion-3dof"]
    env = gym.make(var.env_id, **{**var.env_kwargs, "thesis_setting": True, "exact_plant": exact, "joint_limit_gain": 200.0})
    env.unwrapped.task.nominal, env.unwrapped.task.q_seed = circle, q0
    policy = ThesisPolicy(env, **var.gains)
    obs, _ = env.reset(seed=0)
    assert np.allclose(env.unwrapped.physics.state.q, q0, atol=1e-9)  # the 6-axis start pose
    while True:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    return info["episode_metrics"]["position_rmse_mm"], env.unwrapped.steps


def test_fig_5_7_reversal_is_the_axis_count_on_the_same_circle() -> None:
    """docs/fidelity.md: on the 6-axis circle from its start pose, the 3-axis law (kept off joint
    4's limit by the null-space joint-limit potential) still tracks better than the 6-axis law on the
    exact plant and worse on the realistic one (measured 0.0126 vs 0.0160 mm, 0.648 vs 0.221 mm)."""
    exact3, steps_exact = _three_axes_on_the_six_axis_circle(True)
    real3, steps_real = _three_axes_on_the_six_axis_circle(False)
    exact6, real6 = _rmse_mm("freemotion-6dof", True), _rmse_mm("freemotion-6dof", False)
    assert steps_exact == steps_real == 250  # the whole circle
    assert exact3 < 0.9 * exact6 and real3 > 2.0 * real6, (exact3, exact6, real3, real6)


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "realistic"])
def test_fig_5_7_ordering_holds_in_every_randomized_episode(exact: bool) -> None:
    """Not only the thesis setting: on 5 evaluation episodes (measured on 10: 10 of 10) the
    6-axis RMSE is above the 3-axis one on the exact plant and below it on the realistic plant."""
    three, six = (
        evaluate(None, f"baseline:{v}", episodes=5, env_kwargs={"exact_plant": exact}).per_episode["position_rmse_mm"]
        for v in ("freemotion-3dof", "freemotion-6dof")
    )
    for a, b in zip(three, six, strict=True):
        assert (b > a) if exact else (b < a), (three, six)


def test_thesis_setting_is_deterministic() -> None:
    """Claim 1 rests on one episode each: the thesis setting gives the same episode twice (and
    for any seed)."""
    a = evaluate(None, "baseline:freemotion-6dof", episodes=1, seed=3, env_kwargs={"thesis_setting": True, "exact_plant": True})
    b = evaluate(None, "baseline:freemotion-6dof", episodes=1, seed=11, env_kwargs={"thesis_setting": True, "exact_plant": True})
    assert a.per_episode["position_rmse_mm"] == b.per_episode["position_rmse_mm"]


# ------------------------------------------------------------------ 2. sag without bias compensation


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "realistic"])
@pytest.mark.parametrize("variant", ["freemotion-3dof", "obstacle-on"])
def test_literal_torque_sags_into_pedestal(variant: str, exact: bool) -> None:
    _, info, t_end, terminated, _ = _episode(variant, exact_plant=exact, osc={"compensate_null_space_bias": False})
    assert terminated and info["termination"] == "collision_with_pedestal", info.get("termination")
    # measured: FreeMotion 0.65 s (exact) / 0.82 s (realistic), ObstacleCircling 1.69 s / 1.84 s
    assert 0.3 < t_end < 2.0, t_end

    metrics, info, t_full, terminated, truncated = _episode(variant, exact_plant=exact)
    assert truncated and not terminated and "termination" not in info
    assert metrics["terminated"] == 0.0
    assert t_full == pytest.approx(5.0)  # the task's full duration, far past the literal law's end


def test_six_axis_task_does_not_need_bias_compensation() -> None:
    """With all six axes controlled N^T = 0 (no redundancy), so the null-space bias term has
    nothing to act on: the literal law runs the episode out, with the same tracking."""
    literal, info, _, terminated, _ = _episode("freemotion-6dof", exact_plant=True, osc={"compensate_null_space_bias": False})
    default, _, _, _, _ = _episode("freemotion-6dof", exact_plant=True)
    assert not terminated and "termination" not in info
    assert literal["position_rmse_mm"] == pytest.approx(default["position_rmse_mm"], rel=0.05)


# ------------------------------------------------------------------ 3. robust inverse consistency

FLOOR = OSCConfig().inverse_floor  # 5e-4 (the default, and the claim's)
_MODEL = AnalyticModel(ArmSpec.js10())
_LIMITS = np.array(ArmSpec.js10().joint_range)


def _consistency(q_deg: list[float], rows: list[int], method: str) -> tuple[float, float]:
    """(||J A^-1 N^T|| / ||J A^-1||, smallest eigenvalue of J A^-1 J^T by numpy) at q."""
    q = np.radians(q_deg)
    assert np.all(_LIMITS[:, 0] < q) and np.all(q < _LIMITS[:, 1]), "pose outside the joint ranges"
    state = _MODEL.update(q, np.zeros(6))
    assert state.position[2] > 0.3, "tool tip not above the pedestal top"
    jac, ainv = state.jacobian[rows], state.mass_matrix_inv
    lam, _ = task_inertia(jac, ainv, method, FLOOR)
    nt = null_space_projector(jac, dynamically_consistent_inverse(jac, ainv, lam))
    ja = jac @ ainv
    return float(np.linalg.norm(ja @ nt) / np.linalg.norm(ja)), float(np.linalg.eigvalsh(ja @ jac.T)[0])


POS, ALL = [0, 1, 2], [0, 1, 2, 3, 4, 5]
NEAR_ELBOW_LOCK = [
    # (pose in degrees, task rows): q3 = 90 - d and 90 + d
    *(([0.0, -60.0, 90.0 + s * d, 0.0, -45.0, 0.0], rows) for d in (0.5, 1.0, 2.0) for s in (-1, 1) for rows in (POS, ALL)),
    # the 3-axis task needs the wrist lock too (tool in line with the forearm) to reach the floor
    *(([0.0, -60.0, 90.0 - d, 0.0, q5, 0.0], POS) for d in (0.5, 1.0, 2.0) for q5 in (-2.0, -0.5)),
]


@pytest.mark.parametrize(("q_deg", "rows"), NEAR_ELBOW_LOCK, ids=lambda v: "_".join(f"{x:g}" for x in v))
def test_robust_inverse_inconsistent_exactly_where_the_floor_acts(q_deg: list[float], rows: list[int]) -> None:
    plain, sigma_min = _consistency(q_deg, rows, "plain")
    robust, _ = _consistency(q_deg, rows, "robust")
    assert plain < 1e-9, plain  # the plain inverse is dynamically consistent (eq. 3.43)
    if sigma_min < FLOOR:
        assert robust > 1e-5, (robust, sigma_min)  # measured 1.5e-4 to 1.7e-2
    else:
        assert robust < 1e-9, (robust, sigma_min)


def test_floor_acts_near_the_elbow_lock_for_six_axes_only_at_the_thesis_wrist() -> None:
    """At q5 = -45 deg the elbow lock makes the 6-axis Lambda^-1 nearly singular (smallest
    eigenvalue 3e-6 to 5e-5 for d = 0.5-2 deg, below the floor), but not the 3-axis one (0.075):
    the redundant wrist still moves the tip along the arm, so the 3-axis task stays consistent."""
    for d in (0.5, 1.0, 2.0):
        q = [0.0, -60.0, 90.0 - d, 0.0, -45.0, 0.0]
        assert _consistency(q, ALL, "robust")[1] < FLOOR
        assert _consistency(q, POS, "robust")[1] > 100 * FLOOR
        assert _consistency(q, ALL, "robust")[0] > 1e-5
        assert _consistency(q, POS, "robust")[0] < 1e-9


@pytest.mark.parametrize("rows", [POS, ALL], ids=["3axis", "6axis"])
@pytest.mark.parametrize("method", ["plain", "robust"])
def test_consistent_away_from_the_singularity(rows: list[int], method: str) -> None:
    value, sigma_min = _consistency([0.0, -60.0, 130.0, 0.0, -45.0, 0.0], rows, method)
    assert sigma_min > 10 * FLOOR  # the floor does not act ...
    assert value < 1e-9, value  # ... so both inverses are consistent


def test_robust_inconsistency_matches_the_documented_floor_law() -> None:
    """Where sigma < floor the robust inverse uses sigma / floor^2 for 1 / sigma (task_inertia's
    docstring), so J A^-1 N^T = (I - Lambda^-1 Lambda) J A^-1 = V diag(1 - sigma^2 / floor^2) V^T J A^-1
    on the floored directions: predicted here from numpy's eigendecomposition."""
    for q_deg, rows in NEAR_ELBOW_LOCK:
        state = _MODEL.update(np.radians(q_deg), np.zeros(6))
        jac, ainv = state.jacobian[rows], state.mass_matrix_inv
        ja = jac @ ainv
        sigma, vecs = np.linalg.eigh(ja @ jac.T)
        gap = np.where(sigma < FLOOR, 1.0 - np.maximum(sigma, 0.0) ** 2 / FLOOR**2, 0.0)
        predicted = np.linalg.norm((vecs * gap) @ vecs.T @ ja) / np.linalg.norm(ja)
        measured, _ = _consistency(q_deg, rows, "robust")
        assert measured == pytest.approx(predicted, rel=1e-4, abs=1e-12), (q_deg, rows)


# ------------------------------------------------------------------ 4. one-sided eq. 4.4


def _v0(q: np.ndarray, gain: float, s0: float) -> float:
    """V_0 = sum 1/2 k (|S| - S_0)^2 over S = (cos q3, sin q5) with |S| < S_0 (eq. 4.4, one-sided)."""
    total = 0.0
    for s in (math.cos(q[2]), math.sin(q[4])):
        if abs(s) < s0:
            total += 0.5 * gain * (abs(s) - s0) ** 2
    return total


def _fd_gradient(q: np.ndarray, gain: float, s0: float, h: float = 1e-6) -> np.ndarray:
    grad = np.zeros(6)
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        grad[i] = (_v0(q + e, gain, s0) - _v0(q - e, gain, s0)) / (2 * h)
    return grad


def _escape_gradients(q: np.ndarray, gain: float, s0: float) -> tuple[np.ndarray, np.ndarray]:
    """grad V_0 from the kernel, and from singularity_escape_torque (qdot = 0, so
    Gamma_0 = -A grad V_0: grad = -A^-1 Gamma_0) with a random SPD A."""
    m = np.random.default_rng(0).normal(size=(6, 6))
    a = m @ m.T + 6 * np.eye(6)
    torque = singularity_escape_torque(q, np.zeros(6), a, gain, s0, 10.0)
    return singularity_escape_gradient(q, gain, s0), -np.linalg.solve(a, torque)


def _random_q(rng: np.random.Generator, s0: float, elbow_inside: bool, wrist_inside: bool) -> np.ndarray:
    """A pose with |cos q3| (and |sin q5|) inside or outside the threshold, away from the kinks
    at |S| = S_0 and S = 0 by more than the finite-difference step."""
    q = rng.uniform(-2.5, 2.5, 6)
    while True:
        q3 = rng.uniform(-math.pi, math.pi)
        c = abs(math.cos(q3))
        if (1e-4 < c < s0 - 1e-4) if elbow_inside else (c > s0 + 1e-4):
            break
    while True:
        q5 = rng.uniform(-math.pi, math.pi)
        s = abs(math.sin(q5))
        if (1e-4 < s < s0 - 1e-4) if wrist_inside else (s > s0 + 1e-4):
            break
    q[2], q[4] = q3, q5
    return q


@pytest.mark.parametrize("s0", [0.05, 0.2, 0.5])
def test_escape_gradient_zero_outside_the_threshold(s0: float) -> None:
    rng = np.random.default_rng(4)
    for _ in range(200):
        q = _random_q(rng, s0, False, False)
        kernel, via_torque = _escape_gradients(q, 200.0, s0)
        assert np.array_equal(kernel, np.zeros(6)), (q, kernel)
        assert np.allclose(via_torque, 0.0, atol=1e-12)
        assert _v0(q, 200.0, s0) == 0.0
    # exactly at the threshold, too (one-sided: |S| >= S_0 gives no push)
    q = np.zeros(6)
    q[2], q[4] = math.acos(s0), math.pi - math.asin(s0)
    assert abs(math.cos(q[2])) >= s0 - 1e-15
    assert np.allclose(singularity_escape_gradient(q, 200.0, s0), 0.0, atol=1e-12)


@pytest.mark.parametrize(("elbow", "wrist"), [(True, False), (False, True), (True, True)])
@pytest.mark.parametrize("s0", [0.05, 0.2, 0.5])
def test_escape_gradient_matches_finite_difference_inside(s0: float, elbow: bool, wrist: bool) -> None:
    rng = np.random.default_rng(5)
    gain = 200.0
    for _ in range(100):
        q = _random_q(rng, s0, elbow, wrist)
        fd = _fd_gradient(q, gain, s0)
        kernel, via_torque = _escape_gradients(q, gain, s0)
        assert np.any(fd != 0.0)
        np.testing.assert_allclose(kernel, fd, rtol=1e-5, atol=1e-6 * gain)
        np.testing.assert_allclose(via_torque, fd, rtol=1e-5, atol=1e-6 * gain)
        # only q3 and q5 are pushed, and the push -grad raises |S| (escapes the lock)
        assert np.all(kernel[[0, 1, 3, 5]] == 0.0)
        if elbow:
            d_abs_s = -math.copysign(1.0, math.cos(q[2])) * math.sin(q[2])  # d|cos q3|/dq3
            assert -kernel[2] * d_abs_s > 0
        if wrist:
            d_abs_s = math.copysign(1.0, math.sin(q[4])) * math.cos(q[4])  # d|sin q5|/dq5
            assert -kernel[4] * d_abs_s > 0


def test_escape_gradient_off_without_gain() -> None:
    q = np.radians([0.0, -60.0, 89.0, 0.0, 1.0, 0.0])
    assert np.array_equal(singularity_escape_gradient(q, 0.0, 0.2), np.zeros(6))
    qd = np.arange(6.0)
    a = np.diag(np.arange(1.0, 7.0))
    np.testing.assert_allclose(singularity_escape_torque(q, qd, a, 0.0, 0.2, 10.0), -10.0 * a @ qd)
