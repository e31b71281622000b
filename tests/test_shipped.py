"""Shipped policies by name (js10_env.shipped, ``shipped:<Task>-v<N>/<stem>`` in evaluate, js10 eval
and js10 bench), ``js10 list`` and ``js10 warmup``, on the editable install."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from js10_env import ENV_IDS, cli
from js10_env.baselines import BASELINES
from js10_env.errors import ConfigError, ModelFileError
from js10_env.evaluation import EvalResult, env_id_for_policy_dir, evaluate, policy_env_id
from js10_env.randomization import OOD_PLANTS
from js10_env.shipped import PREFIX, get_policy, list_policies, load_policy, policies_dir, shipped_policies

NAME = "shipped:SingularApproach-v0/ppo_seed0"


def test_every_shipped_policy_has_a_versioned_name_and_its_env_kwargs() -> None:
    names = list_policies()
    assert names and len(set(names)) == len(names)
    assert {get_policy(n).env_id for n in names} >= {e for e in ENV_IDS if e.endswith("-v0")}  # every v0 task has shipped policies
    for n in names:
        p = get_policy(n)
        assert re.fullmatch(r"shipped:[A-Za-z]+-v\d+/[\w.-]+", n) and p.spec == n
        assert n == f"{PREFIX}{p.env_id.removeprefix('JS10/')}/{p.path.stem}"
        assert p.path.is_file() and p.path.parent.parent == policies_dir() and p.metadata["env_id"] == p.env_id
        assert get_policy(n.removeprefix(PREFIX)) == p  # the prefix is optional here
    assert list_policies("JS10/Polishing-v0") == [n for n in names if n.startswith("shipped:Polishing-v0/")]


def test_load_policy_and_unknown_names() -> None:
    loaded = load_policy(NAME)
    assert type(loaded.model).__name__ == "PPO" and loaded.env_id == "JS10/SingularApproach-v0"
    assert loaded.env_kwargs == get_policy(NAME).env_kwargs and loaded.name == NAME
    env = loaded.make_env()
    try:
        obs, _ = env.reset(seed=0)
        action, _ = loaded.model.predict(obs, deterministic=True)
        assert env.action_space.contains(action.astype(env.action_space.dtype))
    finally:
        env.close()
    with pytest.raises(ConfigError, match=r"unknown; known: .*shipped:Polishing-v0/ppo_seed0"):
        load_policy("shipped:Polishing-v0/nope")
    with pytest.raises(ConfigError, match="unknown"):
        evaluate(None, "shipped:Nope-v0/x", episodes=1)
    with pytest.raises(ConfigError, match="trained on JS10/SingularApproach-v0, but env is JS10/FreeMotion-v0"):
        evaluate("JS10/FreeMotion-v0", NAME, episodes=1)
    with pytest.raises(ModelFileError, match=r"did you mean 'shipped:SingularApproach-v0/ppo_seed0'"):
        policy_env_id("SingularApproach-v0/ppo_seed0")


def test_evaluate_and_js10_eval_by_name(tmp_path: Path) -> None:
    r = evaluate(None, NAME, episodes=1, seed=3)
    assert r.env_id == "JS10/SingularApproach-v0" and r.policy == NAME and r.env_kwargs == get_policy(NAME).env_kwargs
    assert cli.main(["eval", "--policy", NAME, "--episodes", "1", "--seed", "3", "--quiet", "--json", str(tmp_path / "r.json")]) == 0
    rec = json.loads((tmp_path / "r.json").read_text())
    assert rec["env_id"] == r.env_id and rec["policy"] == NAME
    assert rec["metrics"]["episode_return"]["mean"] == pytest.approx(r.metrics["episode_return"]["mean"], rel=1e-12)
    assert policy_env_id("baseline:singular-escape") == "JS10/SingularApproach-v0"


def test_discovery_of_versioned_folders_and_duplicates(tmp_path: Path) -> None:
    assert env_id_for_policy_dir(Path("x/Polishing/a.zip")) == "JS10/Polishing-v0"
    assert env_id_for_policy_dir(Path("x/Polishing-v0/a.zip")) == "JS10/Polishing-v0"
    assert env_id_for_policy_dir(Path("x/Polishing-v7/a.zip")) is None  # no such id registered
    (tmp_path / "FreeMotion").mkdir()
    (tmp_path / "FreeMotion" / "a.zip").write_bytes(b"")
    (tmp_path / "Polishing-v0").mkdir()
    (tmp_path / "Polishing-v0" / "b.zip").write_bytes(b"")
    (tmp_path / "Nothing").mkdir()
    (tmp_path / "Nothing" / "c.zip").write_bytes(b"")
    with pytest.warns(UserWarning, match="skipping .*c.zip"):
        found = shipped_policies(tmp_path)
    assert {n: p.env_id for n, p in found.items()} == {"FreeMotion-v0/a": "JS10/FreeMotion-v0", "Polishing-v0/b": "JS10/Polishing-v0"}
    (tmp_path / "Nothing" / "c.zip").unlink()
    (tmp_path / "FreeMotion-v0").mkdir()
    (tmp_path / "FreeMotion-v0" / "a.zip").write_bytes(b"")
    with pytest.raises(ConfigError, match="both named shipped:FreeMotion-v0/a"):
        shipped_policies(tmp_path)


def test_bench_names_shipped_policies(tmp_path: Path) -> None:
    from js10_env.bench import bench_jobs, learned_markdown

    jobs = bench_jobs(["shipped:Polishing-v0/ppo_seed0", "Polishing/ppo_seed1", "Polishing-v0/ppo_seed2", "polishing-eq4.19"])
    plain = [j for j in jobs if not j.split]  # the best thesis variant also gets its -v1 split rows
    assert [j.spec for j in plain] == ["baseline:polishing-eq4.19", *(f"shipped:Polishing-v0/ppo_seed{s}" for s in range(3))]
    assert {(j.env_id, j.spec) for j in jobs if j.split} == {("JS10/Polishing-v1", "baseline:polishing-eq4.19")}
    with pytest.raises(ConfigError, match=r"unknown name\(s\) \['Polishing-v0/nope'\]"):
        bench_jobs(["Polishing-v0/nope"])
    record = EvalResult("JS10/Polishing-v0", "shipped:Polishing-v0/ppo_seed0", 1, 0, {}, {}, {}, 1.0, 0.0)
    assert "| `shipped:Polishing-v0/ppo_seed0` | ppo | 0 |" in learned_markdown([record])


def test_js10_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[:3] for ln in lines] == (
        [["env", e, e] for e in ENV_IDS]
        + [["baseline", f"baseline:{v.name}", v.env_id] for v in BASELINES.values()]
        + [["shipped", n, get_policy(n).env_id] for n in list_policies()]
        + [["plant", "nominal", "any"]]
        + [["plant", name, "Polishing" if name.endswith("_surface") else "any"] for name in OOD_PLANTS]
    )
    assert cli.main(["list", "shipped"]) == 0
    assert [ln.split()[1] for ln in capsys.readouterr().out.splitlines()] == list_policies()
    assert cli.main(["list", "nope"]) == 2


def test_js10_warmup(capsys: pytest.CaptureFixture[str]) -> None:
    from js10_env.warmup import warmup

    lines: list[str] = []
    times = warmup(["JS10/SingularApproach-v0"], steps=2, log=lines.append)
    assert list(times) == ["JS10/SingularApproach-v0"] and times["JS10/SingularApproach-v0"] > 0
    assert lines[0].startswith("JS10/SingularApproach-v0: make, reset and 2 steps in ")
    with pytest.raises(ConfigError, match="unknown"):
        warmup(["JS10/Nope-v0"])
    assert cli.main(["warmup", "--env", "JS10/FreeMotion-v0", "--steps", "1"]) == 0
    out = capsys.readouterr().out
    assert "JS10/FreeMotion-v0: make, reset and 1 steps" in out
