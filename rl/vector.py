"""Several envs per worker process: a vector env that scales with the cores, not the envs.

Gymnasium's ``AsyncVectorEnv`` gives every env a process of its own and exchanges one message
per env per step. An env step of ours is about 0.1-0.15 ms, the same order as a message through
a pipe, so with 8 envs on 2 cores the messages and the switching between 9 processes cost more
than the steps (``python -m experiments.bench rl`` measured 0.5 x one env).
:class:`ShardedVectorEnv` splits the envs into one shard per core instead: each worker process
steps its shard with a
``SyncVectorEnv`` and answers with one message per step for all of them (observations, rewards,
flags and infos of the shard, stacked), so a step costs ``workers`` messages, whatever the
number of envs (the batching of EnvPool and of SB3's ``SubprocVecEnv`` with several envs per
process).

The API is Gymnasium's ``VectorEnv`` with ``autoreset_mode=SAME_STEP`` (what
:class:`rl.collect.VectorCollector` needs): the same observations, rewards, flags and infos as a
``SyncVectorEnv`` of the same envs, env ``i`` seeded ``seed + i`` on a seeded reset.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import traceback
from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv
from gymnasium.vector.utils import batch_differing_spaces

__all__ = ["ShardedVectorEnv", "default_workers"]


def default_workers(n_envs: int) -> int:
    """One worker per core (``os.cpu_count()``), at most one per env."""
    return max(1, min(int(n_envs), os.cpu_count() or 1))


def _worker(pipe, fns: list[Callable[[], gym.Env]]) -> None:
    """Steps one shard of envs on the commands from ``pipe`` until ``close``."""
    env = None
    try:
        env = SyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP,
                            observation_mode="different")
        pipe.send(("ok", ([e.observation_space for e in env.envs], env.single_action_space,
                          env.metadata)))
        while True:
            cmd, arg = pipe.recv()
            if cmd == "step":
                out = env.step(arg)
            elif cmd == "reset":
                out = env.reset(**arg)
            elif cmd == "get_attr":
                out = env.get_attr(arg)
            elif cmd == "set_attr":
                out = env.set_attr(*arg)
            elif cmd == "call":
                name, args, kwargs = arg
                out = env.call(name, *args, **kwargs)
            elif cmd == "close":
                pipe.send(("ok", None))
                break
            else:
                raise ValueError(f"unknown command {cmd!r}")
            pipe.send(("ok", out))
    except (KeyboardInterrupt, EOFError):
        pass
    except Exception as exc:  # the main process re-raises it with the worker's traceback
        pipe.send(("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"))
    finally:
        if env is not None:
            env.close()
        pipe.close()


def _merge_info(parts: list[tuple[int, int, dict]], n: int) -> dict:
    """One info dict of ``n`` envs from the shards' (offset, size, info) dicts: arrays placed
    at their envs, with the defaults Gymnasium's vector envs use elsewhere (0, False, None)."""
    out: dict = {}
    for offset, size, info in parts:
        for key, value in info.items():
            if isinstance(value, dict):
                sub = out.setdefault(key, [])
                sub.append((offset, size, value))
                continue
            arr = np.asarray(value)
            if key not in out:
                out[key] = (np.full(n, None, dtype=object) if arr.dtype == object else
                            np.zeros((n, *arr.shape[1:]), dtype=arr.dtype))
            out[key][offset:offset + size] = arr
    for key, value in out.items():
        if isinstance(value, list):
            out[key] = _merge_info(value, n)
    return out


class ShardedVectorEnv(VectorEnv):
    """``len(env_fns)`` envs stepped in ``workers`` processes, a shard of envs each.

    Args:
        env_fns: functions of no arguments that build the envs (picklable: module-level
            functions or ``functools.partial`` of them).
        workers: worker processes (default one per core, at most one per env).
        context: the ``multiprocessing`` start method (``spawn``: safe with PyBullet).

    Raises:
        RuntimeError: a worker failed (its traceback in the message).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], workers: int | None = None,
                 context: str = "spawn") -> None:
        fns = list(env_fns)
        if not fns:
            raise ValueError("ShardedVectorEnv needs at least one env function")
        self.num_envs = len(fns)
        self.env_fns = fns  # as AsyncVectorEnv: a copy of an env can be built here
        w = default_workers(len(fns)) if workers is None else int(workers)
        if w < 1 or w > len(fns):
            raise ValueError(f"workers must lie in [1, {len(fns)}], got {workers!r}")
        bounds = np.linspace(0, len(fns), w + 1).round().astype(int)
        self._shards = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        ctx = mp.get_context(context)
        self._pipes, self._procs = [], []
        for a, b in self._shards:
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker, args=(child, fns[a:b]), daemon=True)
            proc.start()
            child.close()
            self._pipes.append(parent)
            self._procs.append(proc)
        self.closed = False
        spaces, actions, metas = [], None, None
        for part in self._gather():
            spaces += part[0]
            actions, metas = part[1], part[2]
        self.single_observation_space = spaces[0]
        self.observation_space = batch_differing_spaces(spaces)
        self.single_action_space = actions
        self.action_space = gym.vector.utils.batch_space(actions, self.num_envs)
        self.metadata = {**dict(metas or {}), "autoreset_mode": AutoresetMode.SAME_STEP}
        self.workers = w

    # ------------------------------------------------------------------ messages
    def _gather(self) -> list:
        out, error = [], None
        for pipe in self._pipes:
            status, value = pipe.recv()
            if status == "error" and error is None:
                error = value
            out.append(value)
        if error is not None:
            self.close(terminate=True)
            raise RuntimeError(f"a ShardedVectorEnv worker failed: {error}")
        return out

    def _send_all(self, cmd: str, args: list) -> list:
        for pipe, arg in zip(self._pipes, args, strict=True):
            pipe.send((cmd, arg))
        return self._gather()

    def _split(self, values) -> list:
        return [values[a:b] for a, b in self._shards]

    def _stack(self, parts: list):
        first = parts[0]
        if isinstance(first, dict):
            return {k: np.concatenate([p[k] for p in parts]) for k in first}
        return np.concatenate(parts)

    # ------------------------------------------------------------------ VectorEnv
    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} envs")
        args = [{"seed": s, "options": options} for s in self._split(seeds)]
        parts = self._send_all("reset", args)
        obs = self._stack([p[0] for p in parts])
        info = _merge_info([(a, b - a, p[1]) for (a, b), p in zip(self._shards, parts,
                                                                strict=True)], self.num_envs)
        return obs, info

    def step(self, actions):
        parts = self._send_all("step", self._split(np.asarray(actions)))
        obs = self._stack([p[0] for p in parts])
        reward = np.concatenate([p[1] for p in parts])
        terminated = np.concatenate([p[2] for p in parts])
        truncated = np.concatenate([p[3] for p in parts])
        info = _merge_info([(a, b - a, p[4]) for (a, b), p in zip(self._shards, parts,
                                                                strict=True)], self.num_envs)
        return obs, reward, terminated, truncated, info

    def get_attr(self, name: str) -> tuple:
        return tuple(v for part in self._send_all("get_attr", [name] * len(self._pipes))
                     for v in part)

    def set_attr(self, name: str, values) -> None:
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"{len(values)} values of {name} for {self.num_envs} envs")
        self._send_all("set_attr", [(name, list(v)) for v in self._split(list(values))])

    def call(self, name: str, *args, **kwargs) -> tuple:
        return tuple(v for part in self._send_all("call", [(name, args, kwargs)]
                                                  * len(self._pipes)) for v in part)

    def close_extras(self, terminate: bool = False, **kwargs) -> None:
        for pipe, proc in zip(self._pipes, self._procs, strict=True):
            if not terminate and proc.is_alive():
                try:
                    pipe.send(("close", None))
                    pipe.recv()
                except (BrokenPipeError, EOFError, OSError):
                    pass
            pipe.close()
        for proc in self._procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
