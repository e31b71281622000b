"""Gain sweep behind the thesis baselines' gains (baselines/thesis.py), on tuning seeds.

The thesis prints no gains, so each baseline's gains are chosen here the way a control engineer
would tune the controller on the real cell: a small grid, a few randomized episodes each, on
seeds (2_000_000 + i) that neither training (0..) nor scoring (1_000_000 + i) uses. The rule per
task is printed with the table; the chosen values are the ones written in baselines/thesis.py.

Run: python benchmarks/tune_baselines.py [--episodes 3] [--only freemotion singular obstacle polishing]
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym

import js10_env  # noqa: F401 - registers the ids
from js10_env.baselines.thesis import BASELINES, ThesisPolicy
from js10_env.evaluation import evaluate

SEED = 2_000_000


def score(env_id: str, env_kwargs: dict, gains: dict, episodes: int) -> dict[str, float]:
    probe = gym.make(env_id, **env_kwargs)
    policy = ThesisPolicy(probe, **gains)
    probe.close()
    result = evaluate(env_id, policy, episodes=episodes, seed=SEED, env_kwargs=env_kwargs)
    out = {name: m["mean"] for name, m in result.metrics.items()}
    out["success_rate"] = result.success_rate
    return out


def show(label: str, metrics: dict[str, float], names: tuple[str, ...]) -> None:
    cells = "  ".join(f"{n}={metrics.get(n, math.nan):.4g}" for n in names)
    print(f"  {label:38s} {cells}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--only", nargs="*", default=["freemotion", "singular", "obstacle", "polishing"])
    args = parser.parse_args()
    n = args.episodes
    t0 = time.perf_counter()
    if "freemotion" in args.only:
        for dof in (3, 6):
            print(f"FreeMotion task_dof={dof}: rule = lowest position RMSE")
            for kp in (400.0, 900.0, 1600.0, 2500.0):
                for zeta in (0.7, 1.0):
                    m = score("JS10/FreeMotion-v0", {"task_dof": dof}, {"kp": kp, "damping_ratio": zeta}, n)
                    show(f"kp={kp:g} zeta={zeta:g}", m, ("position_rmse_mm", "position_max_error_mm", "orientation_rmse_deg"))
    if "singular" in args.only:
        print("SingularApproach (variant singular-escape's laws): rule = settles in every episode, then fastest settling")
        osc = BASELINES["singular-escape"].env_kwargs
        for kp in (100.0, 225.0, 400.0, 900.0, 1600.0):
            m = score("JS10/SingularApproach-v0", osc, {"kp": kp}, n)
            show(f"kp={kp:g}", m, ("settled", "settling_time_s", "peak_torque_Nm", "residual_speed_mm_s", "final_error_mm"))
    if "obstacle" in args.only:
        names = ("position_rmse_mm", "min_clearance_mm", "collision_count", "terminated")
        print("ObstacleCircling with avoidance: rule = no collision, then lowest position RMSE")
        for kp in (400.0, 900.0, 1600.0, 2500.0):
            m = score("JS10/ObstacleCircling-v0", {"obstacle_avoidance": True}, {"kp": kp}, n)
            show(f"kp={kp:g}", m, names)
        print("ObstacleCircling potential gain k_o (kp = 2500), thesis laws and with the joint-limit potential:")
        print("  rule = no collision and no early termination, then lowest position RMSE")
        for jl in (0.0, 200.0):
            for gain in (1e-3, 2e-3, 5e-3, 1e-2):
                kwargs = {"obstacle_avoidance": True, "obstacle_gain": gain, "joint_limit_gain": jl}
                show(f"obstacle_gain={gain:g} joint_limit_gain={jl:g}", score("JS10/ObstacleCircling-v0", kwargs, {"kp": 2500.0}, n), names)
    if "polishing" in args.only:
        names = ("impact_peak_N", "rebound_peak_N", "time_to_contact_s", "force_rmse_N", "path_rmse_mm", "terminated")
        print("Polishing motion stiffness (eq. 4.19 with Kd = 60): rule = lowest path RMSE")
        for kp in (400.0, 900.0, 1600.0, 2500.0):
            show(f"kp={kp:g}", score("JS10/Polishing-v0", {}, {"kp": kp, "kd_approach": 60.0}, n), names)
        print("Polishing eq. 4.19 Kd (kp = 1600): rule = lowest impact peak with time to contact <= 3 s")
        for kd in (20.0, 40.0, 60.0, 80.0, 100.0):
            show(f"kd_approach={kd:g}", score("JS10/Polishing-v0", {}, {"kp": 1600.0, "kd_approach": kd}, n), names)
        print("Polishing eq. 4.19 Kd and its threshold eps_th (kp = 2500): same rule")
        for threshold in (0.02, 0.03, 0.05, 0.1):
            for kd in (40.0, 60.0, 80.0, 100.0):
                gains = {"kp": 2500.0, "kd_approach": kd, "approach_threshold": threshold}
                show(f"kd_approach={kd:g} eps_th={threshold:g} m", score("JS10/Polishing-v0", {}, gains, n), names)
        print("Polishing impact-triggered Kd (kp = 1600): rule = lowest rebound peak")
        for kd in (20.0, 60.0, 100.0):
            show(f"kd_contact={kd:g}", score("JS10/Polishing-v0", {}, {"kp": 1600.0, "kd_contact": kd}, n), names)
    print(f"done in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
