"""The native vector env over worker processes (js10_env.vector_process): the same episodes and
infos as the in-process vector env to the bit, the arms split among the workers, bad inputs
refused before any worker steps, a worker's error raised here, a dead worker caught, the SB3
adapter, and the processes stopped on close."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from bitwise import assert_same

import js10_env  # noqa: F401 - registers the ids
from js10_env.errors import ConfigError, InputError
from js10_env.vector import JS10VectorEnv, make_vector_env, sb3_vec_env
from js10_env.vector_process import JS10ProcessVectorEnv, WorkerError, arm_split

warnings.filterwarnings("ignore", message=".*is out of date.*")


def test_arm_split_shares_the_arms_evenly() -> None:
    assert arm_split(16, 2) == [8, 8]
    assert arm_split(7, 3) == [3, 2, 2]
    assert arm_split(3, 3) == [1, 1, 1]
    assert sum(arm_split(4096, 7)) == 4096


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_the_process_env_gives_the_in_process_envs_episodes_and_infos_to_the_bit(mode: str) -> None:
    """3 arms in 2 workers (2 + 1) against JS10VectorEnv(3): observations, rewards, flags and the
    batched infos (episode_metrics, same_step's final_obs and final_info) equal to the bit, over
    more than an episode of a randomized plant."""
    env_id, n = "JS10/SingularApproach-v1", 3
    procs = gym.make_vec(env_id, num_envs=n, workers=2, autoreset_mode=mode)
    local = gym.make_vec(env_id, num_envs=n, autoreset_mode=mode)
    assert isinstance(procs.unwrapped, JS10ProcessVectorEnv) and procs.unwrapped.sizes == [2, 1]
    assert procs.single_observation_space == local.single_observation_space and procs.action_space == local.action_space
    got, want = procs.reset(seed=11), local.reset(seed=11)
    assert_same(got[0], want[0], "reset obs")
    assert_same(got[1], want[1], "reset infos")
    actions = np.random.default_rng(4).uniform(-1.0, 1.0, (procs.unwrapped.max_steps + 10, *procs.action_space.shape))
    ended = 0
    for t, action in enumerate(actions):
        got, want = procs.step(action), local.step(action)
        for name, g, w in zip(("obs", "rewards", "terminated", "truncated", "infos"), got, want, strict=True):
            assert_same(g, w, f"step {t} {name}")
        ended += int(np.sum(want[2] | want[3]))
    assert ended >= n  # every arm ended an episode and went on
    procs.close()
    local.close()


def test_bad_actions_are_refused_before_any_worker_steps() -> None:
    envs = JS10ProcessVectorEnv(3, workers=2, task="FreeMotion")
    envs.reset(seed=0)
    actions = np.zeros(envs.action_space.shape)
    actions[2, 0] = np.nan  # a row of the second worker's
    with pytest.raises(InputError, match="env 2 got"):
        envs.step(actions)
    with pytest.raises(InputError, match="shape"):
        envs.step(np.zeros((2, envs.single_action_space.shape[0])))
    with pytest.raises(InputError, match="must be numbers"):
        envs.step([["a"] * envs.single_action_space.shape[0]] * 3)
    assert envs.get_attr_each("steps", [0, 1, 2]) == [0, 0, 0]  # no arm moved
    envs.step(np.zeros(envs.action_space.shape))
    assert envs.get_attr_each("steps", [2, 0]) == [1, 1]
    with pytest.raises(InputError, match="indices"):
        envs.get_attr_each("steps", [3])
    envs.close()


@pytest.mark.parametrize(("num_envs", "workers"), [(4, 0), (4, True), (4, 1.5), (4, 5), (1, 2), (4, "2")])
def test_bad_worker_counts_are_refused(num_envs: object, workers: object) -> None:
    with pytest.raises(ConfigError, match="workers|num_envs"):
        make_vector_env(num_envs, workers=workers, task="FreeMotion")  # type: ignore[arg-type]


def test_one_worker_is_the_in_process_env() -> None:
    envs = gym.make_vec("JS10/FreeMotion-v0", num_envs=2, workers=1)
    assert isinstance(envs.unwrapped, JS10VectorEnv)
    envs.close()


def test_an_error_in_a_worker_is_raised_here_and_leaves_no_process() -> None:
    """A bad env option fails in the workers' construction: the same ConfigError here, with the
    worker's traceback in its notes, and every worker stopped."""
    started: list = []
    original = JS10ProcessVectorEnv._start

    def record(self: JS10ProcessVectorEnv, env_kwargs: dict) -> None:
        original(self, env_kwargs)
        started.extend(self._processes)

    JS10ProcessVectorEnv._start = record  # type: ignore[method-assign]
    try:
        with pytest.raises(ConfigError, match="frame_skip") as raised:
            JS10ProcessVectorEnv(2, workers=2, task="FreeMotion", frame_skip=0)
    finally:
        JS10ProcessVectorEnv._start = original  # type: ignore[method-assign]
    assert any("worker" in note for note in getattr(raised.value, "__notes__", []))
    assert len(started) == 2 and not any(p.is_alive() for p in started)


def test_a_dead_worker_ends_the_env_with_a_worker_error() -> None:
    envs = JS10ProcessVectorEnv(2, workers=2, task="FreeMotion")
    envs.reset(seed=0)
    envs._processes[1].kill()
    envs._processes[1].join(5.0)
    with pytest.raises(WorkerError, match="worker 1 of 2 .*arms 1..1.*stopped"):
        envs.step(np.zeros(envs.action_space.shape))
    assert envs.closed and not any(p.is_alive() for p in envs._processes)
    with pytest.raises(WorkerError, match="closed"):
        envs.reset(seed=0)


def test_a_masked_reset_resets_only_the_masked_arms() -> None:
    """disabled autoreset: a mask that picks only the second worker's arm leaves the first
    worker's arms where they are, and the reset arm starts from its seed."""
    envs = JS10ProcessVectorEnv(3, workers=2, task="SingularApproach", autoreset_mode="disabled")
    obs0, _ = envs.reset(seed=5)  # arm i from seed 5 + i
    for _ in range(3):
        envs.step(np.zeros(envs.action_space.shape))
    obs, info = envs.reset(seed=[None, None, 7], options={"reset_mask": np.array([False, False, True])})
    np.testing.assert_array_equal(obs[2], obs0[2])
    assert envs.get_attr_each("steps", [0, 1, 2]) == [3, 3, 0] and info["_task"].tolist() == [False, False, True]
    with pytest.raises(ConfigError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.zeros(3, dtype=bool)})
    envs.close()


def test_sb3_adapter_over_workers_is_the_in_process_adapter() -> None:
    """SB3's VecEnv over the worker processes: the same observations, rewards, dones and
    terminal observations as over the in-process env, and get_attr/env_method reach the arms."""
    env_id, n = "JS10/SingularApproach-v0", 2
    procs = sb3_vec_env(JS10ProcessVectorEnv(n, workers=2, task="SingularApproach", autoreset_mode="same_step"))
    local = sb3_vec_env(gym.make_vec(env_id, num_envs=n, autoreset_mode="same_step").unwrapped)
    procs.seed(7)
    local.seed(7)
    np.testing.assert_array_equal(procs.reset(), local.reset())
    assert procs.get_attr("render_mode") == [None, None]
    assert procs.env_method("action_for", 2500.0, 1.0, indices=[1])[0].tolist() == local.env_method("action_for", 2500.0, 1.0, indices=[1])[0].tolist()
    ended = 0
    for action in np.random.default_rng(2).uniform(-1.0, 1.0, (160, n, *procs.action_space.shape)):
        (obs, rewards, dones, infos), want = procs.step(action), local.step(action)
        np.testing.assert_array_equal(obs, want[0])
        np.testing.assert_array_equal(rewards, want[1])
        np.testing.assert_array_equal(dones, want[2])
        for info, w_info in zip(infos, want[3], strict=True):
            if "terminal_observation" in w_info:
                ended += 1
                np.testing.assert_array_equal(info["terminal_observation"], w_info["terminal_observation"])
                assert info["episode"]["l"] == w_info["episode"]["l"]
    assert ended >= n
    procs.close()
    local.close()


def test_close_stops_the_workers() -> None:
    envs = gym.make_vec("JS10/FreeMotion-v0", num_envs=4, workers=2)
    processes = list(envs.unwrapped._processes)
    assert all(p.is_alive() for p in processes)
    envs.close()
    assert not any(p.is_alive() for p in processes) and all(p.exitcode == 0 for p in processes)
    envs.close()  # a second close is a no-op


def test_js10_train_native_workers_trains_the_same_model_as_native(tmp_path, monkeypatch) -> None:  # noqa: ANN001
    """``js10 train --vec native-workers``: the same episodes, so the same PPO weights to the bit
    as ``--vec native`` (two workers forced, whatever the machine's cores)."""
    import torch
    from stable_baselines3 import PPO

    from js10_env.agents import train as train_module

    monkeypatch.setattr(train_module, "native_workers", lambda n_envs: 2)
    runs = {}
    for vec in ("native", "native-workers"):
        runs[vec] = train_module.train(
            "JS10/FreeMotion-v0", "ppo", seed=3, timesteps=64, n_envs=2, hyperparams={"n_steps": 32, "batch_size": 32, "n_epochs": 1},
            run_root=tmp_path / vec, eval_freq=0, checkpoint_freq=0, progress=False, verbose=0, vec=vec,
        )  # fmt: skip
    import yaml

    assert yaml.safe_load((runs["native-workers"] / "config.yml").read_text())["vec"] == "native-workers"
    models = {vec: PPO.load(sorted(run.glob("final*.zip"))[0], device="cpu") for vec, run in runs.items()}
    want, got = models["native"].policy.state_dict(), models["native-workers"].policy.state_dict()
    assert list(got) == list(want)
    assert all(torch.equal(got[k], want[k]) for k in want)


def test_ctrl_c_goes_to_this_process_and_closes_the_env_midway(monkeypatch) -> None:  # noqa: ANN001
    """A SIGINT sent to a worker is ignored (Ctrl-C is the parent's to handle); a KeyboardInterrupt
    here between sending a step and reading every answer closes the env and stops the workers,
    since answers would be left in the pipes."""
    import os
    import signal

    envs = JS10ProcessVectorEnv(2, workers=2, task="FreeMotion")
    envs.reset(seed=0)
    os.kill(envs._processes[0].pid, signal.SIGINT)
    envs.step(np.zeros(envs.action_space.shape))  # the worker is still there and answers
    assert envs._processes[0].is_alive()
    original = envs._receive

    def interrupted(worker: int) -> tuple:
        if worker == 1:
            raise KeyboardInterrupt
        return original(worker)

    monkeypatch.setattr(envs, "_receive", interrupted)
    with pytest.raises(KeyboardInterrupt):
        envs.step(np.zeros(envs.action_space.shape))
    assert envs.closed and not any(p.is_alive() for p in envs._processes)
    with pytest.raises(WorkerError, match="closed"):
        envs.step(np.zeros(envs.action_space.shape))


class Stubborn(Exception):
    """Pickles (a module-level class) but does not unpickle: its two required arguments are not its args."""

    def __init__(self, code: int, where: str) -> None:
        super().__init__(f"{code} at {where}")


def test_an_exception_that_does_not_unpickle_comes_back_as_a_runtime_error() -> None:
    import pickle

    from js10_env.vector_process import _portable

    pickle.dumps(Stubborn(3, "arm 1"))  # the dumps half works
    try:
        raise Stubborn(3, "arm 1")
    except Stubborn as exc:
        portable = _portable(exc)
    assert type(portable) is RuntimeError and "Stubborn: 3 at arm 1" in str(portable) and "Traceback" in str(portable)
    kept = _portable(ConfigError("frame_skip must be >= 1"))
    assert type(kept) is ConfigError and "worker" in kept.__notes__[0]


def test_the_attribute_api_over_workers_is_the_in_process_envs() -> None:
    """call, get_attr, set_attr with a value per arm across the workers, np_random_seed and render:
    what the in-process env gives."""
    kwargs = {"num_envs": 3, "render_mode": "rgb_array", "width": 32, "height": 24}
    procs = gym.make_vec("JS10/FreeMotion-v0", workers=2, **kwargs)
    local = gym.make_vec("JS10/FreeMotion-v0", **kwargs)
    for envs in (procs, local):
        envs.reset(seed=3)
        envs.step(np.zeros(envs.action_space.shape))
        envs.set_attr("label", ["a", "b", "c"])  # arms 0, 1 in worker 0, arm 2 in worker 1
    assert procs.get_attr("label") == local.get_attr("label") == ("a", "b", "c")
    assert procs.np_random_seed == local.np_random_seed == (3, 4, 5)
    assert_same(procs.call("action_for", 2500.0, 1.0), local.call("action_for", 2500.0, 1.0), "call")
    assert procs.render_mode == "rgb_array"
    assert_same(procs.render(), local.render(), "frames")
    procs.close()
    local.close()


def test_a_value_that_cannot_be_pickled_is_refused_and_the_env_goes_on() -> None:
    """set_attr of a lambda cannot reach a worker: an InputError naming the request, before anything
    is sent, and the env stays open with its arms where they were."""
    envs = JS10ProcessVectorEnv(2, workers=2, task="FreeMotion")
    envs.reset(seed=0)
    with pytest.raises(InputError, match="set_attr request cannot be sent"):
        envs.set_attr("callback", lambda: None)
    assert not envs.closed
    envs.step(np.zeros(envs.action_space.shape))
    assert envs.get_attr("steps") == (1, 1)
    envs.close()
