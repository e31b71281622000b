"""Learned agents for the JS10 environments: Stable-Baselines3 training in
:mod:`js10_env.agents.train` (the ``js10 train`` subcommand), hyperparameters per env id in
``hyperparams/<algo>.yml`` and the shipped policies in ``policies/`` (by name through
:mod:`js10_env.shipped`).

The repo keeps this folder at its top level (``agents/``); it installs as ``js10_env.agents``
(package-dir mapping in pyproject.toml), so nothing named ``agents`` lands in site-packages.
Nothing is imported here, so that ``import js10_env.agents`` stays light; use
``from js10_env.agents.train import train, load_model, ALGOS``.
"""
