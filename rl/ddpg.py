"""Goal-conditioned DDPG (reference, sections 2.4.2 and 4.2.4).

An actor ``mu(s, g)`` and a critic ``Q(s, g, a)`` (universal value function approximators,
reference, section 2.5.1) with slowly tracking target networks. The critic regresses on
``y = r + gamma * (1 - done) * Q'(s', g, mu'(s', g))``, clipped to the range of returns of the
sparse ``-1 / 0`` reward, ``[-1 / (1 - gamma), 0]``; the actor follows the critic's action gradient
with an L2 penalty on its (pre-scaled) actions. Exploration adds Gaussian noise to the policy's
action and replaces a share ``random_eps`` of actions by uniform random ones.

All tensors live on the CPU. Observations and goals are normalised with running statistics
(:class:`rl.normalizer.Normalizer`) that are part of the agent's state.

Input features (``features``): ``"raw"`` feeds the env's observation and goal as they are (the
reference's setting). ``"relative"`` first turns them into what a ball controller reads: the
ball's position, its velocities (position differences over the observation's ``dt``; positions
10 ms apart differ by tenths of a millimetre, which normalised absolute positions cannot
resolve), the tilts and any further entries as they are; and the goal relative to the ball
(``goal_xy - ball_xy``, then any velocity part as it is). The features are computed from the raw
observation and goal at every network input, so hindsight relabelling stays exact. Where the
entries sit is the env's :class:`maze.observation.ObsLayout`; the agent keeps it (``obs_layout``)
and its checkpoints record it, so a policy is never fed another observation.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from maze.observation import HISTORY, ObsLayout
from rl.checkpoint import (
    FORMAT,
    FORMAT_VERSION,
    LEGACY_VERSIONS,
    REQUIRED_KEYS,
    SHAPE_KEYS,
    read_payload,
    write_payload,
)
from rl.networks import Actor, Critic, init_linear_layers
from rl.normalizer import Normalizer
from rl.replay import Batch, CheckpointError

log = logging.getLogger(__name__)

FEATURES = ("raw", "relative")
FEATURE_DT = 0.01  # s between the observation's positions of a checkpoint that records no layout

__all__ = ["DDPG", "FORMAT", "FORMAT_VERSION", "LEGACY_VERSIONS", "REQUIRED_KEYS", "SHAPE_KEYS",
           "CheckpointError", "polyak_update"]


def polyak_update(
    params: Iterable[torch.Tensor], target_params: Iterable[torch.Tensor], tau: float
) -> None:
    """In place ``target <- tau * param + (1 - tau) * target`` for each pair of tensors."""
    params, target_params = list(params), list(target_params)
    if len(params) != len(target_params):
        raise ValueError(f"polyak_update: {len(params)} parameters but {len(target_params)} "
                         f"targets")
    with torch.no_grad():  # one fused call per list (torch._foreach_*), same arithmetic
        torch._foreach_mul_(target_params, 1.0 - tau)
        torch._foreach_add_(target_params, params, alpha=tau)


class DDPG:
    """DDPG agent with target networks, normalisers, exploration and checkpoints.

    Args:
        obs_dim: observation features.
        goal_dim: goal features.
        action_dim: action components; actions lie in ``[-1, 1]``.
        hidden_sizes: hidden layer widths of actor and critic.
        actor_lr: Adam learning rate of the actor.
        critic_lr: Adam learning rate of the critic.
        gamma: discount factor per env step.
        tau: Polyak rate of the target networks (1 copies the weights).
        noise_std: standard deviation of the Gaussian exploration noise (action units).
        random_eps: probability of a uniformly random exploration action.
        action_l2: weight of the mean squared action in the actor loss.
        clip_target: clip the critic's target to ``[-1 / (1 - gamma), 0]`` (sparse -1/0 reward).
        norm_eps: standard deviation floor of the normalisers.
        norm_clip: bound of normalised observations and goals.
        features: ``"raw"`` or ``"relative"`` network inputs (module docstring); ``"relative"``
            needs the env's observation layout (at least ``4 * HISTORY`` entries).
        obs_layout: the env's observation layout (an :class:`maze.observation.ObsLayout` or its
            ``as_dict``); None: a history of 4 entries 10 ms apart (older checkpoints). It is
            recorded in checkpoints.
        bc_weight: weight of the behaviour-cloning loss on demonstrated actions (Nair et al.
            2018; 0: none); it applies to the demonstration minibatch of :meth:`update`.
        q_filter: keep the behaviour-cloning term only where the critic rates the demonstrated
            action above the policy's (:meth:`bc_loss`).
        rng: generator for exploration noise; it also seeds the torch generator that initialises
            the networks. Fresh entropy when None.
    """

    def __init__(
        self,
        obs_dim: int,
        goal_dim: int,
        action_dim: int,
        *,
        hidden_sizes: Sequence[int] = (256, 256),
        actor_lr: float = 1e-3,
        critic_lr: float = 1e-3,
        gamma: float = 0.98,
        tau: float = 0.05,
        noise_std: float = 0.2,
        random_eps: float = 0.3,
        action_l2: float = 1.0,
        clip_target: bool = True,
        norm_eps: float = 1e-2,
        norm_clip: float = 5.0,
        features: str = "raw",
        obs_layout: ObsLayout | dict | None = None,
        bc_weight: float = 0.0,
        q_filter: bool = True,
        rng: np.random.Generator | None = None,
    ) -> None:
        if features not in FEATURES:
            raise ValueError(f"features must be one of {FEATURES}, got {features!r}")
        if isinstance(obs_layout, dict):
            obs_layout = ObsLayout.from_dict(obs_layout)
        self.obs_layout = obs_layout
        layout = obs_layout if obs_layout is not None else ObsLayout(HISTORY, FEATURE_DT)
        self._layout = layout
        if features == "relative" and int(obs_dim) < layout.core:
            raise ValueError(f"features='relative' needs observations of at least "
                             f"{layout.core} entries (ball positions and tilts), got {obs_dim}")
        self.features = features
        if not 0.0 <= gamma < 1.0:
            raise ValueError(f"gamma must lie in [0, 1), got {gamma}")
        if not 0.0 < tau <= 1.0:
            raise ValueError(f"tau must lie in (0, 1], got {tau}")
        if not 0.0 <= random_eps <= 1.0 or noise_std < 0:
            raise ValueError(f"bad exploration: noise_std={noise_std}, random_eps={random_eps}")
        self.obs_dim, self.goal_dim, self.action_dim = int(obs_dim), int(goal_dim), int(action_dim)
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        self.actor_lr, self.critic_lr = float(actor_lr), float(critic_lr)
        self.gamma, self.tau = float(gamma), float(tau)
        self.noise_std, self.random_eps = float(noise_std), float(random_eps)
        self.action_l2 = float(action_l2)
        self.clip_target = bool(clip_target)
        if isinstance(bc_weight, bool) or not np.isfinite(bc_weight) or bc_weight < 0:
            raise ValueError(f"bc_weight must be a finite number >= 0, got {bc_weight!r}")
        self.bc_weight, self.q_filter = float(bc_weight), bool(q_filter)
        self.rng = rng if rng is not None else np.random.default_rng()
        self.torch_generator = torch.Generator().manual_seed(int(self.rng.integers(2**63)))

        dims = (self.obs_dim, self.goal_dim, self.action_dim, self.hidden_sizes)
        self.actor, self.actor_target = Actor(*dims), Actor(*dims)
        self.critic, self.critic_target = Critic(*dims), Critic(*dims)
        init_linear_layers(self.actor, self.torch_generator)
        init_linear_layers(self.critic, self.torch_generator)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic_target.load_state_dict(self.critic.state_dict())
        for net in (self.actor_target, self.critic_target):
            net.requires_grad_(False)
        self.actor_optim = torch.optim.Adam(self.actor.parameters(), lr=self.actor_lr)
        self.critic_optim = torch.optim.Adam(self.critic.parameters(), lr=self.critic_lr)
        self.obs_norm = Normalizer(self.obs_dim, eps=norm_eps, clip=norm_clip)
        self.goal_norm = Normalizer(self.goal_dim, eps=norm_eps, clip=norm_clip)
        self.n_updates = 0
        self.n_target_updates = 0

    # ------------------------------------------------------------------ acting
    def config(self) -> dict:
        """The constructor arguments (without ``rng``) as plain values."""
        return {
            "obs_dim": self.obs_dim,
            "goal_dim": self.goal_dim,
            "action_dim": self.action_dim,
            "hidden_sizes": self.hidden_sizes,
            "actor_lr": self.actor_lr,
            "critic_lr": self.critic_lr,
            "gamma": self.gamma,
            "tau": self.tau,
            "noise_std": self.noise_std,
            "random_eps": self.random_eps,
            "action_l2": self.action_l2,
            "clip_target": self.clip_target,
            "norm_eps": self.obs_norm.eps,
            "norm_clip": self.obs_norm.clip,
            **({"features": self.features} if self.features != "raw" else {}),
            **({"bc_weight": self.bc_weight, "q_filter": self.q_filter} if self.bc_weight > 0
               else {}),
            **({"obs_layout": self.obs_layout.as_dict()} if self.obs_layout is not None
               else {}),
        }

    @property
    def layout(self) -> ObsLayout:
        """The observation layout the agent reads (its recorded one, else the default)."""
        return self._layout

    def input_features(self, obs: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The network's features ``(B, obs_dim)``, ``(B, goal_dim)`` of raw observations and
        goals (the same arrays for ``features="raw"``; see the module docstring)."""
        if self.features == "raw":
            return obs, goal
        obs = np.asarray(obs, dtype=np.float64)
        goal = np.asarray(goal, dtype=np.float64)
        lay = self._layout
        n = 2 * lay.history
        pos = obs[..., :n]
        ball = pos[..., n - 2:n]
        vel = (pos[..., 2:] - pos[..., :-2]) / lay.dt  # history - 1 velocities, oldest first
        obs_f = np.concatenate([ball, vel, obs[..., n:]], axis=-1)
        goal_f = goal.copy()
        goal_f[..., :2] = goal[..., :2] - ball
        return obs_f, goal_f

    def _inputs(self, obs: np.ndarray, goal: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalised float32 tensors ``(B, dim)`` from raw observations and goals."""
        obs, goal = self.input_features(obs, goal)
        return (
            torch.from_numpy(self.obs_norm.normalize(obs)),
            torch.from_numpy(self.goal_norm.normalize(goal)),
        )

    def act(self, obs: np.ndarray, goal: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """Action(s) in ``[-1, 1]`` for one ``(obs_dim,)`` or a batch ``(B, obs_dim)`` of inputs.

        Args:
            obs: raw (unnormalised) observation(s).
            goal: desired goal(s), ``(goal_dim,)`` or ``(B, goal_dim)``.
            deterministic: the policy's action without exploration (evaluation).

        Returns:
            float32 action ``(action_dim,)`` or ``(B, action_dim)``, matching the input.

        Raises:
            ValueError: wrong shapes, or NaN / inf in the inputs (a diverged simulation must not
                silently turn into actions).
        """
        obs, goal = np.asarray(obs, dtype=np.float32), np.asarray(goal, dtype=np.float32)
        single = obs.ndim == 1
        obs, goal = np.atleast_2d(obs), np.atleast_2d(goal)
        if obs.shape[1:] != (self.obs_dim,) or goal.shape[1:] != (self.goal_dim,):
            raise ValueError(
                f"act: obs {obs.shape} / goal {goal.shape} do not match obs_dim={self.obs_dim}, "
                f"goal_dim={self.goal_dim}"
            )
        if len(obs) != len(goal):
            raise ValueError(f"act: {len(obs)} observations but {len(goal)} goals")
        for name, x in (("observation", obs), ("goal", goal)):
            if not np.isfinite(x).all():
                raise ValueError(f"act: {name} contains NaN or inf: {x[~np.isfinite(x).all(1)][0]}")
        with torch.no_grad():
            action = self.actor(*self._inputs(obs, goal)).numpy()
        if not deterministic:
            action = action + self.noise_std * self.rng.standard_normal(action.shape)
            action = np.clip(action, -1.0, 1.0)
            random = self.rng.uniform(-1.0, 1.0, size=action.shape)
            use_random = self.rng.random(len(action)) < self.random_eps
            action[use_random] = random[use_random]
        action = action.astype(np.float32)
        return action[0] if single else action

    def update_normalizers(self, obs: np.ndarray, goals: np.ndarray) -> None:
        """Adds observations ``(N, obs_dim)`` and goals ``(M, goal_dim)`` to the statistics
        (``features="raw"``: the features are the inputs themselves)."""
        self.obs_norm.update(obs)
        self.goal_norm.update(goals)

    def observe_episode(self, obs: np.ndarray, achieved_goal: np.ndarray,
                        desired_goal: np.ndarray) -> None:
        """Adds an episode to the normaliser statistics.

        Args:
            obs: ``(L + 1, obs_dim)`` observations.
            achieved_goal: ``(L + 1, goal_dim)`` achieved goals.
            desired_goal: ``(L, goal_dim)`` desired goals.

        With ``features="raw"`` the statistics get the observations and all achieved and desired
        goals (as :meth:`update_normalizers`); with ``"relative"`` the observations' features,
        and the features of each step's desired goal and of the episode's last achieved goal
        (a hindsight goal) as seen from that step.
        """
        if self.features == "raw":
            self.update_normalizers(obs, np.concatenate([achieved_goal, desired_goal]))
            return
        steps = obs[:-1]
        final = np.broadcast_to(achieved_goal[-1], (len(steps), achieved_goal.shape[-1]))
        obs_f, goal_f = self.input_features(steps, desired_goal)
        _, hind_f = self.input_features(steps, final)
        self.obs_norm.update(self.input_features(obs[-1:], achieved_goal[-1:])[0])
        self.obs_norm.update(obs_f)
        self.goal_norm.update(np.concatenate([goal_f, hind_f]))

    # ---------------------------------------------------------------- learning
    def td_target(self, batch: Batch) -> torch.Tensor:
        """Critic targets ``(B,)``: ``r + gamma * (1 - done) * Q'(s', g, mu'(s', g))``, clipped to
        ``[-1 / (1 - gamma), 0]`` when ``clip_target`` (no gradient)."""
        next_obs, goal = self._inputs(batch.next_obs, batch.goal)
        reward = torch.as_tensor(batch.reward, dtype=torch.float32)
        not_done = 1.0 - torch.as_tensor(batch.done, dtype=torch.float32)
        with torch.no_grad():
            next_q = self.critic_target(next_obs, goal, self.actor_target(next_obs, goal))
            target = reward + self.gamma * not_done * next_q
            if self.clip_target:
                target = target.clamp(-1.0 / (1.0 - self.gamma), 0.0)
        return target

    def bc_loss(self, obs: torch.Tensor, goal: torch.Tensor, action: torch.Tensor,
                pi: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """The behaviour-cloning loss on demonstrated actions (Nair et al. 2018, eq. 3-4).

        ``sum_i ||pi(s_i, g_i) - a_i||^2 m_i / B`` over the demonstration minibatch, where the
        Q-filter mask ``m_i`` is 1 where ``Q(s_i, g_i, a_i) > Q(s_i, g_i, pi(s_i, g_i))`` (the
        critic prefers the teacher's action), else 0 (all 1 without ``q_filter``).

        Args:
            obs: ``(B, obs_dim)`` normalised inputs.
            goal: ``(B, goal_dim)`` normalised goals.
            action: ``(B, action_dim)`` demonstrated actions.
            pi: the actor's actions there (computed when None).

        Returns:
            ``(loss, mask)``: the scalar loss (with the actor's gradient) and the ``(B,)`` mask.
        """
        if pi is None:
            pi = self.actor(obs, goal)
        if self.q_filter:
            with torch.no_grad():
                mask = (self.critic(obs, goal, action) > self.critic(obs, goal, pi)).float()
        else:
            mask = torch.ones(len(action))
        loss = ((pi - action).pow(2).sum(dim=1) * mask).mean()
        return loss, mask

    def update(self, batch: Batch, demo: Batch | None = None) -> dict[str, float]:
        """One gradient step of critic and actor on a minibatch (and a demonstration one).

        With ``demo`` the critic regresses on both minibatches together, and the actor's loss
        adds ``bc_weight`` times :meth:`bc_loss` on the demonstrations (Nair et al. 2018).

        Returns:
            ``{"critic": critic_loss, "actor": actor_loss}``, and with demonstrations ``"bc"``
            (the behaviour-cloning loss) and ``"q_filter"`` (the share of demonstrated actions
            it kept).

        Raises:
            ValueError: NaN / inf in the batch.
        """
        batches = [batch] if demo is None else [batch, demo]
        for b in batches:
            for name in ("obs", "goal", "action", "reward", "next_obs", "done"):
                if not np.isfinite(getattr(b, name)).all():
                    raise ValueError(f"update: batch field {name!r} contains NaN or inf")
        if demo is not None:
            both = Batch(**{name: np.concatenate([getattr(batch, name), getattr(demo, name)])
                            for name in ("obs", "goal", "action", "reward", "next_obs", "done",
                                         "relabelled", "episode", "t")})
        else:
            both = batch
        obs, goal = self._inputs(both.obs, both.goal)
        action = torch.as_tensor(both.action, dtype=torch.float32)
        critic_loss = F.mse_loss(self.critic(obs, goal, action), self.td_target(both))
        self.critic_optim.zero_grad()
        critic_loss.backward()
        self.critic_optim.step()

        pi = self.actor(obs, goal)
        actor_loss = -self.critic(obs, goal, pi).mean() + self.action_l2 * pi.pow(2).mean()
        out = {}
        if demo is not None and self.bc_weight > 0:
            n = len(batch.obs)
            bc, mask = self.bc_loss(obs[n:], goal[n:], action[n:], pi[n:])
            actor_loss = actor_loss + self.bc_weight * bc
            out = {"bc": bc.item(), "q_filter": float(mask.mean())}
        self.actor_optim.zero_grad()
        actor_loss.backward()
        self.actor_optim.step()
        # The actor step also filled the critic's gradients; they are zeroed before its next step.
        self.n_updates += 1
        return {"critic": critic_loss.item(), "actor": actor_loss.item(), **out}

    def update_targets(self) -> None:
        """Moves both target networks towards the online networks by ``tau``."""
        polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
        polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
        self.n_target_updates += 1

    # ------------------------------------------------------------------- state
    def state_dict(self) -> dict:
        """Everything needed to continue exactly: networks, optimisers, normalisers, counters and
        the numpy / torch generator states (tensors and plain values only)."""
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_optim": self.actor_optim.state_dict(),
            "critic_optim": self.critic_optim.state_dict(),
            "obs_norm": self.obs_norm.state_dict(),
            "goal_norm": self.goal_norm.state_dict(),
            "n_updates": self.n_updates,
            "n_target_updates": self.n_target_updates,
            "rng_state": self.rng.bit_generator.state,
            "torch_generator_state": self.torch_generator.get_state(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restores a :meth:`state_dict` of an agent with the same network shapes."""
        for name in ("actor", "critic", "actor_target", "critic_target"):
            getattr(self, name).load_state_dict(state[name])
        self.actor_optim.load_state_dict(state["actor_optim"])
        self.critic_optim.load_state_dict(state["critic_optim"])
        self.obs_norm.load_state_dict(state["obs_norm"])
        self.goal_norm.load_state_dict(state["goal_norm"])
        self.n_updates = int(state["n_updates"])
        self.n_target_updates = int(state["n_target_updates"])
        self.rng.bit_generator.state = state["rng_state"]
        self.torch_generator.set_state(state["torch_generator_state"])

    def save(self, path: str | Path, extra: dict | None = None) -> None:
        """Writes config, state and ``extra`` (e.g. training progress) to a ``.pt`` file.

        ``extra`` must hold tensors and plain Python values only. The file carries the checksum
        of its content (:mod:`rl.checkpoint`), verified on every load. It is written beside
        ``path`` and moved over it, so a run killed while saving keeps the previous checkpoint.
        """
        self.write_payload(path, {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "config": self.config(),
            "agent": self.state_dict(),
            "extra": dict(extra) if extra is not None else {},
        })

    @staticmethod
    def write_payload(path: str | Path, payload: dict) -> None:
        """Writes a checkpoint ``payload`` (without ``checksum``) with its checksum, atomically
        (:func:`rl.checkpoint.write_payload`)."""
        write_payload(path, payload)

    @staticmethod
    def read_checkpoint(path: str | Path) -> dict:
        """Reads and checks a checkpoint file written by :meth:`save`
        (:func:`rl.checkpoint.read_payload`).

        Only tensors and plain values are unpickled (``weights_only=True``), so a file cannot run
        code when loaded. The content checksum is verified; a file of the legacy format version
        1 (no checksum) is accepted with a warning (``python -m experiments.checkpoint seal``
        adds one).

        Raises:
            FileNotFoundError: no such file.
            CheckpointError: not a readable checkpoint of this format, a checksum that does not
                match its content, or a missing ``config`` / ``agent`` / ``extra`` entry.
        """
        return read_payload(path)

    def load(self, path: str | Path) -> dict:
        """Loads a checkpoint into this agent and returns its ``extra`` dict.

        Raises:
            CheckpointError: unreadable file, or network shapes (obs / goal / action dims, hidden
                sizes) that differ from this agent's; the message names the file and the field.
        """
        payload = self.read_checkpoint(path)
        config, mine = payload["config"], self.config()
        if config.get("features", "raw") != self.features:
            raise CheckpointError(
                f"checkpoint {path}: features {config.get('features', 'raw')!r} do not match "
                f"the agent's {self.features!r}")
        for key in SHAPE_KEYS:
            theirs = config[key]
            if key == "hidden_sizes" and isinstance(theirs, list | tuple):
                theirs = tuple(theirs)
            if theirs != mine[key]:
                raise CheckpointError(
                    f"checkpoint {path}: {key} {theirs} does not match the agent's {mine[key]}"
                )
        for key in mine.keys() - set(SHAPE_KEYS):
            if config.get(key) != mine[key]:
                log.warning("checkpoint %s: %s=%r differs from the agent's %r", path, key,
                            config.get(key), mine[key])
        try:
            self.load_state_dict(payload["agent"])
        except (KeyError, RuntimeError, ValueError, TypeError, AttributeError, IndexError) as err:
            raise CheckpointError(f"checkpoint {path}: inconsistent agent state ({err})") from err
        return payload["extra"]

    @classmethod
    def from_checkpoint(cls, path: str | Path, rng: np.random.Generator | None = None) -> DDPG:
        """Builds an agent with the checkpoint's stored config and loads its state into it."""
        config = dict(cls.read_checkpoint(path)["config"])
        try:
            agent = cls(**config, rng=rng)
        except (TypeError, ValueError) as err:
            raise CheckpointError(f"checkpoint {path}: its config does not build an agent "
                                  f"({err})") from err
        agent.load(path)
        return agent
