"""The low level: (observation, target) -> tilt action, and plan following.

Every controller has ``reset(obs)`` and ``act(obs, target_xy) -> action`` in ``[-1, 1]^2``::

    from controllers import make_controller, PlanFollower
    c = make_controller("mpc", env=env)
    f = PlanFollower(maze=m, planner="convex", low=c)

Controllers (reference, section 4.2): ``direction`` (4.2.1), ``knn`` (4.2.2), ``pid`` (4.2.3),
``mpc`` (an LQR on an identified model, the low-velocity arrival asked for in 5.3), ``cmpc`` (a
constrained MPC that tracks the plan's moving reference, DAQP) and ``ddpg`` (4.2.4, a trained
policy).
"""

from __future__ import annotations

import inspect
import math

import numpy as np

from controllers.base import Controller, Physics, State, read_state
from controllers.cmpc import ConstrainedMpcController, Reference
from controllers.ddpg import DdpgController, MissingCheckpoint
from controllers.direction import DirectionController
from controllers.follow import PlanFollower
from controllers.knn import ClusterLookup, KnnController, PidController
from controllers.mpc import MpcController
from maze.numbers import plain

CONTROLLERS: dict[str, type[Controller]] = {
    "direction": DirectionController,
    "knn": KnnController,
    "pid": PidController,
    "mpc": MpcController,
    "cmpc": ConstrainedMpcController,
    "ddpg": DdpgController,
}


def available() -> list[str]:
    """Names accepted by :func:`make_controller`."""
    return list(CONTROLLERS)


def _param_names(cls: type) -> set[str]:
    names: set[str] = set()
    for klass in cls.__mro__:
        if klass is Controller or klass is object:
            continue
        sig = inspect.signature(klass.__init__)
        names |= {n for n, p in sig.parameters.items()
                  if n not in ("self", "physics", "env") and p.kind is not p.VAR_KEYWORD}
        if not any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
            break
    return names


def _defaults(cls: type) -> dict:
    """Default values of the constructor parameters of ``cls`` and its bases."""
    out: dict = {}
    for klass in reversed(cls.__mro__):
        if klass is object or "__init__" not in vars(klass):
            continue
        for n, p in inspect.signature(klass.__init__).parameters.items():
            if p.default is not p.empty:
                out[n] = p.default
    return out


def _check_kind(name: str, key: str, value, default) -> None:
    """A parameter of the kind of its default: true / false, a finite number, an integer."""
    where = f"controller {name!r}: {key}={plain(value) if _is_number(value) else repr(value)}"
    if isinstance(default, bool):
        if not isinstance(value, bool | np.bool_):
            raise ValueError(f"{where} must be true or false")
    elif isinstance(default, int | float):
        if not _is_number(value) or not math.isfinite(value):
            raise ValueError(f"{where} must be a finite number")
        if isinstance(default, int) and not float(value).is_integer():
            raise ValueError(f"{where} must be an integer")


def _is_number(value) -> bool:
    return isinstance(value, int | float | np.number) and not isinstance(value, bool | np.bool_)


def make_controller(name: str, env=None, physics: Physics | None = None, **params) -> Controller:
    """Build a low-level controller by name.

    Args:
        name: one of :func:`available`.
        env: a ``maze.env`` environment; its board's physics (ball, actuator, dt, full-scale
            tilt) are what the controller acts on and learns for (a controller that takes an
            ``env`` argument, such as ``ddpg``, also checks itself against it).
        physics: the physics directly, instead of ``env`` (default: the steel ball on the default
            board).
        **params: the controller's own parameters.

    Raises:
        ValueError: an unknown name (the known ones listed), unknown parameters, or a value of
            the wrong kind (a number that is NaN, text for a number; each named).
    """
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")
    cls = CONTROLLERS[name]
    unknown = sorted(set(params) - _param_names(cls))
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {', '.join(unknown)} for controller {name!r}; "
            f"known: {', '.join(sorted(_param_names(cls)))}"
        )
    defaults = _defaults(cls)
    for key, value in params.items():
        if value is not None or defaults.get(key) is not None:
            _check_kind(name, key, value, defaults.get(key))
    if physics is None:
        physics = Physics.of_env(env) if env is not None else Physics.default()
    if env is not None and "env" in inspect.signature(cls.__init__).parameters:
        params = {**params, "env": env}  # a controller that checks itself against the env
    controller = cls(physics, **params)
    if env is not None and hasattr(controller, "set_geometry"):
        controller.set_geometry(env.unwrapped.maze.geometry)  # walls and holes as constraints
    return controller


__all__ = [
    "CONTROLLERS",
    "ClusterLookup",
    "ConstrainedMpcController",
    "Controller",
    "DdpgController",
    "DirectionController",
    "KnnController",
    "MissingCheckpoint",
    "MpcController",
    "Physics",
    "PidController",
    "PlanFollower",
    "Reference",
    "State",
    "available",
    "make_controller",
    "read_state",
]
