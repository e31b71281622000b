"""Learned agents for the JS10 environments: Stable-Baselines3 training in :mod:`agents.train`
(the ``js10 train`` subcommand), hyperparameters per env id in ``agents/hyperparams/<algo>.yml``.

Nothing is imported here, so that ``import agents`` stays light; use
``from agents.train import train, load_model, ALGOS``.
"""
