"""Which plant effect makes Polishing hard? The tuned eq. 4.19 baseline (``polishing-eq4.19``) on
JS10/Polishing-v1 with one unmodelled effect at a time (each a fixed ``PlantParameters``, the rest
nominal), at the range ends of ``PlantRanges``: impact peak, time to contact, force RMSE, path RMSE.

Run: python benchmarks/polishing_plant_effects.py [--episodes 3]
"""

from __future__ import annotations

import argparse
import warnings

from js10_env.evaluation import evaluate
from js10_env.randomization import PlantParameters


def cases() -> dict[str, PlantParameters]:
    n = PlantParameters()

    def scaled(f: float) -> PlantParameters:
        return PlantParameters(joint_damping=tuple(f * v for v in n.joint_damping), joint_friction=tuple(f * v for v in n.joint_friction))

    return {
        "nominal": n,
        "friction_2x": scaled(2.0),
        "friction_0.5x": scaled(0.5),
        "payload_0.5_offset": PlantParameters(payload_mass=0.5, payload_offset=(0.02, 0.02, 0.01)),
        "ft_noise_0.3": PlantParameters(ft_force_noise=0.3, ft_torque_noise=0.015),
        "ft_drift_max": PlantParameters(ft_bias_drift=(0.02, 0.02, 0.02, 0.001, 0.001, 0.001)),
        "surface_4ms": PlantParameters(surface_timeconst=0.004),
        "surface_8ms": PlantParameters(surface_timeconst=0.008),
        "mu_0.2": PlantParameters(surface_friction=0.2),
        "mu_0.45": PlantParameters(surface_friction=0.45),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=3)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    print(f"{'plant':20s} {'impact N':>9s} {'contact s':>9s} {'force RMSE N':>12s} {'path mm':>8s}")
    for name, plant in cases().items():
        m = evaluate("JS10/Polishing-v1", "baseline:polishing-eq4.19", episodes=args.episodes, env_kwargs={"plant": plant}).metrics
        impact, contact = m["impact_peak_N"]["mean"], m["time_to_contact_s"]["mean"]
        print(f"{name:20s} {impact:9.1f} {contact:9.2f} {m['force_rmse_N']['mean']:12.2f} {m['path_rmse_mm']['mean']:8.3f}")


if __name__ == "__main__":
    main()
