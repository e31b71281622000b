"""Soak: many random-action env steps per task, uniform and bang-bang (every action at +-1), and
what went wrong: non-finite observations or rewards, exceptions, the termination causes, and the
process's memory (resident set) at the start, the middle and the end.

Run: python benchmarks/soak.py [--steps 1000000] [--env ID ...] [--seed 0] [--shipped-kwargs] [--markdown] [--jsonl FILE]
(``--shipped-kwargs``: each id with the env kwargs of its shipped ``ppo_seed0`` policy, e.g. the -v1 servos,
instead of the defaults)
(``--steps`` per env id and action mode; the default env ids are every -v0 and -v1 id; ``--jsonl`` appends
each row to FILE as soon as it is done, so a long run's finished rows survive an interruption, and
``--from-jsonl FILE`` prints the Markdown table of a saved run.)
"""

from __future__ import annotations

import argparse
import collections
import datetime
import json
import os
import time
import warnings

import gymnasium as gym
import numpy as np

import js10_env
from js10_env.errors import Js10Error


def rss_mib() -> float:
    """Resident set size of this process (MiB), from /proc."""
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def soak(env_id: str, steps: int, mode: str, seed: int, env_kwargs: dict[str, object] | None = None) -> dict[str, object]:
    """``steps`` env steps of ``env_id`` (made with ``env_kwargs``) under ``mode`` actions (``uniform`` or ``bang_bang``)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make(env_id, **(env_kwargs or {}))
    rng = np.random.default_rng(seed)
    shape = env.action_space.shape
    causes: collections.Counter[str] = collections.Counter()
    bad_obs = bad_reward = exceptions = episodes = 0
    memory = [rss_mib()]
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for i in range(steps):
        action = rng.uniform(-1.0, 1.0, shape) if mode == "uniform" else np.where(rng.random(shape) < 0.5, -1.0, 1.0)
        try:
            obs, reward, terminated, truncated, info = env.step(action)
        except (Js10Error, ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            exceptions += 1
            causes[f"exception {type(exc).__name__}"] += 1
            env.reset()
            continue
        bad_obs += int(not np.isfinite(obs).all())
        bad_reward += int(not np.isfinite(reward))
        if terminated or truncated:
            episodes += 1
            causes[info.get("termination", "truncated (time limit)")] += 1
            env.reset()
        if i == steps // 2:
            memory.append(rss_mib())
    memory.append(rss_mib())
    env.close()
    return {
        "env_id": env_id, "mode": mode, "steps": steps, "episodes": episodes, "non_finite_obs": bad_obs, "non_finite_reward": bad_reward,
        "exceptions": exceptions, "causes": dict(causes), "rss_mib": memory, "steps_per_s": steps / (time.perf_counter() - t0),
    }  # fmt: skip


def markdown(rows: list[dict[str, object]], command: str) -> str:
    """The README/docs table of soak rows, headed by the command, the date and the core count."""
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"`{command}` ({stamp}, {os.cpu_count()} cores)", "",
        "| env id | actions | env steps | episodes | non-finite obs / reward | exceptions | terminations | RSS MiB start / mid / end | env steps/s |",
        "|---|---|---:|---:|---:|---:|---|---|---:|",
    ]  # fmt: skip
    for r in rows:
        causes = ", ".join(f"{k} {v}" for k, v in sorted(r["causes"].items(), key=lambda kv: -kv[1]))  # type: ignore[union-attr]
        memory = " / ".join(f"{m:.0f}" for m in r["rss_mib"])  # type: ignore[union-attr]
        lines.append(
            f"| {r['env_id']} | {r['mode']} | {r['steps']} | {r['episodes']} | {r['non_finite_obs']} / {r['non_finite_reward']} | "
            f"{r['exceptions']} | {causes} | {memory} | {r['steps_per_s']:.0f} |"
        )
    return "\n".join(lines)


def shipped_kwargs(env_id: str) -> dict[str, object]:
    """The env kwargs of ``env_id``'s shipped ``ppo_seed0`` policy (js10_env.shipped)."""
    from js10_env.shipped import get_policy

    return dict(get_policy(f"shipped:{env_id.split('/')[-1]}/ppo_seed0").env_kwargs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1_000_000, help="env steps per env id and action mode")
    parser.add_argument("--env", action="append", choices=list(js10_env.ENV_IDS), help="only this env id (repeatable)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--shipped-kwargs", action="store_true", help="make each id with its shipped ppo_seed0 policy's env kwargs")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table with the command, machine and date")
    parser.add_argument("--jsonl", help="append each finished row to this file (one JSON object per line)")
    parser.add_argument("--from-jsonl", help="print the Markdown table of the rows saved in this file; runs nothing")
    args = parser.parse_args()
    if args.from_jsonl:
        with open(args.from_jsonl) as fh:
            rows = [json.loads(line) for line in fh if line.strip()]
        steps = sorted({int(r["steps"]) for r in rows})
        ids = " ".join(f"--env {i}" for i in dict.fromkeys(str(r["env_id"]) for r in rows))
        print(markdown(rows, f"python benchmarks/soak.py --steps {','.join(map(str, steps))} {ids}"))
        return
    rows = []
    for env_id in args.env or js10_env.ENV_IDS:
        kwargs = shipped_kwargs(env_id) if args.shipped_kwargs else None
        for mode in ("uniform", "bang_bang"):
            row = soak(env_id, args.steps, mode, args.seed, kwargs)
            rows.append(row)
            print(row, flush=True)
            if args.jsonl:
                with open(args.jsonl, "a") as fh:
                    fh.write(json.dumps(row) + "\n")
    if args.markdown:
        print()
        print(markdown(rows, f"python benchmarks/soak.py --steps {args.steps}" + (" --shipped-kwargs" if args.shipped_kwargs else "")))


if __name__ == "__main__":
    main()
