"""Task cards: one Markdown table per env id, read off a live env (never written by hand).

``docs/envs.md`` holds the cards between ``<!-- card: ID -->`` and ``<!-- /card -->`` lines; a
test renders them again and fails when a card and its env disagree. ``python -m maze.card``
prints every card; ``python -m maze.card --update docs/envs.md`` rewrites the marked blocks.
"""

from __future__ import annotations

import argparse
import inspect
import re
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

ENV_IDS = ("Labyrinth-v0", "LabyrinthLocal-v0", "LabyrinthDense-v0", "LabyrinthPixels-v0")
CARD_MAZE = "classic"  # the layout a card's figures (bounds, episode limit) are read on
_BLOCK = re.compile(r"(<!-- card: (?P<id>[\w-]+) -->\n)(?P<body>.*?)(<!-- /card -->)", re.S)


def _shape(space) -> str:
    dims = [str(int(n)) for n in space.shape]
    return "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"


def _default(cls, name: str):
    """The default of keyword ``name`` of the first constructor along ``cls``'s hierarchy that
    takes it."""
    for klass in cls.__mro__:
        if "__init__" in vars(klass):
            p = inspect.signature(klass.__init__).parameters.get(name)
            if p is not None and p.default is not p.empty:
                return p.default
    return None


def _obs_rows(env) -> list[tuple[str, str]]:
    base = env.unwrapped
    space = env.observation_space
    rows = []
    obs = space["observation"]
    if obs.dtype == np.uint8:
        frames = obs.shape[2] // 3
        rows.append(("`observation`", f"{_shape(obs)} uint8: the last {frames} camera pictures "
                                      f"(RGB, oldest first along the channels), "
                                      f"{obs.shape[1]} x {obs.shape[0]} pixels, the goal pad "
                                      f"drawn in them"))
    else:
        lay = base.obs_layout
        parts = []
        for name, what in (("positions", f"ball (x, y) at t-{lay.history - 1} .. t, m"),
                           ("tilts", f"board tilt (tx, ty) at t-{lay.history - 1} .. t, rad")):
            s = lay.slice(name)
            parts.append(f"`[{s.start}:{s.stop}]` {what}")
        for name, size in lay.extras:
            s = lay.slice(name)
            parts.append(f"`[{s.start}:{s.stop}]` {name} ({size} entries)")
        rows.append(("`observation`", f"{_shape(obs)} float32, oldest first, "
                                      f"{lay.dt * 1000:g} ms apart: " + "; ".join(parts)))
    goal = space["desired_goal"]
    what = "(x, y, vx, vy), m and m/s" if goal.shape[0] == 4 else "(x, y), m"
    half = float(goal.high[0])
    rows.append(("`achieved_goal`", f"{_shape(goal)} float32: the ball's {what}"))
    rows.append(("`desired_goal`", f"{_shape(goal)} float32: the goal's {what}; bounds "
                                   f"+-{half:.3f} m on {CARD_MAZE}"))
    return rows


def _options(cls) -> str:
    """The constructor's keyword arguments and defaults, along the class hierarchy."""
    seen: dict[str, str] = {}
    for klass in cls.__mro__:
        if klass.__module__.split(".")[0] != "maze" or "__init__" not in vars(klass):
            continue
        for name, p in inspect.signature(klass.__init__).parameters.items():
            if name in ("self", "kwargs") or name in seen or p.kind is p.VAR_KEYWORD:
                continue
            seen[name] = f"`{name}={p.default!r}`"
    return ", ".join(seen.values())


def task_card(env_id: str) -> str:
    """The Markdown task card of ``env_id``, read off an env made on :data:`CARD_MAZE`."""
    import maze  # noqa: F401  (registers the env ids)

    spec = gym.spec(env_id)
    env = gym.make(env_id, maze=CARD_MAZE)
    try:
        base = env.unwrapped
        _, info = env.reset(seed=0)
        _, _, _, _, info = env.step(np.zeros(2))
        act = env.action_space
        dense = base.reward_type == "dense"
        reward = ("minus the geodesic distance from the ball to the goal, m: the shortest way "
                  "of the ball centre round walls and holes (`maze.geodesic`), not the straight "
                  "line" if dense else
                  f"sparse: -1 per step until the ball is within {base.goal_tolerance:g} m of "
                  f"the goal, then 0")
        other = "sparse" if dense else "dense"
        reward += (f"; `reward_type=\"{other}\"` for the {other} one; minus "
                   f"`collision_penalty` ({base.collision_penalty:g}) per new wall contact; "
                   f"`compute_reward(achieved, desired, info)` vectorised over a leading axis")
        limit = (f"{base.max_steps} steps ({base.max_steps * base.dt:g} s)")
        fitted = _default(type(base), "max_steps") is None
        task = (inspect.getdoc(type(base)) or "").split("\n")[0].rstrip(".").replace("``", "`")
        defaults = {k: v for k, v in (spec.kwargs or {}).items() if k != "maze"}
        rows = [
            ("task", task),
            ("class", f"`{type(base).__module__}.{type(base).__name__}`"
                      + (f" with {', '.join(f'`{k}={v!r}`' for k, v in defaults.items())}"
                         if defaults else "")),
            *_obs_rows(env),
            ("action", f"{_shape(act)} float32 in [{act.low[0]:g}, {act.high[0]:g}]: (ax, ay), "
                       f"full scale = {np.degrees(base.max_tilt):g} degrees of tilt "
                       f"(`max_tilt_deg`); ax > 0 rolls the ball to +x"),
            ("reward", reward),
            ("success", f"`info[\"is_success\"]`: the ball within `goal_tolerance` "
                        f"({base.goal_tolerance:g} m) of the goal"
                        + (" with its velocity within tolerance" if base.goal_velocity else "")
                        + "; the episode terminates then"),
            ("termination", "success, a fall off the board (`info[\"fell\"]`) or into a hole "
                            "(`info[\"hole\"]`)"),
            ("truncation", f"after `max_steps` steps of {base.dt * 1000:g} ms: {limit} on "
                           f"{CARD_MAZE} (" + ("fitted to the layout: 10 s + 10 s per m of its "
                                                "longest route" if fitted else
                                                "the same on any layout") + "); with "
                           "`gym.make(..., max_episode_steps=N)` Gymnasium's TimeLimit alone"),
            ("reset options", "`start`, `goal`: (x, y) m, world frame (a point on a wall or "
                              "hole is refused)" + (", `goal_velocity`" if base.goal_velocity
                                                    else "")),
            ("info", ", ".join(f"`{k}`" for k in info)),
            ("options", _options(type(base))),
        ]
    finally:
        env.close()
    lines = [f"| `{env_id}` | |", "|---|---|"]
    lines += [f"| {k} | {v.replace('|', '/')} |" for k, v in rows]
    return "\n".join(lines) + "\n"


def cards_in(text: str) -> dict[str, str]:
    """``{env id: card body}`` of the marked blocks of a page."""
    return {m.group("id"): m.group("body") for m in _BLOCK.finditer(text)}


def updated(text: str) -> str:
    """The page with every marked block rendered anew."""
    return _BLOCK.sub(lambda m: m.group(1) + task_card(m.group("id")) + m.group(4), text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m maze.card")
    parser.add_argument("--update", default=None, help="a page whose card blocks to rewrite")
    args = parser.parse_args(argv)
    if args.update:
        path = Path(args.update)
        path.write_text(updated(path.read_text(encoding="utf-8")), encoding="utf-8")
        return 0
    for env_id in ENV_IDS:
        sys.stdout.write(task_card(env_id) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
