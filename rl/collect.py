"""Episodes from several environments at once: Gymnasium's vector API, one actor call per step.

:class:`VectorCollector` steps a ``gymnasium.vector.VectorEnv`` (``SyncVectorEnv`` in one process
or ``AsyncVectorEnv`` with a worker process per env; both with ``autoreset_mode=SAME_STEP``) in
lockstep: each step the actor chooses the actions of all ``N`` envs in one batched forward pass,
and every env's transitions go to its own episode record. An episode that ends is handed out
whole (the order among episodes that end on the same step is the env index), and that env has
already been reset by the vector env. Episodes still running when enough have ended are kept and
continued by the next :meth:`VectorCollector.collect`; :meth:`VectorCollector.restart` drops them
and resets every env (the training loop does so at each checkpoint, so a resumed run goes on
exactly).

With the same seeds the same transitions come out in the same order: the envs draw their
randomness from their own generators and the agent's exploration noise from its generator, one
batch per step.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv, VectorEnv

__all__ = ["VectorCollector", "env_rng_states", "make_vector_env", "set_env_rng_states"]


def make_vector_env(make_env, n_envs: int, asynchronous: bool = False) -> VectorEnv:
    """``n_envs`` copies of ``make_env()`` behind Gymnasium's vector API (autoreset SAME_STEP).

    Args:
        make_env: a function of no arguments that builds one goal env (picklable for
            ``asynchronous``: a module-level function or a ``functools.partial`` of one).
        n_envs: envs stepped together.
        asynchronous: one worker process per env (``AsyncVectorEnv``) instead of all in this
            process (``SyncVectorEnv``).
    """
    if int(n_envs) != n_envs or n_envs < 1:
        raise ValueError(f"n_envs must be a positive integer, got {n_envs!r}")
    fns = [make_env] * int(n_envs)
    if asynchronous:
        return AsyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP, context="spawn",
                              observation_mode="different")
    # "different": the envs play different layouts, so their observation bounds differ
    return SyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP, observation_mode="different")


def env_rng_states(env: gym.Env | VectorEnv) -> list[dict]:
    """The bit-generator state of each env's top generator (one entry for a single env)."""
    if isinstance(env, VectorEnv):
        return [g.bit_generator.state for g in env.get_attr("np_random")]
    return [env.unwrapped.np_random.bit_generator.state]


def set_env_rng_states(env: gym.Env | VectorEnv, states: list[dict]) -> None:
    """Restores :func:`env_rng_states` into ``env``.

    Raises:
        ValueError: a different number of states than envs.
    """
    if isinstance(env, VectorEnv):
        if len(states) != env.num_envs:
            raise ValueError(f"{len(states)} generator states for {env.num_envs} envs")
        gens = []
        for state in states:
            g = np.random.default_rng()
            g.bit_generator.state = state
            gens.append(g)
        env.set_attr("np_random", gens)
        return
    if len(states) != 1:
        raise ValueError(f"{len(states)} generator states for one env")
    env.unwrapped.np_random.bit_generator.state = states[0]


class VectorCollector:
    """Whole episodes from a vector env of goal envs, with batched actions.

    Args:
        env: a ``gymnasium.vector.VectorEnv`` with dict observations (``observation``,
            ``achieved_goal``, ``desired_goal``) and ``autoreset_mode=SAME_STEP``.
        max_steps: longest episode, agent steps; a longer one raises (give the envs a limit).
    """

    def __init__(self, env: VectorEnv, max_steps: int) -> None:
        mode = env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"VectorCollector needs autoreset_mode=SAME_STEP, got {mode}")
        self.env = env
        self.n_envs = int(env.num_envs)
        self.max_steps = int(max_steps)
        self.n_steps = 0  # agent steps taken through this collector (all envs)
        self._obs: dict | None = None
        self._episodes: list[dict[str, list]] = []

    def restart(self) -> None:
        """Drops running episodes and resets every env (without a seed: each env's generator
        goes on)."""
        obs, _ = self.env.reset()
        self._obs = obs
        self._episodes = [self._new(obs, i) for i in range(self.n_envs)]

    @staticmethod
    def _new(obs: dict, i: int) -> dict[str, list]:
        return {"obs": [obs["observation"][i]], "achieved_goal": [obs["achieved_goal"][i]],
                "desired_goal": [], "action": [], "reward": [], "terminated": []}

    def collect(self, agent, n_episodes: int, deterministic: bool = False) -> list[dict]:
        """Steps all envs until ``n_episodes`` episodes have ended; returns them.

        Args:
            agent: anything with ``act(obs (N, obs_dim), goal (N, goal_dim), deterministic)``
                returning ``(N, action_dim)`` actions (:class:`rl.DDPG`).
            n_episodes: episodes to return.
            deterministic: the policy's actions without exploration.

        Returns:
            Episodes as :func:`rl.train.rollout` returns them: ``obs (L+1, obs_dim)``,
            ``achieved_goal (L+1, goal_dim)``, ``desired_goal (L, goal_dim)``, ``action (L,
            action_dim)``, ``reward (L,)``, ``terminated (L,)``, ``success`` (0-d bool) and
            ``env`` (the index of the env that played it).
        """
        if self._obs is None:
            self.restart()
        done: list[dict] = []
        while len(done) < n_episodes:
            obs = self._obs
            actions = np.asarray(agent.act(obs["observation"], obs["desired_goal"],
                                           deterministic=deterministic), dtype=np.float32)
            nxt, reward, terminated, truncated, info = self.env.step(actions)
            self.n_steps += self.n_envs
            ended = np.logical_or(terminated, truncated)
            final_obs = info.get("final_obs") if ended.any() else None
            for i in range(self.n_envs):
                ep = self._episodes[i]
                ep["desired_goal"].append(obs["desired_goal"][i])
                ep["action"].append(actions[i])
                ep["reward"].append(float(reward[i]))
                ep["terminated"].append(bool(terminated[i]))
                if ended[i]:
                    last = final_obs[i]
                    ep["obs"].append(last["observation"])
                    ep["achieved_goal"].append(last["achieved_goal"])
                    success = bool(info["final_info"]["is_success"][i])
                    done.append(self._finish(ep, success, i))
                    self._episodes[i] = self._new(nxt, i)
                else:
                    ep["obs"].append(nxt["observation"][i])
                    ep["achieved_goal"].append(nxt["achieved_goal"][i])
                    if len(ep["action"]) >= self.max_steps:
                        raise ValueError(
                            f"episode exceeded max_episode_steps={self.max_steps} without "
                            f"ending; give the env a time limit of at most that many steps")
            self._obs = nxt
        return done[:n_episodes] if deterministic else done

    @staticmethod
    def _finish(ep: dict[str, list], success: bool, i: int) -> dict:
        return {
            "obs": np.asarray(ep["obs"], dtype=np.float32),
            "achieved_goal": np.asarray(ep["achieved_goal"], dtype=np.float32),
            "desired_goal": np.asarray(ep["desired_goal"], dtype=np.float32),
            "action": np.asarray(ep["action"], dtype=np.float32),
            "reward": np.asarray(ep["reward"], dtype=np.float32),
            "terminated": np.asarray(ep["terminated"], dtype=bool),
            "success": np.asarray(success),
            "env": i,
        }
