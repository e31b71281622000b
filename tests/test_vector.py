"""The native vector env (js10_env.vector): gym.make_vec, autoreset modes, episodes equal to single
envs' to the bit, batched infos, bad inputs, and the SB3 adapter."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from bitwise import assert_same

import js10_env  # noqa: F401 - registers the ids
from js10_env.errors import ConfigError, InputError
from js10_env.registration import ENV_IDS
from js10_env.vector import JS10VectorEnv, batch_infos, sb3_vec_env

warnings.filterwarnings("ignore", message=".*is out of date.*")


def _actions(n_envs: int, shape: tuple[int, ...], steps: int, seed: int = 0) -> np.ndarray:
    """A fixed random action sequence per env: (steps, n_envs, *shape)."""
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, n_envs, *shape))


def _single_env_run(env_id: str, seed: int, actions: np.ndarray, same_step: bool) -> list[tuple]:
    """What env i of a vector env must give: a single gym.make env reset with ``seed``, stepped
    with ``actions`` (its own column), reset without a seed after an episode's end (next_step:
    that reset takes the next step's slot and ignores its action)."""
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    out, ended = [], False
    for action in actions:
        if ended and not same_step:
            obs, _ = env.reset()
            out.append((obs, 0.0, False, False, None))
            ended = False
            continue
        obs, reward, terminated, truncated, info = env.step(action)
        ended = terminated or truncated
        final = None
        if ended:
            final = (obs, info["episode_metrics"])
            if same_step:
                obs, _ = env.reset()
                ended = False
        out.append((obs, reward, terminated, truncated, final))
    env.close()
    return out


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
@pytest.mark.parametrize("env_id", ["JS10/Polishing-v1", "JS10/ObstacleCircling-v1"])
def test_every_env_of_the_vector_env_gives_the_single_envs_episodes_to_the_bit(env_id: str, mode: str) -> None:
    """Env i with seed s + i: observations, rewards, flags and the ended episode's metrics equal a
    single env's to the bit, across an autoreset (the episodes are 250 and 300 steps)."""
    n, seed = 3, 40
    vec = gym.make_vec(env_id, num_envs=n, autoreset_mode=mode)
    assert isinstance(vec.unwrapped, JS10VectorEnv)
    steps = vec.unwrapped.envs[0].max_steps + 5
    actions = _actions(n, vec.single_action_space.shape, steps)
    expected = [_single_env_run(env_id, seed + i, actions[:, i], mode == "same_step") for i in range(n)]
    vec.reset(seed=seed)
    ends = 0
    for t in range(steps):
        obs, rewards, terminated, truncated, infos = vec.step(actions[t])
        for i in range(n):
            e_obs, e_reward, e_term, e_trunc, e_final = expected[i][t]
            np.testing.assert_array_equal(obs[i], e_obs)
            assert (rewards[i], terminated[i], truncated[i]) == (e_reward, e_term, e_trunc)
            if e_final is None:
                continue
            ends += 1
            info = infos["final_info"] if mode == "same_step" else infos
            mask = infos["_final_info"] if mode == "same_step" else infos["_episode_metrics"]
            assert mask[i]
            metrics = {k: v[i] for k, v in info["episode_metrics"].items() if not k.startswith("_")}
            assert metrics == pytest.approx(e_final[1], rel=0, abs=0, nan_ok=True)
            if mode == "same_step":
                np.testing.assert_array_equal(infos["final_obs"][i], e_final[0])
    assert ends == n  # every env ended one episode and went on
    vec.close()


def test_make_vec_uses_the_native_vector_env_for_every_id() -> None:
    for env_id in ENV_IDS:
        assert gym.spec(env_id).vector_entry_point == "js10_env.vector:make_vector_env"
    vec = gym.make_vec("JS10/FreeMotion-v0", num_envs=2)
    assert isinstance(vec.unwrapped, JS10VectorEnv) and vec.num_envs == 2
    assert vec.observation_space.shape == (2, *vec.single_observation_space.shape)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = vec.reset(seed=1)
    assert obs.shape == vec.observation_space.shape and info["_task"].all()
    sync = gym.make_vec("JS10/FreeMotion-v0", num_envs=2, vectorization_mode="sync")
    sync_obs, _ = sync.reset(seed=1)
    np.testing.assert_array_equal(obs, sync_obs)  # the same episodes as Gymnasium's SyncVectorEnv
    vec.close()
    sync.close()


def test_disabled_autoreset_resets_only_the_masked_envs() -> None:
    vec = JS10VectorEnv(2, task="SingularApproach", autoreset_mode="disabled")
    obs0, _ = vec.reset(seed=3)
    action = np.zeros(vec.action_space.shape)
    for _ in range(vec.envs[0].max_steps):
        _, _, terminated, truncated, _ = vec.step(action)
        if (terminated | truncated).all():
            break
    assert (terminated | truncated).all()
    with pytest.raises(InputError, match="reset it"):
        vec.step(action)
    before = vec.envs[1].steps
    obs, info = vec.reset(seed=[3, None], options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(obs[0], obs0[0])  # env 0 restarted from seed 3
    assert vec.envs[0].steps == 0 and vec.envs[1].steps == before and info["_task"].tolist() == [True, False]
    with pytest.raises(InputError, match="env 1's episode ended"):  # env 1 still ended: refused before env 0 steps
        vec.step(action)
    assert vec.envs[0].steps == 0


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: JS10VectorEnv(0, task="FreeMotion"), "num_envs"),
        (lambda: JS10VectorEnv(True, task="FreeMotion"), "num_envs"),
        (lambda: JS10VectorEnv(2, task="FreeMotion", autoreset_mode="sometimes"), "autoreset_mode"),
        (lambda: JS10VectorEnv(2, task="FreeMotion", max_episode_steps=10), "max_episode_steps"),
        (lambda: JS10VectorEnv(2, task="FreeMotion", frame_skip=0), "frame_skip"),
    ],
)
def test_bad_construction_is_refused_naming_the_argument(build, match: str) -> None:  # noqa: ANN001
    with pytest.raises(ConfigError, match=match):
        build()


def test_bad_calls_are_refused_naming_the_argument() -> None:
    vec = JS10VectorEnv(2, task="FreeMotion")
    for bad_seed in ([1, 2, 3], [1, "2"], [1, -2], -1, True, 1.5):
        with pytest.raises(ConfigError, match="seed must be"):
            vec.reset(seed=bad_seed)
    with pytest.raises(ConfigError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.array([False, False])})
    with pytest.raises(ConfigError, match="only 'reset_mask'"):
        vec.reset(options={"warm": True})
    vec.reset(seed=0)
    with pytest.raises(InputError, match="actions must have shape"):
        vec.step(np.zeros(3))
    with pytest.raises(ConfigError, match="same_step"):
        vec.step_each(np.zeros(vec.action_space.shape))


@pytest.mark.parametrize("mode", ["next_step", "same_step", "disabled"])
def test_the_native_env_is_gymnasiums_sync_vector_env_to_the_bit(mode: str) -> None:
    """gym.make_vec's native env against its "sync" mode (Gymnasium's SyncVectorEnv of gym.make envs)
    with the same seeds and actions, through episode ends (early terminations and time limits):
    every step's observations, rewards, flags and batched infos, key order and dtypes included;
    with autoreset disabled, the masked resets of the envs that ended."""
    env_id, n, seed = "JS10/SingularApproach-v1", 3, 40
    native = gym.make_vec(env_id, num_envs=n, autoreset_mode=mode)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": native.unwrapped.autoreset_mode})
    assert_same(native.reset(seed=seed), sync.reset(seed=seed), "reset")
    actions = _actions(n, native.single_action_space.shape, native.unwrapped.envs[0].max_steps + 6, seed=1)
    ended = 0
    for t, action in enumerate(actions):
        got, want = native.step(action), sync.step(action)
        assert_same(got, want, f"step {t}")
        done = want[2] | want[3]
        ended += int(done.sum())
        if mode == "disabled" and done.any():
            assert_same(native.reset(options={"reset_mask": done.copy()}), sync.reset(options={"reset_mask": done.copy()}), f"masked reset {t}")
    assert ended >= n
    native.close()
    sync.close()


def test_the_attribute_api_is_sync_vector_envs() -> None:
    """call, get_attr, set_attr (a value per env or one for all) and np_random_seed as Gymnasium's
    SyncVectorEnv gives them; a list of the wrong length is refused naming the count."""
    native = gym.make_vec("JS10/FreeMotion-v0", num_envs=2)
    sync = gym.make_vec("JS10/FreeMotion-v0", num_envs=2, vectorization_mode="sync")
    for envs in (native, sync):
        envs.reset(seed=3)
        envs.step(np.zeros(envs.action_space.shape))
        envs.set_attr("label", ["a", "b"])
    assert native.get_attr("steps") == sync.get_attr("steps") == (1, 1)
    assert native.get_attr("label") == sync.get_attr("label") == ("a", "b")
    assert native.call("steps") == (1, 1)  # an attribute that is not callable: its value, as SyncVectorEnv.call
    assert_same(native.call("action_for", 2500.0, 1.0), sync.call("action_for", 2500.0, 1.0), "call")
    assert native.np_random_seed == sync.np_random_seed == (3, 4)
    native.set_attr("label", "c")
    assert native.get_attr("label") == ("c", "c")
    with pytest.raises(InputError, match="list or tuple of 2"):
        native.set_attr("label", ["a", "b", "c"])
    native.close()
    sync.close()


def test_render_gives_each_arms_frame() -> None:
    """render_mode="rgb_array": the vector env's render mode, and render() each arm's frame, those of
    SyncVectorEnv's envs to the bit."""
    kwargs = {"render_mode": "rgb_array", "width": 64, "height": 48}
    native = gym.make_vec("JS10/Polishing-v0", num_envs=2, **kwargs)
    sync = gym.make_vec("JS10/Polishing-v0", num_envs=2, vectorization_mode="sync", **kwargs)
    assert native.render_mode == sync.render_mode == "rgb_array"
    for envs in (native, sync):
        envs.reset(seed=0)
        envs.step(np.zeros(envs.action_space.shape))
    frames = native.render()
    assert len(frames) == 2 and frames[0].shape == (48, 64, 3) and frames[0].any()
    assert_same(frames, sync.render(), "frames")
    native.close()
    sync.close()


@pytest.mark.parametrize("bad", [np.nan, np.inf, "text"])
def test_a_bad_action_of_one_env_is_refused_before_any_env_steps(bad: object) -> None:
    """A non-finite or non-numeric action in row 1 names that env and leaves every env where it
    was (no arm stepped ahead of the others), so the batch stays in step."""
    vec = JS10VectorEnv(3, task="FreeMotion")
    vec.reset(seed=0)
    actions = np.zeros(vec.action_space.shape, dtype=object if isinstance(bad, str) else np.float64)
    actions[1, 0] = bad
    with pytest.raises(InputError, match=r"(finite|numbers): env 1 got .*no env was stepped"):
        vec.step(actions)
    assert [env.steps for env in vec.envs] == [0, 0, 0]
    assert [env.physics_step_count for env in vec.envs] == [0, 0, 0]
    obs, *_ = vec.step(np.zeros(vec.action_space.shape))  # and it goes on from there
    assert [env.steps for env in vec.envs] == [1, 1, 1]
    assert np.isfinite(obs).all()


def test_the_sb3_adapter_refuses_a_bad_action_before_any_env_steps() -> None:
    sb3 = sb3_vec_env(JS10VectorEnv(2, task="FreeMotion", autoreset_mode="same_step"))
    sb3.reset()
    actions = np.zeros((2, *sb3.action_space.shape), dtype=np.float32)
    actions[1, 2] = np.inf
    with pytest.raises(InputError, match=r"finite: env 1 got .*no env was stepped"):
        sb3.step(actions)
    assert [env.steps for env in sb3.vec.envs] == [0, 0]


def test_sb3_adapter_follows_sb3s_vecenv_conventions() -> None:
    """Seeds from VecEnv.seed, terminal_observation and TimeLimit.truncated at an episode's end,
    Monitor's episode statistics (rounded as Monitor rounds them), the reset infos in reset_infos,
    and the same episodes as SB3's DummyVecEnv of Monitor-wrapped gym.make envs."""
    from stable_baselines3.common.env_util import make_vec_env

    env_id, n = "JS10/SingularApproach-v1", 2
    adapter = sb3_vec_env(gym.make_vec(env_id, num_envs=n, autoreset_mode="same_step").unwrapped)
    dummy = make_vec_env(env_id, n_envs=n, seed=7)
    adapter.seed(7)
    np.testing.assert_array_equal(adapter.reset(), dummy.reset())
    assert_same(adapter.reset_infos, dummy.reset_infos, "reset_infos")  # the randomized plant of each env
    actions = _actions(n, adapter.action_space.shape, 160, seed=2)
    ended = 0
    for action in actions:
        obs, rewards, dones, infos = adapter.step(action)
        d_obs, d_rewards, d_dones, d_infos = dummy.step(action)
        np.testing.assert_array_equal(obs, d_obs)
        np.testing.assert_array_equal(rewards, d_rewards)
        np.testing.assert_array_equal(dones, d_dones)
        for info, d_info in zip(infos, d_infos, strict=True):
            if "terminal_observation" in d_info:
                ended += 1
                np.testing.assert_array_equal(info["terminal_observation"], d_info["terminal_observation"])
                assert info["TimeLimit.truncated"] == d_info["TimeLimit.truncated"]
                assert info["episode"]["r"] == d_info["episode"]["r"]
                assert info["episode"]["l"] == d_info["episode"]["l"]
        assert_same(adapter.reset_infos, dummy.reset_infos, "reset_infos after an autoreset")
    assert ended >= n
    adapter.close()
    dummy.close()


def test_sb3_evaluate_policy_reads_the_adapters_monitor_statistics() -> None:
    """env_is_wrapped(Monitor) is True (the adapter writes Monitor's statistics), so SB3's
    evaluate_policy warns of nothing and scores the episodes as over DummyVecEnv with Monitor;
    reset options, which the env does not take, are refused."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    env_id = "JS10/SingularApproach-v0"
    adapter = sb3_vec_env(gym.make_vec(env_id, num_envs=1, autoreset_mode="same_step").unwrapped)
    dummy = make_vec_env(env_id, n_envs=1)
    assert adapter.env_is_wrapped(Monitor) == dummy.env_is_wrapped(Monitor) == [True]
    assert adapter.env_is_wrapped(gym.wrappers.TimeLimit) == [False]

    class Thesis:  # the thesis controller's action, every step
        def predict(self, obs: np.ndarray, **kwargs: object) -> tuple[np.ndarray, None]:
            return np.stack([adapter.env_method("action_for", 2500.0, 1.0, indices=[0])[0]] * len(obs)), None

    scores = []
    for venv in (adapter, dummy):
        venv.seed(3)
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)  # "not wrapped with a Monitor wrapper"
            scores.append(evaluate_policy(Thesis(), venv, n_eval_episodes=1, return_episode_rewards=True))
    assert scores[0] == scores[1]
    adapter.set_options({"warm": True})
    with pytest.raises(ConfigError, match="reset options"):
        adapter.reset()
    adapter.close()
    dummy.close()


def test_sb3_adapter_trains_ppo() -> None:
    from stable_baselines3 import PPO

    adapter = sb3_vec_env(JS10VectorEnv(2, task="FreeMotion", autoreset_mode="same_step"))
    model = PPO("MlpPolicy", adapter, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    assert model.num_timesteps == 64
    adapter.close()


def test_js10_train_vec_native_runs_in_one_process(tmp_path) -> None:  # noqa: ANN001
    """``js10 train --vec native``: the training envs are the native vector env; the run folder
    records it."""
    import yaml

    from js10_env.agents.train import TrainConfigError, train

    run = train(
        "JS10/FreeMotion-v0", "ppo", seed=3, timesteps=64, n_envs=2, hyperparams={"n_steps": 32, "batch_size": 32, "n_epochs": 1},
        run_root=tmp_path, eval_freq=0, checkpoint_freq=0, progress=False, verbose=0, vec="native",
    )  # fmt: skip
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["vec"] == "native" and config["n_envs"] == 2
    assert sorted(p.name for p in run.glob("*.zip"))
    with pytest.raises(TrainConfigError, match="--vec"):
        train("JS10/FreeMotion-v0", "ppo", timesteps=64, run_root=tmp_path, vec="threads")


def _assert_same_infos(got: dict, want: dict) -> None:
    """The same keys in the same order, and arrays of the same dtype and values (nested dicts alike)."""
    assert list(got) == list(want)
    for key, value in want.items():
        if isinstance(value, dict):
            _assert_same_infos(got[key], value)
        else:
            assert got[key].dtype == value.dtype, key
            assert got[key].tolist() == value.tolist(), key


INFO_PARTS = {
    "every env the same keys": [[{"reward_a": -0.5, "reward_b": 1e-3, "is_success": False}] for _ in range(3)],
    "numpy floats and ints": [[{"r": np.float64(i), "n": i}] for i in range(3)],
    "a later env's bool into a float array": [[{"r": 0.25}], [{"r": True}], [{"r": -1.5}]],
    "np.bool_ (an object array in Gymnasium)": [[{"flag": np.bool_(True), "r": 1.0}] for _ in range(3)],
    "an episode end in one env": [
        [{"r": 1.0, "is_success": False}],
        [{"r": 2.0, "is_success": True, "termination": "unstable_simulation", "episode_metrics": {"m": 3.0, "terminated": 1.0}}],
        [{"r": 3.0, "is_success": False}],
    ],
    "keys in another order": [[{"a": 1.0, "b": 2.0}], [{"b": 3.0, "a": 4.0}]],
    "same_step: final and reset infos": [
        [{"r": 1.0}],
        [{"final_obs": np.zeros(2), "final_info": {"r": 2.0, "episode_metrics": {"m": 1.0}}}, {"task": "FreeMotion", "plant": {"kind": "nominal"}}],
    ],
}


@pytest.mark.parametrize("case", list(INFO_PARTS))
def test_batched_infos_are_gymnasiums_add_info(case: str) -> None:
    """The vector env's batched infos, fast path or not, are what Gymnasium's ``_add_info`` builds
    one env at a time (the expectation: Gymnasium's own function)."""
    parts = INFO_PARTS[case]
    vec = gym.make_vec("JS10/FreeMotion-v0", num_envs=len(parts)).unwrapped
    want: dict = {}
    for i, env_infos in enumerate(parts):
        for info in env_infos:
            want = gym.vector.VectorEnv._add_info(vec, want, info, i)
    got = batch_infos(vec, parts)
    for key in ("final_obs",):
        if key in want:  # an object array of arrays: compared element by element
            assert [None if v is None else v.tolist() for v in got.pop(key)] == [None if v is None else v.tolist() for v in want.pop(key)]
    _assert_same_infos(got, want)
    vec.close()


def test_residual_actions_in_the_vector_env_are_the_single_envs() -> None:
    """The vector env clips its whole batch at once (``ActionCodec.prepare_batch``) before each env's
    ``step_prepared``: with a residual base, each env's episode is the single env's to the bit."""
    kwargs = {"residual_base": {"kp": 2500.0}, "residual_scale": 0.5}
    actions = _actions(2, gym.make("JS10/FreeMotion-v1", **kwargs).action_space.shape, 30, seed=3) * 1.5  # some beyond the box
    vec = gym.make_vec("JS10/FreeMotion-v1", num_envs=2, **kwargs)
    vec.reset(seed=7)
    singles = [gym.make("JS10/FreeMotion-v1", **kwargs) for _ in range(2)]
    for i, env in enumerate(singles):
        env.reset(seed=7 + i)
    for t in range(30):
        obs, rewards, *_ = vec.step(actions[t])
        for i, env in enumerate(singles):
            e_obs, e_reward, *_ = env.step(actions[t, i])
            np.testing.assert_array_equal(obs[i], e_obs)
            assert rewards[i] == e_reward
    vec.close()
