"""The native vector env over worker processes: N arms split among M processes, each stepping its
arms with :class:`~js10_env.vector.JS10VectorEnv`, behind one Gymnasium vector env.

::

    envs = gym.make_vec("JS10/Polishing-v1", num_envs=16, workers=2)  # 2 processes of 8 arms

Gymnasium's ``AsyncVectorEnv`` and SB3's ``SubprocVecEnv`` run one env per process, so each env
step pays a round trip between processes. On the 2-core machine of docs/speed.md that round trip
took 300-470 µs (SB3's ``SubprocVecEnv`` of two Pendulum-v1 envs, whose own step is some 17 µs),
about as long as an env step here. With k arms per process a round trip carries k env steps.

Env i is arm i of the whole batch: the same seeds (``seed + i``), the same actions and so the same
episodes, observations, rewards, flags and batched infos as :class:`~js10_env.vector.JS10VectorEnv`
with the same arguments, to the bit (each arm is the same :class:`~js10_env.env.JS10Env` in
another process). The workers return their arms' info dicts unbatched, and this process batches
them for all N (:func:`~js10_env.vector.batch_infos`).

The batch of actions is checked here, whole, before any worker steps (a bad row would otherwise
leave the workers out of step). An exception in a worker is raised here as the same exception (with
the worker's traceback in its notes); a worker that dies ends the env with :class:`WorkerError`.
Workers start by ``forkserver`` (safe beside threads) and import the package themselves.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import traceback
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from js10_env.errors import ConfigError, InputError, Js10Error
from js10_env.vector import (
    ArmAttributes,
    JS10VectorEnv,
    _autoreset_mode,
    batch_infos,
    check_episode_length,
    check_same_step,
    final_and_info,
    init_batch,
)


class WorkerError(Js10Error, RuntimeError):
    """A worker process of :class:`JS10ProcessVectorEnv` died (its pipe closed), or the env is closed.
    A worker that hangs without dying is waited for, as in Gymnasium's ``AsyncVectorEnv`` by default."""


def _serve(conn: Any, num_envs: int, autoreset_mode: str, env_kwargs: dict[str, Any]) -> None:
    """A worker's loop: build the arms, then answer (command, payload) messages until ``close``.
    Ctrl-C is this process's parent's to handle (it closes the env), so the worker ignores it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        vec = JS10VectorEnv(num_envs, autoreset_mode=autoreset_mode, **env_kwargs)
        first = vec.envs[0]
        conn.send(("ok", (vec.single_observation_space, vec.single_action_space, vec.metadata, first.max_steps, first.render_mode)))
    except BaseException as exc:  # noqa: BLE001 - handed to the parent, which raises it
        conn.send(("error", _portable(exc)))
        return
    while True:
        try:
            command, payload = conn.recv()
        except EOFError:  # the parent is gone
            break
        if command == "close":
            vec.close()
            conn.send(("ok", None))
            break
        try:
            conn.send(("ok", _answer(vec, command, payload)))
        except BaseException as exc:  # noqa: BLE001
            conn.send(("error", _portable(exc)))


def _answer(vec: JS10VectorEnv, command: str, payload: Any) -> Any:
    """One command of the worker protocol on its arms."""
    if command == "step":
        parts = vec.step_parts(payload)
        return vec._obs, vec._rewards, vec._terminated, vec._truncated, parts
    if command == "reset":
        seeds, mask = payload
        parts = vec.reset_parts(seeds, mask)
        return vec._obs, parts
    if command == "get_attr":
        name, indices = payload
        return vec.get_attr_each(name, indices)
    if command == "set_attr":
        name, values, indices = payload
        return vec.set_attr_values(name, values, indices)
    if command == "call":
        name, args, kwargs, indices = payload
        return vec.call_each(name, indices, *args, **kwargs)
    raise ValueError(f"unknown worker command {command!r}")


def _portable(exc: BaseException) -> BaseException:
    """``exc`` with the worker's traceback in a note, if it survives pickling both ways; else a
    RuntimeError that names it and carries the traceback."""
    import pickle

    text = "".join(traceback.format_exception(exc))
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:  # noqa: BLE001
        return RuntimeError(f"in a JS10ProcessVectorEnv worker: {type(exc).__name__}: {exc}\n{text}")
    exc.add_note(f"raised in a JS10ProcessVectorEnv worker:\n{text}")
    return exc


def _pickled(command: str, payload: Any) -> bytes:
    """The message ``(command, payload)`` as a pipe's ``send`` pickles it; an :class:`InputError`
    naming what cannot be pickled (a lambda, an open file, ...), before anything is sent."""
    from multiprocessing.reduction import ForkingPickler

    try:
        return bytes(ForkingPickler.dumps((command, payload)))
    except Exception as exc:  # noqa: BLE001 - pickling raises many kinds
        raise InputError(f"the {command} request cannot be sent to a worker process: {type(exc).__name__}: {exc} (the env is left as it was)") from None


def arm_split(num_envs: int, workers: int) -> list[int]:
    """How many arms each worker steps: ``num_envs`` shared as evenly as possible, the first
    workers taking one more where it does not divide."""
    base, extra = divmod(num_envs, workers)
    return [base + (1 if w < extra else 0) for w in range(workers)]


class JS10ProcessVectorEnv(ArmAttributes, VectorEnv):
    """``num_envs`` JS10 arms in ``workers`` processes (see the module docstring).

    Args:
        num_envs: the number of arms, 2..4096.
        workers: the number of worker processes, 2..num_envs; the arms are split by :func:`arm_split`.
        autoreset_mode: ``next_step`` (default), ``same_step`` or ``disabled``.
        max_episode_steps: the registered episode length (from ``gym.make_vec``), or None.
        **env_kwargs: :class:`~js10_env.env.JS10Env` options, as for :class:`~js10_env.vector.JS10VectorEnv`.
    """

    def __init__(
        self, num_envs: int, *, workers: int, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None, **env_kwargs: Any,
    ) -> None:  # fmt: skip
        self._pipes: list[Any] = []
        self._processes: list[Any] = []
        self.closed = False
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or not 2 <= num_envs <= 4096:
            raise ConfigError(f"num_envs must be an int in [2, 4096] for worker processes, got {num_envs!r}")
        if isinstance(workers, bool) or not isinstance(workers, int) or not 2 <= workers <= num_envs:
            raise ConfigError(f"workers must be an int in [2, num_envs = {num_envs}], got {workers!r}")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.num_envs, self.workers = num_envs, workers
        self.sizes = arm_split(num_envs, workers)
        self.offsets = np.cumsum([0, *self.sizes[:-1]]).tolist()
        try:
            self._start(env_kwargs)
            answers, error = self._answers(range(workers))  # each worker's, once its arms are built
            if error is not None:
                raise error
            single_obs, single_act, metadata, max_steps, render_mode = answers[0]
            check_episode_length(max_episode_steps, max_steps)
        except BaseException:
            self.close(terminate=True)
            raise
        self.max_steps = max_steps
        init_batch(self, num_envs, single_obs, single_act, metadata, render_mode)

    def _start(self, env_kwargs: dict[str, Any]) -> None:
        context = mp.get_context("forkserver")
        mode = self.autoreset_mode.value
        for size in self.sizes:
            parent, child = context.Pipe()
            process = context.Process(target=_serve, args=(child, size, mode, env_kwargs), daemon=True)
            process.start()
            child.close()
            self._pipes.append(parent)
            self._processes.append(process)

    # ------------------------------------------------------------------ messages
    def _exchange(self, command: str, payloads: dict[int, Any]) -> list[Any]:
        """Send each worker of ``payloads`` its ``(command, payload)``, then take their answers in
        worker order (:meth:`_answers`). A payload that cannot be pickled is refused before anything
        is sent, the env left as it was. Anything that stops the exchange midway (Ctrl-C here, a
        dead worker) would leave answers unread: the env is closed and its workers stopped."""
        workers = sorted(payloads)
        messages = {w: _pickled(command, payloads[w]) for w in workers}
        try:
            for w in workers:
                self._send(w, messages[w])
            answers, error = self._answers(workers)
        except WorkerError:
            raise
        except BaseException:
            self.close(terminate=True)
            raise
        if error is not None:  # every worker has answered: the pipes are empty, the env stays usable
            raise error
        return answers

    def _answers(self, workers: Sequence[int]) -> tuple[list[Any], BaseException | None]:
        """The answer of each of ``workers``, in order, and the first worker's exception among them
        (for the caller to raise once every worker has answered, so that no answer is left in a pipe)."""
        answers, error = [], None
        for w in workers:
            status, value = self._receive(w)
            if status == "error" and error is None:
                error = value
            answers.append(value)
        return answers, error

    def _send(self, worker: int, message: bytes) -> None:
        try:
            self._pipes[worker].send_bytes(message)
        except (BrokenPipeError, OSError) as exc:
            self._fail(worker, exc)

    def _receive(self, worker: int) -> tuple[str, Any]:
        try:
            return self._pipes[worker].recv()
        except (EOFError, OSError) as exc:
            self._fail(worker, exc)

    def _fail(self, worker: int, exc: BaseException) -> NoReturn:
        process = self._processes[worker]
        process.join(timeout=1.0)
        code = process.exitcode
        self.close(terminate=True)
        raise WorkerError(f"worker {worker} of {self.workers} (arms {self._arms(worker)}) stopped (exit code {code}); the vector env is closed") from exc

    def _arms(self, worker: int) -> str:
        start = self.offsets[worker]
        return f"{start}..{start + self.sizes[worker] - 1}"

    def _rows(self, array: np.ndarray) -> list[np.ndarray]:
        return [array[o : o + k] for o, k in zip(self.offsets, self.sizes, strict=True)]

    # ------------------------------------------------------------------ the Gymnasium vector API
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env (or those of ``options["reset_mask"]``), with the seeds of
        :meth:`JS10VectorEnv.reset <js10_env.vector.JS10VectorEnv.reset>`."""
        parts = self._reset_parts(seed, options)
        return self._obs.copy(), batch_infos(self, parts)

    def reset_each(self, seed: int | Sequence[int | None] | None = None) -> list[dict[str, Any]]:
        """:meth:`JS10VectorEnv.reset_each <js10_env.vector.JS10VectorEnv.reset_each>`: every env
        reset, its reset info at its index (for :func:`~js10_env.vector.sb3_vec_env`)."""
        return [info for (info,) in self._reset_parts(seed, None)]

    def _reset_parts(self, seed: int | Sequence[int | None] | None, options: dict[str, Any] | None) -> list[list[dict[str, Any]]]:
        self._check_open()
        seeds = self._seeds(seed)  # type: ignore[arg-type]
        mask = self._reset_mask(options)  # type: ignore[arg-type]
        masks = [None] * self.workers if mask is None else self._rows(mask)
        active = [w for w in range(self.workers) if masks[w] is None or masks[w].any()]  # type: ignore[union-attr]
        payloads = {w: (seeds[self.offsets[w] : self.offsets[w] + self.sizes[w]], masks[w]) for w in active}
        parts: list[list[dict[str, Any]]] = [[] for _ in range(self.num_envs)]
        for w, (obs, worker_parts) in zip(active, self._exchange("reset", payloads), strict=True):
            o = self.offsets[w]
            self._obs[o : o + self.sizes[w]] = obs
            parts[o : o + self.sizes[w]] = worker_parts
        reset = np.ones(self.num_envs, dtype=np.bool_) if mask is None else mask
        self._terminated[reset] = self._truncated[reset] = self._ended[reset] = False
        return parts

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One policy step of every arm, all workers at once; ended episodes reset per the autoreset mode."""
        parts = self._step_parts(actions)
        return self._obs.copy(), self._rewards.copy(), self._terminated.copy(), self._truncated.copy(), batch_infos(self, parts)

    def step_each(self, actions: np.ndarray) -> list[tuple[np.ndarray | None, dict[str, Any], dict[str, Any] | None]]:
        """:meth:`JS10VectorEnv.step_each <js10_env.vector.JS10VectorEnv.step_each>` (``same_step``
        only; for :func:`~js10_env.vector.sb3_vec_env`)."""
        check_same_step(self)
        return [final_and_info(parts) for parts in self._step_parts(actions)]

    def _step_parts(self, actions: np.ndarray) -> list[list[dict[str, Any]]]:
        self._check_open()
        arr = self._check_actions(actions)  # type: ignore[arg-type]
        parts: list[list[dict[str, Any]]] = []
        answers = self._exchange("step", dict(enumerate(self._rows(arr))))
        for w, (obs, rewards, terminated, truncated, worker_parts) in enumerate(answers):
            rows = slice(self.offsets[w], self.offsets[w] + self.sizes[w])
            self._obs[rows], self._rewards[rows], self._terminated[rows], self._truncated[rows] = obs, rewards, terminated, truncated
            parts.extend(worker_parts)
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            self._ended[:] = False
        else:
            np.logical_or(self._terminated, self._truncated, out=self._ended)
        return parts

    # The in-process env's checks (they read only num_envs, action_space, autoreset_mode and _ended):
    # the whole batch is checked here before any worker steps.
    _check_actions = JS10VectorEnv._check_actions
    _seeds = JS10VectorEnv._seeds
    _reset_mask = JS10VectorEnv._reset_mask

    # ------------------------------------------------------------------ the arms' attributes
    def get_attr_each(self, name: str, indices: Sequence[int]) -> list[Any]:
        """Attribute ``name`` of each arm in ``indices`` (from its worker)."""
        return self._per_arm("get_attr", indices, lambda arms, local: (name, local))

    def set_attr_each(self, name: str, value: Any, indices: Sequence[int]) -> None:
        """Set attribute ``name`` of each arm in ``indices`` to ``value`` (in its worker)."""
        self.set_attr_values(name, [value] * len(indices), indices)

    def set_attr_values(self, name: str, values: Sequence[Any], indices: Sequence[int]) -> None:
        """Set attribute ``name`` of arm ``indices[j]`` to ``values[j]`` (in its worker)."""
        by_arm = dict(zip((int(i) for i in indices), values, strict=True))
        self._per_arm("set_attr", indices, lambda arms, local: (name, [by_arm[i] for i in arms], local))

    def call_each(self, name: str, indices: Sequence[int], *args: Any, **kwargs: Any) -> list[Any]:
        """Method ``name`` of each arm in ``indices`` called with the arguments (in its worker; its
        attribute where that is not callable, as ``SyncVectorEnv.call``)."""
        return self._per_arm("call", indices, lambda arms, local: (name, args, kwargs, local))

    def _per_arm(self, command: str, indices: Sequence[int], payload: Any) -> list[Any]:
        """``command`` for the arms of ``indices`` on their workers; ``payload(arms, local)`` is a
        worker's message for its arms (their indices in the whole batch, and in the worker)."""
        self._check_open()
        order = [int(i) for i in indices]
        if any(not 0 <= i < self.num_envs for i in order):
            raise InputError(f"indices must be in [0, {self.num_envs}), got {order}")
        by_worker: dict[int, list[int]] = {}
        for i in order:
            w = int(np.searchsorted(self.offsets, i, side="right")) - 1
            by_worker.setdefault(w, []).append(i)
        workers = sorted(by_worker)
        answers = self._exchange(command, {w: payload(by_worker[w], [i - self.offsets[w] for i in by_worker[w]]) for w in workers})
        values: dict[int, Any] = {}
        for w, answer in zip(workers, answers, strict=True):
            for i, value in zip(by_worker[w], answer or [None] * len(by_worker[w]), strict=True):
                values[i] = value
        return [values[i] for i in order]

    # ------------------------------------------------------------------ lifetime
    def close_extras(self, terminate: bool = False, **kwargs: Any) -> None:
        """Ask each worker to close its arms and stop (or stop them at once with ``terminate``)."""
        if not terminate:
            for pipe, process in zip(self._pipes, self._processes, strict=True):
                if process.is_alive():
                    try:
                        pipe.send(("close", None))
                        if pipe.poll(10.0):
                            pipe.recv()
                    except (BrokenPipeError, EOFError, OSError):
                        pass
        for process in self._processes:
            process.join(timeout=0 if terminate else 5.0)
            if process.is_alive():
                process.terminate()
                process.join(timeout=5.0)
        for pipe in self._pipes:
            pipe.close()

    def close(self, **kwargs: Any) -> None:
        if self.closed:
            return
        self.closed = True
        self.close_extras(**kwargs)

    def __del__(self) -> None:
        if not getattr(self, "closed", True):
            self.close(terminate=True)

    def _check_open(self) -> None:
        if self.closed:
            raise WorkerError("this JS10ProcessVectorEnv is closed")
