"""The thesis's figures (chapter 5), redrawn from our runs: ``js10 plot`` redraws every figure
from the traces (``<results>/traces/<variant>.npz``) and records (``<results>/results.json``)
that ``js10 bench`` saved. A figure whose traces are missing is skipped with a message::

    js10 plot                              # results/ -> results/*.png
    js10 plot --results results --out figs
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from js10_env.evaluation import PRIMARY_METRICS, EvalResult, jsonable, load_records

Trace = Mapping[str, np.ndarray]
Log = Callable[[str], None]

CONTACT_THRESHOLD_N = 0.5
"""True normal force that counts as contact (the Polishing task's threshold)."""

_META_KEY = "_meta_json"


# ---------------------------------------------------------------------------- trace files
def save_trace(path: str | Path, trace: Trace, meta: Mapping[str, Any] | None = None) -> Path:
    """Save one trace dict (and JSON metadata) as a compressed .npz."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    arrays = {k: np.asarray(v) for k, v in trace.items()}
    arrays[_META_KEY] = np.array(json.dumps(jsonable(dict(meta or {}))))
    np.savez_compressed(p, **arrays)
    return p


def load_trace(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(trace dict, metadata) from a file written by :func:`save_trace`."""
    with np.load(Path(path), allow_pickle=False) as z:
        trace = {k: z[k] for k in z.files if k != _META_KEY}
        meta = json.loads(str(z[_META_KEY])) if _META_KEY in z.files else {}
    return trace, meta


def load_traces(results_dir: str | Path, log: Log = print) -> dict[str, dict[str, np.ndarray]]:
    """Every ``<results_dir>/traces/<variant>.npz`` as {variant: trace} (unreadable files skipped)."""
    folder = Path(results_dir) / "traces"
    out: dict[str, dict[str, np.ndarray]] = {}
    for f in sorted(folder.glob("*.npz")):
        try:
            out[f.stem] = load_trace(f)[0]
        except (OSError, ValueError) as exc:
            log(f"skipping trace {f}: {exc}")
    return out


# ---------------------------------------------------------------------------- helpers
def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _need(traces: Mapping[str, Trace], names: Sequence[str], figure: str, log: Log, keys: Sequence[str] = ()) -> list[str] | None:
    """The names present (with ``keys``); None (and a message) if none is."""
    have = [n for n in names if n in traces and all(k in traces[n] for k in keys)]
    missing = [n for n in names if n not in have]
    if not have:
        log(f"skipping {figure}: no trace of {', '.join(names)}")
        return None
    if missing:
        log(f"{figure}: no trace of {', '.join(missing)}, drawn without")
    return have


def _save(fig: Any, out: Path, name: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def first_contact_time(trace: Trace, threshold: float = CONTACT_THRESHOLD_N) -> float:
    """First time the true normal force exceeds ``threshold`` (s), NaN if never."""
    f = np.asarray(trace["normal_force_N"])
    idx = np.flatnonzero(f > threshold)
    return float(np.asarray(trace["time"])[idx[0]]) if idx.size else math.nan


# ---------------------------------------------------------------------------- figures
def fig_freemotion_3dof(traces: Mapping[str, Trace], out: Path, log: Log = print) -> Path | None:
    """Fig. 5.2-5.5: desired and actual x, y, z over time, and the position error (3-DOF)."""
    if _need(traces, ["freemotion-3dof"], "FreeMotion 3-DOF (Fig. 5.2-5.5)", log, ("time", "position", "reference")) is None:
        return None
    tr = traces["freemotion-3dof"]
    plt = _plt()
    t = tr["time"]
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for i, ax in enumerate(axes[:3]):
        ax.plot(t, tr["reference"][:, i], "k--", lw=1.2, label="desired")
        ax.plot(t, tr["position"][:, i], "C0", lw=1.0, label="actual")
        ax.set_ylabel(f"{'xyz'[i]} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    err = tr["position_error_mm"] if "position_error_mm" in tr else 1e3 * np.linalg.norm(tr["position"] - tr["reference"], axis=1)
    axes[3].plot(t, err, "C3", lw=1.0)
    axes[3].set_ylabel("position error (mm)")
    axes[3].set_xlabel("time (s)")
    axes[3].grid(alpha=0.3)
    fig.suptitle("Thesis Fig. 5.2-5.5: free motion, 3-DOF task, circle r = 0.2 m (thesis setting)")
    fig.tight_layout()
    return _save(fig, out, "fig5.2-5.5_freemotion_3dof.png")


def fig_freemotion_3_vs_6(traces: Mapping[str, Trace], out: Path, log: Log = print) -> Path | None:
    """Fig. 5.7: position error of the 3-axis against the 6-axis task over time."""
    have = _need(traces, ["freemotion-3dof", "freemotion-6dof"], "FreeMotion 3 vs 6 axes (Fig. 5.7)", log, ("time", "position_error_mm"))
    if have is None:
        return None
    plt = _plt()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name in have:
        tr = traces[name]
        label = "3-axis task (r = 0.2 m)" if name.endswith("3dof") else "6-axis task (r = 0.3 m)"
        ax.plot(tr["time"], tr["position_error_mm"], lw=1.0, label=label)
        if "orientation_error_deg" in tr and name.endswith("6dof"):
            ax2.plot(tr["time"], tr["orientation_error_deg"], "C1", lw=1.0, label="6-axis task")
    ax.set_ylabel("position error (mm)")
    ax.legend()
    ax.grid(alpha=0.3)
    ax2.set_ylabel("orientation error (deg)")
    ax2.set_xlabel("time (s)")
    ax2.legend()
    ax2.grid(alpha=0.3)
    fig.suptitle("Thesis Fig. 5.7: position error, 3-axis vs 6-axis task (thesis setting)")
    fig.tight_layout()
    return _save(fig, out, "fig5.7_freemotion_3_vs_6_axes.png")


_SINGULAR = {"singular-plain": "motion law only", "singular-dissipation": "eq. 4.3 dissipation only", "singular-escape": "eq. 4.3-4.4 escape"}


def fig_singular(traces: Mapping[str, Trace], out: Path, log: Log = print) -> Path | None:
    """Fig. 5.8-5.14: with and without the singularity escape: flange distance to target, joint
    angles (wrist drift), joint torques and the smallest singular value of J_v."""
    have = _need(traces, list(_SINGULAR), "SingularApproach (Fig. 5.8-5.14)", log, ("time", "q", "torque_Nm"))
    if have is None:
        return None
    plt = _plt()
    fig, axes = plt.subplots(4, len(have), figsize=(5.2 * len(have), 11), sharex=True, sharey="row", squeeze=False)
    for c, name in enumerate(have):
        tr = traces[name]
        t = tr["time"]
        dist = tr["position_error_mm"] if "position_error_mm" in tr else 1e3 * np.linalg.norm(tr["position"] - tr["reference"], axis=1)
        ax = axes[0, c]
        ax.semilogy(t, np.maximum(dist, 1e-3), "C0")
        ax.axhline(5.0, color="k", ls=":", lw=1, label="5 mm settling band")
        ax.set_title(f"{name}: {_SINGULAR[name]}", fontsize=10)
        ax.legend(loc="upper right", fontsize=8)
        ax = axes[1, c]
        q = np.degrees(tr["q"])
        for j in range(6):
            ax.plot(t, q[:, j], lw=1.6 if j >= 3 else 0.9, ls="-" if j >= 3 else "--", label=f"q{j + 1}")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
        ax = axes[2, c]
        for j in range(6):
            ax.plot(t, tr["torque_Nm"][:, j], lw=0.9, label=f"τ{j + 1}")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
        ax = axes[3, c]
        if "min_singular_value" in tr and "policy_time" in tr:
            ax.plot(tr["policy_time"], tr["min_singular_value"], "C4.-", ms=2)
        ax.set_xlabel("time (s)")
        for r in range(4):
            axes[r, c].grid(alpha=0.3)
    axes[0, 0].set_ylabel("flange distance to target (mm)")
    axes[1, 0].set_ylabel("joint angle (deg)\n(wrist q4-q6 solid)")
    axes[2, 0].set_ylabel("joint torque (N m)")
    axes[3, 0].set_ylabel("min singular value of J_v (m)")
    fig.suptitle("Thesis Fig. 5.8-5.14: step to the near-singular target, without and with the escape (thesis setting)")
    fig.tight_layout()
    return _save(fig, out, "fig5.8-5.14_singular_approach.png")


def fig_obstacle(traces: Mapping[str, Trace], out: Path, log: Log = print) -> Path | None:
    """Fig. 5.15-5.16: clearance to the sphere and tracking error, avoidance off and on."""
    have = _need(traces, ["obstacle-off", "obstacle-on"], "ObstacleCircling (Fig. 5.15-5.16)", log, ("policy_time", "clearance_mm"))
    if have is None:
        return None
    plt = _plt()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    labels = {"obstacle-off": "avoidance off (Fig. 5.15)", "obstacle-on": "potential field on (Fig. 5.16)"}
    styles = {"obstacle-off": ("C0", "-"), "obstacle-on": ("C1", "--")}  # dashed on top: overlapping curves stay visible
    for name in have:
        tr = traces[name]
        color, ls = styles[name]
        ax.plot(tr["policy_time"], tr["clearance_mm"], color=color, ls=ls, lw=1.4, label=labels[name])
        if "position_error_mm" in tr:
            ax2.plot(tr["time"], tr["position_error_mm"], color=color, ls=ls, lw=1.2, label=labels[name])
    ax.axhline(0.0, color="k", lw=1)
    ax.set_ylabel("arm clearance to the sphere (mm)")
    ax.legend()
    ax.grid(alpha=0.3)
    ax2.set_ylabel("tool position error (mm)")
    ax2.set_xlabel("time (s)")
    ax2.legend()
    ax2.grid(alpha=0.3)
    fig.suptitle("Thesis Fig. 5.15-5.16: circling beside a sphere, without and with link potential fields")
    fig.tight_layout()
    return _save(fig, out, "fig5.15-5.16_obstacle_circling.png")


def fig_polishing(traces: Mapping[str, Trace], out: Path, log: Log = print, force_setpoint: float = -5.0) -> Path | None:
    """Fig. 5.20-5.23: normal force and z over time, and the x-y path (eq. 4.19 variant)."""
    name = "polishing-eq4.19"
    if _need(traces, [name], "Polishing (Fig. 5.20-5.23)", log, ("time", "normal_force_N", "position", "reference")) is None:
        return None
    tr = traces[name]
    plt = _plt()
    t = tr["time"]
    tc = first_contact_time(tr)
    fig = plt.figure(figsize=(12, 8))
    ax = fig.add_subplot(2, 2, 1)
    if "ft_force_z_N" in tr:
        ax.plot(t, -tr["ft_force_z_N"], "C0", lw=0.6, alpha=0.5, label="-F/T z (measured, tared)")
    ax.plot(t, tr["normal_force_N"], "C3", lw=0.9, label="true normal force")
    ax.axhline(abs(force_setpoint), color="k", ls="--", lw=1, label=f"set-point {abs(force_setpoint):g} N")
    ax.set_ylabel("normal force (N)")
    ax.set_xlabel("time (s)")
    ax.set_title("Fig. 5.20-5.21: normal force")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(2, 2, 3)
    # the reference's z is the surface height (z itself is force-controlled)
    ax.plot(t, 1e3 * (tr["position"][:, 2] - tr["reference"][:, 2]), "C0", lw=1.0, label="tool tip above the surface")
    ax.axhline(0.0, color="k", ls="--", lw=1.0, label="surface")
    if math.isfinite(tc):
        ax.axvline(tc, color="C3", ls=":", lw=1, label=f"first contact {tc:.2f} s")
    ax.set_yscale("symlog", linthresh=1.0)
    lowest = float(np.min(1e3 * (tr["position"][:, 2] - tr["reference"][:, 2])))
    ax.set_ylim(bottom=min(-0.5, 1.5 * lowest))
    ax.set_ylabel("z - surface (mm, log beyond ±1 mm)")
    ax.set_xlabel("time (s)")
    ax.set_title("Fig. 5.22: approach and contact height")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(1, 2, 2)
    contact = t >= tc if math.isfinite(tc) else np.zeros_like(t, dtype=bool)
    ax.plot(tr["reference"][:, 0], tr["reference"][:, 1], "k--", lw=1.0, label="desired path")
    ax.plot(tr["position"][~contact, 0], tr["position"][~contact, 1], color="0.6", lw=0.8, label="approach")
    ax.plot(tr["position"][contact, 0], tr["position"][contact, 1], "C0", lw=1.0, label="in contact")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Fig. 5.23: path on the surface (x-y)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle("Thesis Fig. 5.20-5.23: polishing under -5 N with the eq. 4.19 approach damping (thesis setting)")
    fig.tight_layout()
    return _save(fig, out, "fig5.20-5.23_polishing.png")


_DAMPING = {
    "polishing-no-damping": "no damping (case 1)",
    "polishing-impact-damping": "damping after impact (case 2, eq. 4.18)",
    "polishing-eq4.19": "eq. 4.19 approach damping (case 3)",
}


def fig_impact(traces: Mapping[str, Trace], out: Path, log: Log = print, window: tuple[float, float] = (-0.05, 0.4)) -> Path | None:
    """Fig. 5.17-5.19: contact force at impact for the three damping variants, time aligned to
    first contact, time to contact in the legend."""
    have = _need(traces, list(_DAMPING), "impact (Fig. 5.17-5.19)", log, ("time", "normal_force_N"))
    if have is None:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    for name in have:
        tr = traces[name]
        tc = first_contact_time(tr)
        if not math.isfinite(tc):
            log(f"impact (Fig. 5.17-5.19): {name} never touches the workpiece, drawn without")
            continue
        rel = tr["time"] - tc
        sel = (rel >= window[0]) & (rel <= window[1])
        peak = float(np.max(tr["normal_force_N"][sel])) if sel.any() else math.nan
        ax.plot(rel[sel], tr["normal_force_N"][sel], lw=1.1, label=f"{_DAMPING[name]}: contact at {tc:.2f} s, peak {peak:.0f} N")
    ax.set_xlabel("time since first contact (s)")
    ax.set_ylabel("normal contact force (N)")
    ax.set_title("Thesis Fig. 5.17-5.19: impact force for the three approach-damping cases (thesis setting)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, out, "fig5.17-5.19_impact.png")


def _short_label(policy: str) -> str:
    """``baseline:x`` -> ``x``; ``.../<EnvName>/<name>.zip`` -> ``<EnvName>/<name>``."""
    if policy.startswith("baseline:"):
        return policy.removeprefix("baseline:")
    p = Path(policy)
    return f"{p.parent.name}/{p.stem}" if p.suffix == ".zip" else policy


def fig_primary_bars(records: Sequence[EvalResult], out: Path, log: Log = print) -> Path | None:
    """Bar chart of each task's primary metrics per policy, with CI95 error bars."""
    from js10_env.registration import ENV_IDS

    envs = [e for e in ENV_IDS if any(r.env_id == e for r in records)]
    if not envs:
        log("skipping the primary-metric bars: no results")
        return None
    plt = _plt()
    ncol = max(len(PRIMARY_METRICS.get(e, ())) for e in envs)
    fig, axes = plt.subplots(len(envs), ncol, figsize=(3.6 * ncol, 3.3 * len(envs)), squeeze=False)
    for r_i, env_id in enumerate(envs):
        recs = [r for r in records if r.env_id == env_id]
        names = [_short_label(r.policy) for r in recs]
        metrics = PRIMARY_METRICS.get(env_id, ())
        for c in range(ncol):
            ax = axes[r_i, c]
            if c >= len(metrics):
                ax.axis("off")
                continue
            m = metrics[c]
            stats = [r.metrics.get(m, {}) for r in recs]
            mean = np.array([s.get("mean", math.nan) for s in stats], dtype=float)
            lo = np.array([s.get("ci95_low", math.nan) for s in stats], dtype=float)
            hi = np.array([s.get("ci95_high", math.nan) for s in stats], dtype=float)
            err = np.nan_to_num(np.vstack([mean - lo, hi - mean]), nan=0.0)
            x = np.arange(len(recs))
            ax.bar(x, np.nan_to_num(mean, nan=0.0), yerr=err, capsize=3, color=[f"C{i % 10}" for i in x])
            for i in np.flatnonzero(np.isnan(mean)):
                ax.text(i, 0, "n/a", ha="center", va="bottom", fontsize=7)
            if not np.any(np.nan_to_num(mean)) and not np.any(err):
                ax.set_ylim(0.0, 1.0)  # all zero (e.g. no collisions): a readable axis
            ax.set_xticks(x)
            ax.set_xticklabels(names, rotation=30, ha="right", fontsize=7)
            ax.set_ylabel(m, fontsize=8)
            ax.set_title(f"{env_id.removeprefix('JS10/')}: {m}", fontsize=9)
            ax.grid(alpha=0.3, axis="y")
    n_eps = sorted({r.episodes for r in records})
    fig.suptitle(f"Primary metrics per task, mean and 95 % CI over {'/'.join(map(str, n_eps))} episodes")
    fig.tight_layout()
    return _save(fig, out, "primary_metrics.png")


FIGURES: tuple[Callable[..., Path | None], ...] = (fig_freemotion_3dof, fig_freemotion_3_vs_6, fig_singular, fig_obstacle, fig_polishing, fig_impact)
"""Trace figures, each ``fn(traces, out, log)``."""
FIGURE_FILES: tuple[str, ...] = (
    "fig5.2-5.5_freemotion_3dof.png", "fig5.7_freemotion_3_vs_6_axes.png", "fig5.8-5.14_singular_approach.png",
    "fig5.15-5.16_obstacle_circling.png", "fig5.20-5.23_polishing.png", "fig5.17-5.19_impact.png", "primary_metrics.png",
)  # fmt: skip
"""The PNGs :func:`draw_figures` writes, in its order (``js10 bench --rewrite`` lists them so)."""


def draw_figures(traces: Mapping[str, Trace], records: Sequence[EvalResult], out: str | Path, log: Log = print) -> list[Path]:
    """Every figure that the given traces and records allow; returns the PNG paths."""
    out = Path(out)
    paths = [fn(traces, out, log) for fn in FIGURES]
    paths.append(fig_primary_bars(records, out, log) if records else None)
    if not records:
        log("skipping the primary-metric bars: no results.json")
    return [p for p in paths if p is not None]


def make_all_figures(results_dir: str | Path, out: str | Path | None = None, log: Log = print) -> list[Path]:
    """Load ``<results_dir>/traces`` and ``results.json`` and draw every figure into ``out``."""
    results_dir = Path(results_dir)
    traces = load_traces(results_dir, log)
    if not traces:
        log(f"no traces in {results_dir / 'traces'}")
    rpath = results_dir / "results.json"
    records = [r for r in load_records(rpath) if not r.split] if rpath.is_file() else []  # the v0 rows (splits have their tables)
    return draw_figures(traces, records, out if out is not None else results_dir, log)


def add_plot_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``js10 plot``."""
    p.add_argument("--results", type=Path, default=Path("results"), help="folder written by js10 bench (default results/)")
    p.add_argument("--out", type=Path, default=None, help="where the PNGs go (default: the results folder)")
    p.set_defaults(handler=plot_main)


def plot_main(args: argparse.Namespace) -> int:
    """``js10 plot``."""
    if not args.results.is_dir():
        print(f"js10 plot: error: --results {str(args.results)!r} is not a folder (run js10 bench first)", file=sys.stderr)
        return 2
    paths = make_all_figures(args.results, args.out, log=lambda s: print(s, file=sys.stderr))
    for p in paths:
        print(p)
    return 0 if paths else 1
