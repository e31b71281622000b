"""Gain sweep behind the thesis baselines' gains (baselines/thesis.py), on tuning seeds.

The thesis prints no gains, so each baseline's gains are chosen here the way a control engineer
would tune the controller on the real cell: a small grid, a few randomized episodes each, on
seeds (2_000_000 + i) that neither training (0..) nor scoring (1_000_000 + i) uses. The rule per
task is printed with the table; the chosen values are the ones written in baselines/thesis.py.

Run: python benchmarks/tune_baselines.py [--episodes 3] [--only freemotion singular obstacle polishing printed readings]

``printed`` sweeps the gains of the variants that run a law as the thesis prints it (the
``*-printed``, ``*-quadratic``, ``*-two-sided`` and ``*-thesis-psps`` variants), by the same rule
as the variant they sit next to. ``readings`` sweeps those of the second readings of a printed
symbol (``polishing-eq4.19-parabolic``, ``obstacle-on-tool-inertia``, ``obstacle-on-thesis-literal``),
by the same rules.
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
    parser.add_argument("--only", nargs="*", default=["freemotion", "singular", "obstacle", "polishing", "printed", "readings"])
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
    if "printed" in args.only:
        printed_laws(n)
    if "readings" in args.only:
        second_readings(n)
    print(f"done in {time.perf_counter() - t0:.0f} s")


def second_readings(n: int) -> None:
    """The sweeps of the second readings: eq. 4.19's parabolic profile (by the quadratic one's rule),
    eq. 4.6 with the tool's Lambda(X) on the segment PSPs (by obstacle-on's rule for k_o) and on the
    thesis's PSPs (by obstacle-on-thesis-psps' rule and grid)."""
    names = ("impact_peak_N", "time_to_contact_s", "force_rmse_N", "path_rmse_mm", "contact_lost_fraction", "terminated")
    print(f"Polishing, eq. 4.19 parabolic, Kd and eps_th (kp = 2500, {max(n, 5)} episodes): rule = lowest impact peak with time to contact <= 3 s")
    for threshold in (0.02, 0.05, 0.1, 0.2):
        for kd in (40.0, 60.0, 80.0, 100.0):
            gains = {"kp": 2500.0, "kd_approach": kd, "approach_threshold": threshold}
            show(f"kd_approach={kd:g} eps_th={threshold:g} m", score("JS10/Polishing-v0", {"approach_damping_profile": "parabolic"}, gains, max(n, 5)), names)
    names = ("position_rmse_mm", "min_clearance_mm", "collision_count", "terminated")
    print(f"ObstacleCircling, eq. 4.6 with the tool's Lambda(X), k_o (kp = 2500, {max(n, 10)} episodes):")
    print("  rule = no collision and no early end, then lowest RMSE")
    for gain in (1e-3, 2e-3, 5e-3, 1e-2):
        kwargs = {"obstacle_inertia": "tool", "obstacle_gain": gain}
        show(f"obstacle_gain={gain:g}", score("JS10/ObstacleCircling-v0", kwargs, {"kp": 2500.0}, max(n, 10)), names)
    print(f"ObstacleCircling, eq. 4.5-4.6 as printed (the thesis's PSPs, the tool's Lambda(X)), kp = 2500, {max(n, 10)} episodes:")
    print("  rule = no collision and no early end, then lowest RMSE")
    for influence in (0.15, 0.3, 0.45, 0.6):
        for gain in (2e-3, 1e-2, 5e-2, 2e-1, 1.0, 5.0):
            kwargs = {"obstacle_points": "thesis", "obstacle_inertia": "tool", "obstacle_gain": gain, "obstacle_influence": influence}
            show(f"obstacle_gain={gain:g} influence={influence:g} m", score("JS10/ObstacleCircling-v0", kwargs, {"kp": 2500.0}, max(n, 10)), names)


def printed_laws(n: int) -> None:
    """The sweeps of the printed-law variants (each by its neighbour's rule)."""
    names = ("settled", "settling_time_s", "peak_torque_Nm", "residual_speed_mm_s", "final_error_mm")
    print(f"SingularApproach, eq. 4.4 two-sided (singular-escape's laws otherwise), {max(n, 10)} episodes: rule = settles in every episode, then fastest")
    base = BASELINES["singular-escape"].env_kwargs["osc"]
    for gain in (5.0, 20.0, 50.0, 100.0, 200.0):
        osc = {**base, "singularity_gain": gain, "singularity_potential": "two_sided"}
        show(f"singularity_gain={gain:g}", score("JS10/SingularApproach-v0", {"osc": osc}, {"kp": 400.0}, max(n, 10)), names)
    names = ("position_rmse_mm", "min_clearance_mm", "collision_count", "terminated")
    print(f"ObstacleCircling, the thesis's PSPs (eq. 4.5), kp = 2500, {max(n, 10)} episodes: rule = no collision and no early end, then lowest RMSE")
    for influence in (0.15, 0.3, 0.45, 0.6):
        for gain in (2e-3, 1e-2, 5e-2, 2e-1, 1.0, 5.0):
            kwargs = {"obstacle_points": "thesis", "obstacle_gain": gain, "obstacle_influence": influence}
            show(f"obstacle_gain={gain:g} influence={influence:g} m", score("JS10/ObstacleCircling-v0", kwargs, {"kp": 2500.0}, max(n, 10)), names)
    names = ("impact_peak_N", "time_to_contact_s", "force_rmse_N", "path_rmse_mm", "contact_lost_fraction", "terminated")
    for label, kwargs in (("eq. 4.18-4.19 on every axis", {"approach_damping_axes": "all"}), ("eq. 4.19 quadratic", {"approach_damping_profile": "quadratic"})):
        print(f"Polishing, {label}, Kd and eps_th (kp = 2500, {max(n, 5)} episodes): rule = lowest impact peak with time to contact <= 3 s")
        for threshold in (0.02, 0.05, 0.1, 0.2):
            for kd in (40.0, 60.0, 80.0, 100.0):
                gains = {"kp": 2500.0, "kd_approach": kd, "approach_threshold": threshold}
                show(f"kd_approach={kd:g} eps_th={threshold:g} m", score("JS10/Polishing-v0", kwargs, gains, max(n, 5)), names)
    print(f"Polishing, eq. 4.16 as printed (k_pf 1/kg, k_if 1/(kg s)), eq. 4.19 Kd 100 eps_th 0.05 m, {max(n, 5)} episodes:")
    print("  rule = lowest force RMSE with time to contact <= 3 s and no early end")
    gains = BASELINES["polishing-eq4.19"].gains
    for kp in (0.1, 0.2, 0.25, 0.3, 0.5, 1.0):
        for ki in (0.0, 3.0, 10.0, 30.0):
            osc = {"force_law": "printed", "force_kp": kp, "force_ki": ki}
            show(f"force_kp={kp:g} force_ki={ki:g}", score("JS10/Polishing-v0", {"osc": osc}, gains, max(n, 5)), names)


if __name__ == "__main__":
    main()
