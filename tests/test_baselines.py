"""The thesis's results (chapter 5), measured in our simulation with the scripted baselines.

Each test runs the baseline variants of :mod:`js10_env.baselines.thesis` on their task and checks what
the thesis reports, or, where our simulation shows something else, what it does show (docs/fidelity.md
explains each difference). Bounds are about 2x the measured values, so that the
tests fail when the behaviour changes, not when a number moves in its last digit.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import js10_env  # noqa: F401 - registers the ids
from js10_env.baselines import BASELINES, get_variant, thesis_action, variants_for
from js10_env.control.osc import euler_rate_matrix, euler_zxz
from js10_env.errors import ConfigError, InputError
from js10_env.evaluation import evaluate

ROOT = Path(__file__).resolve().parents[1]


def thesis_episode(name: str, **extra: object) -> tuple[dict[str, float], dict, gym.Env]:
    """One episode of a baseline variant in the thesis's exact setting (realistic plant)."""
    variant = get_variant(name)
    env = gym.make(variant.env_id, **{**variant.env_kwargs, "thesis_setting": True, "record_trace": True, **extra})
    policy = variant.make_policy(env)
    obs, _ = env.reset(seed=0)
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return info["episode_metrics"], info, env


def test_every_task_has_baselines_and_they_are_valid_actions() -> None:
    for env_id in js10_env.ENV_IDS:
        variants = variants_for(env_id)
        assert variants, env_id
        for v in variants:
            env = gym.make(env_id, **v.env_kwargs)
            action, state = v.make_policy(env).predict(env.reset(seed=0)[0])
            assert state is None and env.action_space.contains(action)
            batch, _ = v.make_policy(env).predict(np.zeros((3, *env.observation_space.shape)))
            assert batch.shape == (3, *env.action_space.shape)
            env.close()
    with pytest.raises(ConfigError, match="known"):
        get_variant("polishing-magic")
    with pytest.raises(ConfigError, match="kp must be within"):
        thesis_action(gym.make("JS10/FreeMotion-v0"), kp=1e5)


def test_freemotion_tracks_the_circles_and_six_axes_track_better_here() -> None:
    """Thesis Fig. 5.2-5.7. Bound: 3-axis RMSE < 1.2 mm (measured 0.6 mm). The thesis reports a
    larger 6-axis error; on this realistic plant ours is smaller (on the exact plant it is larger, as
    the thesis's: tests/test_fidelity_claims.py; docs/fidelity.md). The thesis's ZXZ Euler angles are
    singular exactly at its 6-axis orientation (tool parallel to the base frame, theta = 0)."""
    m3, _, _ = thesis_episode("freemotion-3dof")
    m6, _, _ = thesis_episode("freemotion-6dof")
    assert m3["position_rmse_mm"] < 1.2
    assert m6["position_rmse_mm"] < 0.6 and m6["orientation_rmse_deg"] < 0.2
    assert m6["position_rmse_mm"] < m3["position_rmse_mm"]
    with pytest.raises(InputError, match="singular"):
        euler_rate_matrix(euler_zxz(np.eye(3)))


def test_singular_approach_without_null_space_torque_drifts_and_eq_4_3_settles() -> None:
    """Thesis Fig. 5.8-5.14. With no null-space torque at all, the redundant joints are left to
    drift: on the exact plant the wrist runs into its joint limit. With eq. 4.3 (dissipation)
    the flange settles within 5 mm and the wrist stays in range; the escape potential adds little."""
    plain, info_plain, _ = thesis_episode("singular-plain", exact_plant=True)
    dissipation, info_dis, _ = thesis_episode("singular-dissipation", exact_plant=True)
    escape, _, _ = thesis_episode("singular-escape", exact_plant=True)
    assert info_plain.get("termination") == "joint_limit"
    assert "termination" not in info_dis and dissipation["settled"] == 1.0
    assert dissipation["wrist_drift_deg"] < plain["wrist_drift_deg"]
    assert escape["settled"] == 1.0 and abs(escape["settling_time_s"] - dissipation["settling_time_s"]) < 0.05
    # On the realistic plant (joint damping and friction) over evaluation seeds: eq. 4.3 always settles.
    result = evaluate("JS10/SingularApproach-v0", "baseline:singular-dissipation", episodes=3)
    assert result.metrics["settled"]["mean"] == 1.0 and result.metrics["final_error_mm"]["mean"] < 5.0


def test_obstacle_potential_fields_keep_the_links_clear_and_without_them_the_arm_hits() -> None:
    """Thesis 5.3 (Fig. 5.15-5.16): the sphere sits where the forearm sweeps."""
    off, info_off, _ = thesis_episode("obstacle-off")
    on, info_on, env = thesis_episode("obstacle-on")
    assert info_off["termination"] == "collision_with_obstacle" and off["collision_count"] >= 1
    assert "termination" not in info_on and on["collision_count"] == 0
    assert on["min_clearance_mm"] > 5.0
    assert on["position_rmse_mm"] < 1.5  # the potential acts in the null space: tracking unharmed
    clearance = env.unwrapped.trace["clearance_mm"]
    assert np.all(clearance[np.isfinite(clearance)] > 0)


def randomized_episode(name: str, seed: int, **extra: object) -> tuple[dict[str, float], dict]:
    """One episode of a baseline variant on a randomized seed (``extra``: env kwargs on top)."""
    variant = get_variant(name)
    env = gym.make(variant.env_id, **{**variant.env_kwargs, **extra})
    policy = variant.make_policy(env)
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            return info["episode_metrics"], info


def test_joint_limit_potential_clears_the_episode_where_the_thesis_laws_hit_the_sphere() -> None:
    """Evaluation seed 1 000 009: the thesis's potential (k_o = 2e-3) lets the forearm touch the
    sphere, a stronger one alone drives the wrist into its limit (docs/baselines.md, tuning); with the
    null-space joint-limit potential (beyond the thesis) the episode ends clear and on track."""
    _, info = randomized_episode("obstacle-on", 1_000_009)
    assert info["termination"] == "collision_with_obstacle"
    _, info_strong = randomized_episode("obstacle-on-joint-limits", 1_000_009, joint_limit_gain=0.0)
    assert info_strong["termination"] == "joint_limit"
    jl, info_jl = randomized_episode("obstacle-on-joint-limits", 1_000_009)
    assert "termination" not in info_jl and jl["collision_count"] == 0
    assert jl["min_clearance_mm"] > 10.0 and jl["position_rmse_mm"] < 1.0


def test_polishing_force_converges_and_the_damping_variants_order_the_impacts() -> None:
    """Thesis 5.4-5.5 (Fig. 5.17-5.23). The normal force converges to 5 N within 0.5 N. Eq. 4.19
    cuts the impact peak more than 10x at the cost of a slower approach. Impact-triggered damping
    (eq. 4.18) cannot lower the first peak on a stiff surface (it is over within a step or two of
    the detection) but it cuts the rebound that follows, as the thesis says of Fig. 5.18 (docs/fidelity.md)."""
    none, _, _ = thesis_episode("polishing-no-damping")
    impact, _, _ = thesis_episode("polishing-impact-damping")
    ramp, _, env = thesis_episode("polishing-eq4.19")
    trace = env.unwrapped.trace
    last_second = trace["time"] > trace["time"][-1] - 1.0
    assert abs(float(np.mean(trace["normal_force_N"][last_second])) - 5.0) < 0.5
    assert ramp["force_rmse_N"] < 1.0 and ramp["contact_lost_fraction"] == 0.0
    assert none["impact_peak_N"] > 10 * ramp["impact_peak_N"]
    assert impact["impact_peak_N"] == pytest.approx(none["impact_peak_N"], rel=0.05)
    assert impact["rebound_peak_N"] < 0.5 * none["rebound_peak_N"]
    assert ramp["time_to_contact_s"] > 2 * none["time_to_contact_s"]
    for m in (none, impact, ramp):
        assert math.isfinite(m["time_to_contact_s"]) and m["path_rmse_mm"] < 2.0


def test_readme_table_is_the_one_bench_wrote() -> None:
    """The README's score block is results/summary.md as ``js10 bench --readme`` wrote it."""
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- js10-bench:start -->\n(.*?)<!-- js10-bench:end -->", readme, re.S)
    assert block is not None, "README lacks the js10-bench markers"
    results_md = ROOT / "results" / "summary.md"
    assert results_md.is_file(), "run: js10 bench --readme README.md"
    assert block.group(1).strip() == results_md.read_text().strip()


def test_variant_names_are_unique_and_documented() -> None:
    page = (ROOT / "docs" / "baselines.md").read_text()
    for name in BASELINES:
        assert f"`{name}`" in page, f"docs/baselines.md does not document baseline {name}"


def test_obstacle_literal_joint_limits_is_the_shipped_v0_policies_with_their_network_off() -> None:
    """The variant's env kwargs and gains are every shipped ObstacleCircling-v0 policy's settings and
    residual base, and its episode, played by ThesisPolicy on the plain env, is the one a zero action
    gives on the policies' residual env, observation for observation (to the bit)."""
    from js10_env.shipped import shipped_policies

    variant = get_variant("obstacle-literal-joint-limits")
    shipped = [p for p in shipped_policies().values() if p.env_id == variant.env_id]
    assert len(shipped) == 3
    laws = {k: v for k, v in variant.env_kwargs.items() if k != "obstacle_avoidance"}
    for p in shipped:
        assert {k: v for k, v in p.env_kwargs.items() if k not in ("residual_base", "residual_scale")} == laws, p.name
        assert p.env_kwargs["residual_base"] == variant.gains, p.name
    residual_env = gym.make(variant.env_id, **shipped[0].env_kwargs)
    assert residual_env.unwrapped.config.obstacle_avoidance  # the policies' default, which the variant sets
    plain_env = gym.make(variant.env_id, **variant.env_kwargs)
    policy = variant.make_policy(plain_env)
    zero = np.zeros(residual_env.action_space.shape, dtype=residual_env.action_space.dtype)
    obs_residual, _ = residual_env.reset(seed=1_000_003)
    obs_plain, _ = plain_env.reset(seed=1_000_003)
    for _ in range(30):
        np.testing.assert_array_equal(obs_residual, obs_plain)
        action, _ = policy.predict(obs_plain)
        obs_residual, *_ = residual_env.step(zero)
        obs_plain, *_ = plain_env.step(action)
    np.testing.assert_array_equal(obs_residual, obs_plain)


# ---------------------------------------------------------------------------- the servo tier
_NOT_SEEN_BY_A_ZERO_RESIDUAL = ("observation_extras", "reward_weights", "residual_scale")


@pytest.mark.parametrize("name", ["freemotion-servo", "obstacle-servo", "polishing-force-servo"])
def test_the_servo_tier_is_the_shipped_v1_policies_with_their_network_off(name: str) -> None:
    """Each servo variant's env kwargs are those of every shipped policy of its id, less the options a
    zero residual does not see; its zero action applies the residual base's thesis action, built
    here on an env without residual mode."""
    from js10_env.baselines import ServoVariant, ZeroResidualPolicy, servo_variant_for
    from js10_env.shipped import shipped_policies

    variant = get_variant(name)
    assert isinstance(variant, ServoVariant) and servo_variant_for(variant.env_id) is variant
    shipped = [p for p in shipped_policies().values() if p.env_id == variant.env_id]
    assert len(shipped) == 3
    for p in shipped:
        assert {k: v for k, v in p.env_kwargs.items() if k not in _NOT_SEEN_BY_A_ZERO_RESIDUAL} == variant.env_kwargs, p.name
    env = gym.make(variant.env_id, **variant.env_kwargs)
    policy = variant.make_policy(env)
    assert isinstance(policy, ZeroResidualPolicy)
    action, _ = policy.predict(env.reset(seed=0)[0])
    assert not action.any() and env.action_space.contains(action)
    plain = {k: v for k, v in variant.env_kwargs.items() if k != "residual_base"}
    expected = thesis_action(gym.make(variant.env_id, **plain), **variant.env_kwargs["residual_base"])
    np.testing.assert_array_equal(env.unwrapped.actions.prepare(action), expected)
    assert servo_variant_for("JS10/SingularApproach-v1") is None


def test_the_servo_tier_without_its_servo_is_the_thesis_variant() -> None:
    """freemotion-servo at servo gain 0 holds a zero set-point offset, so its episode is
    freemotion-3dof's (only the observation's reference time differs, which neither policy reads)."""
    servo, _ = randomized_episode("freemotion-servo", 1_000_000, offset_servo_gain=0.0, plant_randomization=False)
    thesis_variant = get_variant("freemotion-3dof")
    env = gym.make("JS10/FreeMotion-v1", **thesis_variant.env_kwargs, plant_randomization=False)
    policy = thesis_variant.make_policy(env)
    obs, _ = env.reset(seed=1_000_000)
    while True:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        if terminated or truncated:
            break
    for key in ("position_rmse_mm", "position_max_error_mm", "torque_effort"):
        assert servo[key] == info["episode_metrics"][key], key
    on, _ = randomized_episode("freemotion-servo", 1_000_000, plant_randomization=False)
    assert on["position_rmse_mm"] < 0.5 * servo["position_rmse_mm"]  # the servo itself (measured: 0.08 against 0.61 mm)


@pytest.mark.parametrize(
    ("kwargs", "gains", "needle"),
    [
        ({"offset_servo_gain": 30.0}, {}, "residual_base"),
        ({"residual_base": {"kp": 2500.0}}, {}, "offset_servo_gain"),
        ({"residual_base": {"kp": 2500.0}, "offset_servo_gain": 0.0}, {}, "> 0"),
        ({"residual_base": {"kp": 2500.0}, "offset_servo_gain": 30.0}, {"kp": 2500.0}, "gains must be empty"),
    ],
)
def test_a_servo_variant_without_a_base_a_servo_or_with_gains_is_refused(kwargs: dict, gains: dict, needle: str) -> None:
    from js10_env.baselines import ServoVariant, ZeroResidualPolicy

    with pytest.raises(ConfigError, match=re.escape(needle)):
        ServoVariant("x", "JS10/FreeMotion-v1", kwargs, "d", "f", gains)
    with pytest.raises(ConfigError, match="residual_base"):
        ZeroResidualPolicy(gym.make("JS10/FreeMotion-v1"))
