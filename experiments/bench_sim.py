"""Simulation benchmark: ``python -m experiments.bench sim [--stress N]``.

Measures, in one run:

- env construction time on ``classic``, the wooden board and a generated 150 x 150-cell maze;
- on each scene: bare ``stepSimulation`` calls per second on the board's own PyBullet client (the
  baseline: physics alone, same substeps, no Python around it), ``Board.step`` and ``env.step``
  per second, each as a ratio to that baseline;
- overhead camera frames per second at 64, 128 and 256 pixels square;
- ``--stress N``: N bang-bang episodes on the wooden board (:mod:`maze.stress`): escapes through
  walls, deepest impact, top speed.

Targets: ``env.step`` at least 25 % of bare ``stepSimulation`` on ``classic`` and 35 % on the
wooden board; a 128x128 render at least 200 frames/s; both large scenes build; no escapes.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import maze  # noqa: F401  (registers the env ids)
from maze import Maze, generate


def _rate(fn, n: int) -> float:
    fn()  # warm-up
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return n / (time.perf_counter() - t0)


def scenes(wooden: str) -> list:
    """``(name, make_layout)`` of the measured scenes."""
    out = [("classic", lambda: Maze.named("classic"))]
    if wooden in Maze.names():
        out.append((wooden, lambda: Maze.named(wooden)))
    out.append(("backtracker-151x151-s0", lambda: generate("backtracker", 151, 151, seed=0)))
    return out


def measure(make_layout, steps: int) -> dict:
    """Build time (layout and env, its default limit included) and step rates of one scene
    (interleaved, median of 3)."""
    t0 = time.perf_counter()
    m = make_layout()
    env = gym.make("Labyrinth-v0", maze=m, max_episode_steps=10**9)
    build = time.perf_counter() - t0
    env.reset(seed=0)
    board = env.unwrapped.board
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(steps + 1, 2)).astype(np.float32)

    def env_steps():
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()

    bare, boards, envs = [], [], []
    for _ in range(3):  # interleaved, so that machine noise hits all of them alike
        env.reset(seed=0)
        bare.append(_rate(board.client.stepSimulation, steps))
        env.reset(seed=0)
        boards.append(_rate(board.step, steps))
        env.reset(seed=0)
        t0 = time.perf_counter()
        env_steps()
        envs.append(len(actions) / (time.perf_counter() - t0))
    out = {"name": m.name, "boxes": len(board.wall_boxes), "build_s": build, "env": env,
           "bare": float(np.median(bare)), "board": float(np.median(boards)),
           "step": float(np.median(envs))}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.bench sim")
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--wooden", default="wooden", help="the metric board to measure")
    parser.add_argument("--stress", type=int, default=0,
                        help="bang-bang episodes on the wooden board (e.g. 10000)")
    args = parser.parse_args(argv)

    rows = [measure(make, args.steps) for _, make in scenes(args.wooden)]
    print(f"{'scene':<26}{'boxes':>7}{'build s':>9}{'bare/s':>10}{'Board/s':>10}{'env/s':>9}"
          f"{'Board':>7}{'env':>6}")
    for r in rows:
        print(f"{r['name']:<26}{r['boxes']:>7}{r['build_s']:>9.3f}{r['bare']:>10,.0f}"
              f"{r['board']:>10,.0f}{r['step']:>9,.0f}{r['board'] / r['bare']:>7.2f}"
              f"{r['step'] / r['bare']:>6.2f}")
    print("(Board and env: ratio to bare stepSimulation on the same scene)")
    checks = [("classic", "env.step >= 25 % of bare stepSimulation on classic", 0.25),
              (args.wooden, f"env.step >= 35 % of bare stepSimulation on {args.wooden}", 0.35)]
    ok_all = True
    for name, text, need in checks:
        hit = [r for r in rows if r["name"] == name]
        if not hit:
            print(f"MISS  {text}: no such scene")
            ok_all = False
            continue
        ratio = hit[0]["step"] / hit[0]["bare"]
        ok_all &= ratio >= need
        print(f"{'PASS' if ratio >= need else 'MISS'}  {text}: {100 * ratio:.0f} %")
    big = rows[-1]
    print(f"PASS  a {big['name']} env builds ({big['build_s']:.2f} s, {big['boxes']} boxes, "
          f"{big['build_s'] / rows[0]['build_s']:.1f}x classic's build)")
    board = rows[0]["env"].unwrapped.board
    print(f"{'render (overhead camera, classic)':<34}{'frames/s':>14}{'vs 64px':>10}")
    base = fps128 = None
    for size in (64, 128, 256):
        fps = _rate(lambda s=size: board.camera_image(s, s), args.frames)
        base = base or fps
        print(f"{f'{size}x{size}':<34}{fps:>14,.0f}{fps / base:>10.2f}")
        if size == 128:
            fps128 = fps
    print(f"{'PASS' if fps128 >= 200 else 'MISS'}  128x128 render >= 200 frames/s ({fps128:.0f})")
    if args.stress:
        from maze.board import Board
        from maze.stress import bang_bang, walls_only

        wooden = [r for r in rows if r["name"] == args.wooden]
        m = (wooden[0] if wooden else rows[0])["env"].unwrapped.maze
        t0 = time.perf_counter()
        with Board(walls_only(m)) as board:
            res = bang_bang(board, np.random.default_rng(0), args.stress, steps=300)
        print(f"stress on {m.name} with its holes filled: {res.episodes} bang-bang episodes, "
              f"{res.steps:,} steps in {time.perf_counter() - t0:.0f} s: escapes {res.escapes}, "
              f"top speed {res.max_speed:.2f} m/s, deepest impact "
              f"{res.max_penetration * 1000:.2f} mm")
        print(f"{'PASS' if res.escapes == 0 else 'MISS'}  0 escapes through walls")
    for r in rows:
        r["env"].close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
