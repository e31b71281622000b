"""js10_env: operational-space control of a Kawasaki JS-10 arm as Gymnasium benchmarks.

Where things are: the arm description (MJCF generator) in :mod:`js10_env.arm`; the analytic
Pinocchio model in :mod:`js10_env.model`; Lambda, mu, p and every control law of the thesis in
:mod:`js10_env.control.osc`; the MuJoCo plant in :mod:`js10_env.plant`; tasks in
:mod:`js10_env.tasks`; the environment class in :mod:`js10_env.env`.
"""

from js10_env.registration import ENV_IDS, register_envs

register_envs()

__all__ = ["ENV_IDS", "register_envs"]
__version__ = "0.1.0"
