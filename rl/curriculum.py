"""A training curriculum: stages of training distribution, advanced on evaluation success.

Each :class:`Stage` says how often each group of layouts is played (relative weights) and how
hops are drawn (hop lengths, goal speeds). Training starts in stage 0; after each epoch's
evaluation, when its success reaches the stage's ``advance_at``, the next stage begins and its
mix is given to every training env (:meth:`maze.wrappers.MultiLayoutEnv.set_mix`). The
evaluation env is left alone, so every epoch is scored on the same task. Stages change only at
epoch boundaries and on the evaluation's (seeded) success, so a seed gives one run; the stage is
part of the checkpoint (:meth:`Curriculum.state`), so a resumed run goes on in it.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

log = logging.getLogger(__name__)

__all__ = ["Curriculum", "Stage"]


@dataclass(frozen=True)
class Stage:
    """One stage of a curriculum.

    Attributes:
        weights: relative frequency of each group of layouts (groups not named: 0).
        hops: hop settings of every training env in this stage (keywords of
            :meth:`maze.env.LabyrinthLocalEnv.set_hops`: metres, m/s, a share).
        advance_at: evaluation success in ``[0, 1]`` at which the next stage begins; None: the
            stage is kept (the last stage).
    """

    weights: Mapping[str, float]
    hops: Mapping[str, Any] = field(default_factory=dict)
    advance_at: float | None = None

    def __post_init__(self) -> None:
        if self.advance_at is not None and not 0.0 <= float(self.advance_at) <= 1.0:
            raise ValueError(f"advance_at must lie in [0, 1], got {self.advance_at!r}")
        if any(not (math.isfinite(float(w)) and float(w) >= 0) for w in self.weights.values()):
            raise ValueError(f"weights must be finite and >= 0, got {dict(self.weights)}")
        if sum(float(w) for w in self.weights.values()) <= 0:
            raise ValueError(f"weights must not all be 0, got {dict(self.weights)}")


class Curriculum:
    """The stages of a training run and where the run is in them.

    Args:
        stages: the stages, from the easiest; every stage but the last needs ``advance_at``.

    Attributes:
        stage: index of the stage the next epoch trains in.
        began: for each stage reached, the epoch (counted from 1) it began with.
    """

    def __init__(self, stages: Sequence[Stage]) -> None:
        if not stages:
            raise ValueError("a curriculum needs at least one stage")
        for i, s in enumerate(stages[:-1]):
            if s.advance_at is None:
                raise ValueError(f"stage {i}: advance_at is needed (only the last stage may "
                                 f"omit it)")
        self.stages = list(stages)
        self.stage = 0
        self.began = [1]

    def apply(self, env: gym.Env | gym.vector.VectorEnv) -> None:
        """Gives the current stage's mix to ``env`` (one env, or every env of a vector env)."""
        s = self.stages[self.stage]
        weights, hops = dict(s.weights), dict(s.hops)
        if isinstance(env, gym.vector.VectorEnv):
            env.call("set_mix", weights, hops)
        else:
            env.get_wrapper_attr("set_mix")(weights, hops)

    def after_epoch(self, epochs_done: int, success: float) -> bool:
        """Advances to the next stage when ``success`` reaches the current stage's
        ``advance_at``; returns whether it did.

        Args:
            epochs_done: epochs trained so far (the next stage begins with the next one).
            success: that epoch's evaluation success rate.
        """
        threshold = self.stages[self.stage].advance_at
        if threshold is None or self.stage + 1 >= len(self.stages) or not success >= threshold:
            return False
        self.stage += 1
        self.began.append(int(epochs_done) + 1)
        log.info("curriculum: success %.3f reached %.3f; stage %d from epoch %d", success,
                 threshold, self.stage, epochs_done + 1)
        return True

    def stage_of(self, epoch: int) -> int:
        """The stage epoch ``epoch`` (counted from 1) trained in."""
        return max(i for i, e in enumerate(self.began) if e <= epoch)

    def state(self) -> dict[str, Any]:
        """Where the run is (a checkpoint's plain data)."""
        return {"stage": self.stage, "began": list(self.began), "n_stages": len(self.stages)}

    def load_state(self, state: Mapping[str, Any]) -> None:
        """Restores :meth:`state`.

        Raises:
            ValueError: the state has a stage this curriculum does not have.
        """
        stage, began = int(state["stage"]), [int(e) for e in state["began"]]
        if not 0 <= stage < len(self.stages) or len(began) != stage + 1:
            raise ValueError(f"curriculum state at stage {stage} (began {began}) does not fit "
                             f"a curriculum of {len(self.stages)} stages")
        self.stage, self.began = stage, began
