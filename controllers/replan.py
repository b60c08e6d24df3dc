"""When to replan: the triggers a plan follower watches every step.

The hierarchy of the reference (section 1.1): a plan is made at the start and remade only on
certain triggers, while the low level acts every step. :class:`ReplanWatch` keeps the counters
behind them -- steps without progress, steps with the target out of sight, steps off the plan's
corridor, recent wall contacts -- and names the trigger that fired. It decides nothing else: the
follower asks it after each step and replans from the ball when it names a reason.
"""

from __future__ import annotations

import numpy as np


class ReplanWatch:
    """Counters of the replan triggers of one plan.

    Args:
        maze: the layout (line of sight with clearances, :meth:`maze.Maze.segment_clear`).
        sight_clearance: clearance of the sight line from the ball to its target, m.
        hole_clearance: the sight line's clearance outside holes, m.
        lost_steps: steps out of sight (or off the corridor) that trigger a replan.
        stall_steps: steps without progress that trigger a replan.
        max_hits: new wall contacts within ``hit_window`` steps that trigger a replan (waypoint
            following only: a tracked plan in a passage barely wider than the ball is guided by
            its walls).
        hit_window: steps over which wall contacts are counted.
    """

    def __init__(self, maze, sight_clearance: float, hole_clearance: float, lost_steps: int,
                 stall_steps: int, max_hits: int, hit_window: int) -> None:
        self.maze = maze
        self.sight_clearance = float(sight_clearance)
        self.hole_clearance = float(hole_clearance)
        self.lost_steps, self.stall_steps = int(lost_steps), int(stall_steps)
        self.max_hits, self.hit_window = int(max_hits), int(hit_window)
        self.restart()

    def restart(self) -> None:
        """A new plan: every counter back to zero."""
        self.unseen = 0
        self.since_progress = 0
        self.off = 0
        self.steps = 0
        self.hits: list[int] = []

    def tick(self) -> None:
        """One control step has passed."""
        self.steps += 1

    def progressed(self, made: bool) -> None:
        """Whether the ball made progress this step (resets or counts the stall)."""
        self.since_progress = 0 if made else self.since_progress + 1

    def on_plan(self, within: bool) -> None:
        """Whether the ball is within the plan's corridor this step."""
        self.off = 0 if within else self.off + 1

    def watch(self, ball: np.ndarray, target: np.ndarray, info: dict | None) -> None:
        """Counts the steps ``target`` has been out of sight of the ball and its recent wall
        contacts (``info["collisions_step"]`` of the env's last step)."""
        if self.maze.segment_clear(ball, target, self.sight_clearance,
                                   min(self.sight_clearance, self.hole_clearance)):
            self.unseen = 0
        else:
            self.unseen += 1
        if info is not None and info.get("collisions_step", 0):
            self.hits.append(self.steps)
        self.hits = [s for s in self.hits if s > self.steps - self.hit_window]

    def reason_tracking(self, done: bool) -> str | None:
        """The trigger of a tracked plan that fired, or None."""
        if self.off >= self.lost_steps:
            return "left the corridor"
        if self.unseen >= self.lost_steps:
            return "lost sight"
        if self.since_progress >= self.stall_steps and not done:
            return "no progress"
        return None

    def reason_waypoints(self) -> str | None:
        """The trigger of waypoint following that fired, or None."""
        if self.unseen >= self.lost_steps:
            return "lost sight"
        if len(self.hits) >= self.max_hits:
            return "wall hits"
        if self.since_progress >= self.stall_steps:
            return "no progress"
        return None
