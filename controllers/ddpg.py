"""A learnt low-level controller: our DDPG policy (reference, section 4.2.4).

The policy is goal-conditioned (a universal value function approximator): it reads the env's
observation vector and a goal, here the current waypoint or the plan follower's reference. The
shipped policy, ``checkpoints/ddpg_track_follow_residual.pt``, sees the board around the ball
(rays to walls and holes), chooses every 20 ms and was trained to track the plan follower's
reference along hard boards' courses as a residual over ``cmpc`` (``python -m experiments.train
task=track_follow rl=ddpg_follow +variant=rays_residual task.residual.scale=0.25``,
docs/learning.md); the earlier policies, ``checkpoints/ddpg_track.pt`` (hops, ``task=track``),
``ddpg_track_courses.pt`` (hops along hard courses), ``ddpg_track_dr.pt`` (randomised physics),
the velocity-goal policy ``checkpoints/ddpg_local_vel.pt`` (``task=local_vel``) and the
reference's position-goal policy ``checkpoints/ddpg_local.pt`` (``task=local``) still load with
``controller.checkpoint=<file>``, and any other file the same way.

A checkpoint is checked before it acts: its checksum (:mod:`rl.checkpoint`), and its
observation, goal and action sizes against the env's. A policy trained without the map acts on
an env that appends one (the map-free entries come first); any other size difference is refused.

A policy trained with velocity goals (``task=local_vel``: goals ``(x, y, vx, vy)``) is told
where to be and how fast. Given the plan follower's moving reference (``act(obs, target_xy,
reference=ref)``, a :class:`controllers.cmpc.Reference`) its goal is the first reference point
at least ``lead`` metres from the ball (the last one when none is that far: near the goal, where
the reference brakes to rest) with the reference's velocity there. Without a reference it is the
waypoint at rest when the waypoint is at most ``max_hop`` metres away (the hops the policy was
trained on are 1.5-10 cm); a farther waypoint is approached through intermediate goals, as in
the chained hops of training: a point ``max_hop`` ahead on the line to it, passed at
``min(cruise_speed, sqrt(2 brake_accel (d - max_hop)))`` towards it (``d`` the distance to the
waypoint) and kept until the ball reaches or passes it, so the ball brakes to rest at every
waypoint. A
position-only policy gets that reference point, or the waypoint, as its ``(x, y)`` goal.

A policy that sees the local geometry (its observation layout holds the blocks of a
:class:`maze.observation.Sensing`: rays to walls and holes, or a patch) acts on an env that does
not append them: the controller computes them itself on the board's geometry (the env's, or the
one :meth:`DdpgController.set_geometry` gives, as the evaluation library does for every layout),
with the one function the env uses. A *residual* policy (its checkpoint's ``extra["residual"]``:
``{"base": "cmpc", "scale": s, "params": {...}}``) adds ``s`` times its action to the base low
level's, which gets the same target and reference (Johannink et al. 2019, residual RL).

A policy trained to *track* the follower's reference (``task=track_follow``: its checkpoint's
``extra["goal"]`` is ``{"ahead_steps": n}``) is handed, instead of the point ``lead`` ahead, the
reference's point and velocity ``n`` control steps on (:func:`ahead_goal`): where the ball
should be when the policy next chooses (``n`` = the action repeat), the goal it was trained on.
Its plan follower then starts the reference ``extra["goal"]["boost"]`` m/s faster than the ball
(``reference_boost``), as in training (:mod:`rl.tracking`): the goal asks for a little more
speed than the ball has, up to the speed profile. Without a reference (no plan follower) it
tracks a straight one to the waypoint (:meth:`DdpgController.straight_reference`).

The episode's own goal (``obs["desired_goal"]``) is approached slowly: a policy trained to be
within 1 cm *and* slow brakes as late as it can, inside the 1 cm disc, so it would enter the disc
fast. Within ``creep_distance`` of that goal (when the waypoint or the reference's point is the
goal itself) the goal handed to the policy is the point ``creep_offset`` metres short of it on
the line from the ball, passed at ``creep_speed`` towards it: the ball enters the disc slowly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from controllers.base import HISTORY, Controller, Physics
from maze.observation import ObsLayout, Sensing

DEFAULT_CHECKPOINT = "checkpoints/ddpg_track_follow_residual.pt"
DEFAULT_LEAD = 0.03  # m: how far ahead of the ball the reference point taken as the goal lies
DEFAULT_MAX_HOP = 0.06  # m: farthest goal handed to a velocity-goal policy without a reference
DEFAULT_CRUISE = 0.15  # m/s: speed of the intermediate goal on the way to a far waypoint
DEFAULT_BRAKE = 0.3  # m/s^2: braking behind that speed (the training task's goal_accel)
DEFAULT_CREEP_DISTANCE = 0.04  # m from the episode's goal where the slow approach starts
DEFAULT_CREEP_OFFSET = 0.008  # m short of the episode's goal: the slow approach's goal point
DEFAULT_CREEP_SPEED = 0.02  # m/s towards the episode's goal at that point
DEFAULT_SIGHT_MARGIN = None  # m: off (see sight_margin)
STRAIGHT_SPEED, STRAIGHT_ACCEL = 0.25, 0.3  # m/s, m/s^2: a straight reference to a waypoint
ROOT = Path(__file__).resolve().parents[1]  # the project root, where checkpoints/ lives
TRAIN_COMMAND = (f"python -m experiments.train task=track_follow rl=ddpg_follow "
                 f"+variant=rays_residual task.residual.scale=0.25 task.budget.n_epochs=5 "
                 f"export={DEFAULT_CHECKPOINT}")
VEL_COMMAND = ("python -m experiments.train task=local_vel rl=ddpg_vel "
               "export=checkpoints/ddpg_local_vel.pt")
MAP_FREE_OBS = 4 * HISTORY  # ball positions and board tilts, before any map entries


def ahead_goal(reference, steps: int) -> np.ndarray:
    """The tracking goal ``(x, y, vx, vy)`` (float64) of a reference: its position and velocity
    ``steps`` control steps on (``reference.pos[steps - 1]``: the reference starts one step
    ahead), or its last point when it is shorter."""
    pos = np.asarray(reference.pos, dtype=np.float64).reshape(-1, 2)
    vel = np.asarray(reference.vel, dtype=np.float64).reshape(-1, 2)
    k = min(int(steps), len(pos)) - 1
    return np.concatenate([pos[k], vel[k]])


class MissingCheckpoint(FileNotFoundError):
    """No policy checkpoint where the ddpg controller looks for one."""


class DdpgController(Controller):
    """Act with a trained DDPG actor (deterministic, no exploration noise).

    A policy trained with an action repeat (``task.action_repeat`` of ``experiments.train``)
    chose a tilt every few env steps; it is run the same way here: the action is held for
    ``action_repeat`` steps, and chosen afresh earlier when the target changes.

    Args:
        physics: the board's physics (only ``max_tilt`` and ``dt`` matter: the policy acts in
            action units directly).
        checkpoint: path of a ``rl.DDPG`` checkpoint (``.pt``). A relative path that does not
            exist from the working directory is also looked up from the project root.
        action_repeat: env steps each action is held; None takes the checkpoint's
            ``extra["action_repeat"]`` (1 when absent).
        env: the env the policy will act on; its observation, goal and action shapes are
            checked against the checkpoint's. Without it the observation size is checked on
            the first :meth:`act`. A velocity-goal policy (goal size 4) acts on an env with
            position goals (size 2), as a plan follower's env has: the controller makes the
            velocity part of the goal itself.
        lead: metres ahead of the ball of the reference point that becomes the goal when a
            moving reference is given.
        max_hop: without a reference, the farthest goal of a velocity-goal policy, m.
        cruise_speed: without a reference, the speed of the intermediate goal towards a far
            waypoint, m/s.
        brake_accel: the braking behind that speed, m/s^2.
        creep_distance: metres from the episode's goal where the slow approach starts (0: off).
        creep_offset: metres short of the episode's goal of the slow approach's goal point.
        creep_speed: its speed towards the episode's goal, m/s.
        sight_margin: with a moving reference, the goal is the farthest of its points up to
            ``lead`` that the ball centre reaches on a straight line keeping its radius plus
            this from walls and this outside holes (the hops of training are in such clear
            sight; the reference's point 3 cm ahead at a turn is often not: the straight line
            cuts the corner, over a hole); None (the default): the point at ``lead`` as it
            is. (On ``boards/wooden_easy`` it did not prevent the fall the policies make: the
            ball drifts 2 mm off a plan that passes 1.5 mm from a hole's edge.)
        ahead_steps: with a moving reference, hand a velocity-goal policy the reference's
            point ``ahead_steps`` control steps on (:func:`ahead_goal`) instead of the point
            ``lead`` ahead, and no slow approach; None takes the checkpoint's
            ``extra["goal"]["ahead_steps"]`` (a tracking policy's), absent: ``lead``.

    Raises:
        MissingCheckpoint: no file at ``checkpoint``; the message says how to train one.
        rl.CheckpointError: the file is not a readable DDPG checkpoint, is damaged (checksum),
            or its sizes differ from the env's (the message names the file and both shapes).
    """

    name = "ddpg"

    def __init__(self, physics: Physics, checkpoint: str = DEFAULT_CHECKPOINT,
                 action_repeat: int | None = None, env=None, lead: float = DEFAULT_LEAD,
                 max_hop: float = DEFAULT_MAX_HOP, cruise_speed: float = DEFAULT_CRUISE,
                 brake_accel: float = DEFAULT_BRAKE,
                 creep_distance: float = DEFAULT_CREEP_DISTANCE,
                 creep_offset: float = DEFAULT_CREEP_OFFSET,
                 creep_speed: float = DEFAULT_CREEP_SPEED,
                 sight_margin: float | None = DEFAULT_SIGHT_MARGIN,
                 ahead_steps: int | None = None) -> None:
        super().__init__(physics)
        path = Path(checkpoint)
        if not path.is_file() and not path.is_absolute() and (ROOT / path).is_file():
            path = ROOT / path
        if not path.is_file():
            raise MissingCheckpoint(
                f"ddpg controller: no policy checkpoint at {path}; train one with "
                f"`{TRAIN_COMMAND}` (the velocity-goal skill without the board's geometry: "
                f"`{VEL_COMMAND}`) or give another file with controller.checkpoint=<file.pt>"
            )
        from rl.checkpoint import check_env_dims
        from rl.ddpg import DDPG

        self.checkpoint = path
        payload = DDPG.read_checkpoint(path)  # checksum verified
        self.agent = DDPG.from_checkpoint(path, rng=np.random.default_rng(0))
        self.sensing = Sensing.from_layout(self.agent.layout, physics.radius)
        self._sense = False  # whether this controller computes the sensing blocks itself
        self.geometry = None
        if env is not None:
            self.geometry = env.unwrapped.maze.geometry
            env_layout = getattr(env.unwrapped, "obs_layout", None)
            view = env
            if self.sensing is not None and env_layout is not None and \
                    Sensing.from_layout(env_layout) is None:
                self._sense = True
                view = _SensedView(env, self.sensing)
            with_map = bool(getattr(env.unwrapped, "include_map", False))
            check_env_dims(path, payload["config"], view,
                           map_free_obs=MAP_FREE_OBS if with_map else None,
                           velocity_goal_ok=True)
        elif self.sensing is not None:
            self._sense = True
        residual = payload["extra"].get("residual")
        self.base = None
        self.residual_scale = 0.0
        if residual:
            from controllers import make_controller

            self.base = make_controller(str(residual["base"]), env=env, physics=physics,
                                        **dict(residual.get("params") or {}))
            self.residual_scale = float(residual["scale"])
        if ahead_steps is None:
            ahead_steps = (payload["extra"].get("goal") or {}).get("ahead_steps")
        if ahead_steps is not None and (isinstance(ahead_steps, bool) or not isinstance(
                ahead_steps, int | np.integer) or ahead_steps < 1):
            raise ValueError(f"ddpg controller: ahead_steps must be a positive integer or None, "
                             f"got {ahead_steps!r}")
        self.ahead_steps = None if ahead_steps is None else int(ahead_steps)
        # a tracking policy's reference starts this much faster than the ball (PlanFollower)
        self.reference_boost = float((payload["extra"].get("goal") or {}).get("boost", 0.0)) \
            if self.ahead_steps is not None else 0.0
        if action_repeat is None:
            action_repeat = payload["extra"].get("action_repeat") or 1
        if isinstance(action_repeat, bool) or not isinstance(action_repeat, int | float) or \
                int(action_repeat) != action_repeat or action_repeat < 1:
            raise ValueError(f"ddpg controller: action_repeat must be a positive integer, got "
                             f"{action_repeat!r}")
        self.action_repeat = int(action_repeat)
        for key, value in (("lead", lead), ("max_hop", max_hop), ("cruise_speed", cruise_speed),
                           ("brake_accel", brake_accel), ("creep_distance", creep_distance),
                           ("creep_offset", creep_offset), ("creep_speed", creep_speed)):
            if isinstance(value, bool) or not isinstance(value, int | float) or \
                    not np.isfinite(value) or value < 0:
                raise ValueError(f"ddpg controller: {key} must be a non-negative number, got "
                                 f"{value!r}")
        self.lead, self.max_hop = float(lead), float(max_hop)
        self.cruise_speed, self.brake_accel = float(cruise_speed), float(brake_accel)
        self.creep_distance, self.creep_offset = float(creep_distance), float(creep_offset)
        self.creep_speed = float(creep_speed)
        if sight_margin is not None and not (np.isfinite(sight_margin) and sight_margin >= 0):
            raise ValueError(f"ddpg controller: sight_margin must be a number >= 0 or None, got "
                             f"{sight_margin!r}")
        self.sight_margin = None if sight_margin is None else float(sight_margin)
        self.radius = physics.radius
        self.velocity_goals = self.agent.goal_dim == 4
        self._held: np.ndarray | None = None
        self._held_goal: np.ndarray | None = None
        self._held_target: np.ndarray | None = None
        self._sub: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._age = 0

    def set_geometry(self, geometry) -> None:
        """The board the policy senses (and the base low level of a residual policy sees)."""
        self.geometry = geometry
        if self.base is not None and hasattr(self.base, "set_geometry"):
            self.base.set_geometry(geometry)

    def policy_observation(self, obs: dict) -> np.ndarray:
        """The observation vector the policy reads: the env's, with the sensing blocks computed
        here when the env does not append them (float32 ``(obs_dim,)``)."""
        vec = np.asarray(obs["observation"], dtype=np.float32)
        if self._sense:
            if self.geometry is None:
                raise ValueError(f"ddpg controller: the policy {self.checkpoint} senses the board "
                                 f"({', '.join(n for n, _ in self.sensing.extras())}); give it "
                                 f"the env or set_geometry(geometry)")
            lay = self.agent.layout
            ball = vec[lay.slice("ball")]
            vec = np.concatenate([vec[:MAP_FREE_OBS],
                                  self.sensing.features(self.geometry, ball)]).astype(np.float32)
        return vec

    def reset(self, obs: dict) -> None:
        super().reset(obs)
        if self.base is not None:
            self.base.reset(obs)
        self._held, self._held_goal, self._held_target, self._age = None, None, None, 0
        self._sub = None

    def goal(self, obs: dict, target_xy, reference=None) -> np.ndarray:
        """The policy's goal, float32 ``(2,)`` or ``(4,)`` (the checkpoint's goal size).

        Args:
            obs: the env's dict observation.
            target_xy: ``(2,)`` the current waypoint, m.
            reference: None, or the moving reference (``pos (H, 2)``, ``vel (H, 2)``): its first
                point at least :attr:`lead` metres from the ball (else its last) with its
                velocity.
        """
        ball = np.asarray(obs["observation"], dtype=np.float64)[self.agent.layout.slice("ball")]
        if reference is None and self.ahead_steps is not None and self.velocity_goals:
            reference = self.straight_reference(obs, target_xy)
        if reference is None:
            pos, vel = self.target(target_xy), np.zeros(2)
            dist = float(np.hypot(*(pos - ball)))
            if self.velocity_goals and dist > self.max_hop:
                pos, vel = self._stage(ball, pos, dist)
            else:
                self._sub = None
        elif self.ahead_steps is not None and self.velocity_goals:  # a tracking policy
            return ahead_goal(reference, self.ahead_steps).astype(np.float32)
        else:
            ref_pos = np.asarray(reference.pos, dtype=np.float64).reshape(-1, 2)
            ref_vel = np.asarray(reference.vel, dtype=np.float64).reshape(-1, 2)
            far = np.flatnonzero(np.hypot(*(ref_pos - ball).T) >= self.lead)
            k = int(far[0]) if len(far) else len(ref_pos) - 1
            if self.sight_margin is not None and self.geometry is not None and k > 0:
                clear = np.asarray(self.geometry.segment_clear(
                    np.broadcast_to(ball, (k + 1, 2)), ref_pos[:k + 1],
                    self.radius + self.sight_margin, self.sight_margin), dtype=bool)
                seen = np.flatnonzero(clear)
                k = int(seen[-1]) if len(seen) else 0
            pos, vel = ref_pos[k], ref_vel[k]
        final = np.asarray(obs["desired_goal"], dtype=np.float64).reshape(-1)[:2]
        to_final = float(np.hypot(*(final - ball)))
        if self.velocity_goals and self.creep_distance > 0 and \
                float(np.hypot(*(pos - final))) < 1e-3 and \
                self.creep_offset < to_final <= self.creep_distance:
            u = (final - ball) / to_final
            pos, vel = final - self.creep_offset * u, self.creep_speed * u
        out = np.concatenate([pos, vel]) if self.velocity_goals else pos
        return out.astype(np.float32)

    def straight_reference(self, obs: dict, target_xy):
        """A reference along the straight line from the ball to ``target_xy``, arriving at rest
        (:func:`rl.demos.hop_reference`, from the ball's speed plus :attr:`reference_boost`):
        what a tracking policy (and a residual policy's base) follows without a plan follower."""
        from rl.demos import hop_reference

        lay = self.agent.layout
        vec = np.asarray(obs["observation"], dtype=np.float64)
        speed = float(np.hypot(*lay.velocities(vec)[-1])) + self.reference_boost
        return hop_reference(vec[lay.slice("ball")], speed, self.target(target_xy), np.zeros(2),
                             STRAIGHT_SPEED, STRAIGHT_ACCEL, lay.dt, 30)

    def _stage(self, ball: np.ndarray, target: np.ndarray, dist: float
               ) -> tuple[np.ndarray, np.ndarray]:
        """The intermediate goal on the way to a waypoint ``dist`` > ``max_hop`` metres away.

        Like the chained hops of training, it stays put until the ball reaches it (within 1 cm)
        or passes it; then the next one is set ``max_hop`` ahead of the ball on the line to the
        waypoint, passed at ``min(cruise_speed, sqrt(2 brake_accel (d - max_hop)))``.
        """
        sub = self._sub
        if sub is not None and np.array_equal(sub[2], target):
            to_sub = sub[0] - ball
            u_sub = sub[1] / max(float(np.hypot(*sub[1])), 1e-12)
            if float(np.hypot(*to_sub)) > 0.01 and float(to_sub @ u_sub) > 0:
                return sub[0], sub[1]
        u = (target - ball) / dist
        speed = min(self.cruise_speed,
                    float(np.sqrt(2.0 * self.brake_accel * (dist - self.max_hop))))
        self._sub = (ball + self.max_hop * u, speed * u, target.copy())
        return self._sub[0], self._sub[1]

    def act(self, obs: dict, target_xy, reference=None) -> np.ndarray:
        """The action ``(2,)`` for the waypoint ``target_xy`` (m) or, when given, the plan
        follower's moving ``reference`` (see :meth:`goal`). An action is held for
        :attr:`action_repeat` steps; a new waypoint (not a reference that moves on) chooses
        afresh at once."""
        if reference is None and self.ahead_steps is not None and self.velocity_goals:
            reference = self.straight_reference(obs, target_xy)  # (the base follows it too)
        goal = self.goal(obs, target_xy, reference)
        target = self.target(target_xy)
        fresh = (self._held is None or self._age >= self.action_repeat
                 or (reference is None and not np.array_equal(target, self._held_target)))
        if fresh:
            vec = self.policy_observation(obs)
            if vec.shape[0] != self.agent.obs_dim:
                if self.agent.obs_dim != MAP_FREE_OBS or vec.shape[0] < MAP_FREE_OBS:
                    from rl.replay import CheckpointError

                    raise CheckpointError(
                        f"checkpoint {self.checkpoint}: observation shape "
                        f"({self.agent.obs_dim},) does not match the env's {vec.shape}")
                vec = vec[:MAP_FREE_OBS]  # a policy trained without the map
            action = self.agent.act(vec, goal, deterministic=True)
            if self.base is not None:
                ref = reference
                if ref is None:
                    from rl.demos import hop_reference

                    lay = self.agent.layout
                    v = lay.velocities(np.asarray(obs["observation"], float))[-1]
                    ref = hop_reference(vec[lay.slice("ball")], float(np.hypot(*v)), goal[:2],
                                        goal[2:4] if len(goal) >= 4 else np.zeros(2),
                                        STRAIGHT_SPEED, STRAIGHT_ACCEL, lay.dt, 30)
                base = self.base.act(obs, target_xy, reference=ref)
                action = np.asarray(base) + self.residual_scale * action
            self._held = np.clip(action, -1.0, 1.0).astype(np.float32)
            self._held_goal, self._held_target, self._age = goal, target, 0
        self._age += 1
        return self._held.copy()


class _SensedView:
    """An env as a policy that senses the board sees it: its observation with the sensing
    blocks appended (for the size and layout checks of :func:`rl.checkpoint.check_env_dims`)."""

    def __init__(self, env, sensing: Sensing) -> None:
        import gymnasium as gym

        base = env.unwrapped
        lay = base.obs_layout
        keep = tuple(e for e in lay.extras if e[0] != "map")
        self.unwrapped = self
        self.obs_layout = ObsLayout(lay.history, lay.dt, keep + sensing.extras())
        space = env.observation_space
        n = MAP_FREE_OBS + sensing.size
        self.observation_space = {
            "observation": gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32),
            "desired_goal": space["desired_goal"]}
        self.action_space = env.action_space
