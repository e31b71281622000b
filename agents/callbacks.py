"""The SB3 callbacks of ``js10 train`` (:func:`js10_env.agents.train.train`): episode metrics in the
log, the evaluation curve in ``eval_curve.csv``, and checkpoints that carry the run's identity entry.

Imported when a run starts (it imports Stable-Baselines3).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

from js10_env.agents.train import _sigint_deferred, _stamp


def _std(values: Sequence[float]) -> float:
    """The population standard deviation of ``values``."""
    mean = sum(values) / len(values)
    return math.sqrt(sum((v - mean) ** 2 for v in values) / len(values))


def _floats(metrics: Mapping[str, Any]) -> dict[str, float]:
    """The entries of ``metrics`` that are numbers, as floats."""
    out: dict[str, float] = {}
    for k, v in metrics.items():
        try:
            out[k] = float(v)
        except (TypeError, ValueError):
            continue
    return out


class EpisodeMetricsCallback(BaseCallback):
    """Logs the mean of each training episode's ``info["episode_metrics"]`` as ``metrics/<name>``."""

    def _on_step(self) -> bool:
        for info, done in zip(self.locals.get("infos", ()), self.locals.get("dones", ()), strict=False):
            if done and isinstance(info.get("episode_metrics"), Mapping):
                for k, v in _floats(info["episode_metrics"]).items():
                    self.logger.record_mean(f"metrics/{k}", v)
        return True


class CurveEvalCallback(EvalCallback):
    """EvalCallback that also logs ``eval/<metric>`` means and writes ``eval_curve.csv``."""

    def __init__(self, *args: Any, csv_path: Path, identity: Mapping[str, Any] | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.identity = identity
        """Written into best_model.zip each time it is saved."""
        self.csv_path = Path(csv_path)
        self.rows: list[dict[str, float]] = []
        self._metrics: list[dict[str, float]] = []

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        info = locals_["info"]
        if locals_["done"] and isinstance(info.get("episode_metrics"), Mapping):
            metrics = _floats(info["episode_metrics"])
            self._metrics.append(metrics)
            for k, v in metrics.items():
                self.logger.record_mean(f"eval/{k}", v)

    def _on_step(self) -> bool:
        n_before = len(self.evaluations_timesteps)
        best_before = self.best_mean_reward
        self._metrics = []
        result = super()._on_step()
        if self.best_mean_reward != best_before and self.best_model_save_path is not None:
            with _sigint_deferred():
                _stamp(Path(self.best_model_save_path) / "best_model.zip", self.identity)
        if len(self.evaluations_timesteps) > n_before:
            rewards = self.evaluations_results[-1]
            lengths = self.evaluations_length[-1]
            row: dict[str, float] = {
                "timesteps": int(self.evaluations_timesteps[-1]),
                "mean_reward": float(sum(rewards) / len(rewards)),
                "std_reward": float(_std(rewards)),
                "mean_ep_length": float(sum(lengths) / len(lengths)),
            }
            if self._is_success_buffer:
                row["success_rate"] = float(sum(map(float, self._is_success_buffer)) / len(self._is_success_buffer))
            keys = sorted({k for m in self._metrics for k in m})
            for k in keys:
                vals = [m[k] for m in self._metrics if k in m]
                row[f"mean_{k}"] = float(sum(vals) / len(vals))
            self.rows.append(row)
            self.write_csv()
        return result

    def restore(self, run_dir: Path, until: int) -> None:
        """Go on from the run's own evaluations up to ``until`` timesteps (a resume in the run
        folder): evaluations.npz, eval_curve.csv and the best mean reward; later ones (after
        the checkpoint) are dropped."""
        import numpy as np

        npz = run_dir / "evaluations.npz"
        if npz.is_file():
            with np.load(npz) as saved:
                keep = [i for i, t in enumerate(saved["timesteps"]) if int(t) <= until]
                self.evaluations_timesteps = [int(saved["timesteps"][i]) for i in keep]
                self.evaluations_results = [[float(x) for x in saved["results"][i]] for i in keep]
                self.evaluations_length = [[int(x) for x in saved["ep_lengths"][i]] for i in keep]
                if "successes" in saved.files:
                    self.evaluations_successes = [[bool(x) for x in saved["successes"][i]] for i in keep if i < len(saved["successes"])]
            if self.evaluations_results:
                self.best_mean_reward = max(sum(r) / len(r) for r in self.evaluations_results)
        if self.csv_path.is_file():
            with open(self.csv_path, newline="") as fh:
                self.rows = [row for row in csv.DictReader(fh) if float(row.get("timesteps") or 0) <= until]

    def write_csv(self) -> None:
        fields: list[str] = []
        for row in self.rows:
            fields.extend(k for k in row if k not in fields)
        with open(self.csv_path, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=fields, restval="")
            writer.writeheader()
            writer.writerows(self.rows)


class LatestBufferCheckpointCallback(CheckpointCallback):
    """CheckpointCallback that keeps only the latest checkpoint's replay buffer (each is ~100 MB),
    writes the identity entry into each checkpoint and holds Ctrl-C while it saves."""

    identity: Mapping[str, Any] | None = None

    def _on_step(self) -> bool:
        saving = self.n_calls % self.save_freq == 0
        with _sigint_deferred():  # no half-written checkpoint on Ctrl-C
            result = super()._on_step()
            if saving:
                _stamp(self._checkpoint_path(extension="zip"), self.identity)
        if saving and self.save_replay_buffer:
            latest = Path(self._checkpoint_path("replay_buffer_", extension="pkl"))
            for old in Path(self.save_path).glob(f"{self.name_prefix}_replay_buffer_*_steps.pkl"):
                if old != latest:
                    old.unlink(missing_ok=True)
        return result
