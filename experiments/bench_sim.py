"""Simulation benchmark: ``python -m experiments.bench sim [--stress N]``.

Measures, in one run:

- env construction time on ``classic``, the wooden board and a generated 150 x 150-cell maze;
- on each scene: bare ``stepSimulation`` calls per second on the board's own PyBullet client (the
  baseline: physics alone, same substeps, no Python around it), ``Board.step`` and ``env.step``
  per second, each as a ratio to that baseline;
- overhead camera frames per second at 64, 128 and 256 pixels square;
- the other env ids on ``classic``: ``LabyrinthDense-v0`` (the geodesic reward every step) and
  ``LabyrinthPixels-v0`` (a 64 x 64 picture every step), steps per second against
  ``Labyrinth-v0``'s;
- ``--anchor``: panda-gym's ``PandaReach-v3`` (when panda-gym is installed; it is not a
  dependency), its ``env.step`` against its own bare ``stepSimulation`` calls, the same ratio;
- ``--stress N``: N bang-bang episodes on the wooden board (:mod:`maze.stress`): escapes through
  walls, deepest impact, top speed.

Rates are CPU time of this process (``time.process_time``), interleaved and the median of 3, so
that other jobs on the machine change them little; the load is printed.

Targets: ``env.step`` at least 45 % of bare ``stepSimulation`` on ``classic`` and on the wooden
board; a 128x128 render at least 200 frames/s; both large scenes build; no escapes.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import maze  # noqa: F401  (registers the env ids)
from maze import Maze, generate


def _rate(fn, n: int) -> float:
    """Calls per CPU second of this process."""
    fn()  # warm-up
    t0 = time.process_time()
    for _ in range(n):
        fn()
    return n / max(time.process_time() - t0, 1e-9)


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
        t0 = time.process_time()
        env_steps()
        envs.append(len(actions) / max(time.process_time() - t0, 1e-9))
    out = {"name": m.name, "boxes": len(board.wall_boxes), "build_s": build, "env": env,
           "bare": float(np.median(bare)), "board": float(np.median(boards)),
           "step": float(np.median(envs))}
    return out


def _env_rate(env_id: str, steps: int, **kwargs) -> float:
    """Steps per CPU second of one env on ``classic`` under random actions (median of 3)."""
    env = gym.make(env_id, maze="classic", max_episode_steps=10**9, **kwargs)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(steps, 2)).astype(np.float32)
    rates = []
    for rep in range(3):
        env.reset(seed=rep)
        t0 = time.process_time()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        rates.append(steps / max(time.process_time() - t0, 1e-9))
    env.close()
    return float(np.median(rates))


def other_ids(steps: int) -> None:
    """Steps per second of the dense and pixels envs against ``Labyrinth-v0`` on classic."""
    base = _env_rate("Labyrinth-v0", steps)
    print(f"{'env id on classic':<34}{'steps/s':>14}{'vs v0':>10}")
    print(f"{'Labyrinth-v0':<34}{base:>14,.0f}{1.0:>10.2f}")
    for env_id, kw, label in (("LabyrinthDense-v0", {}, "LabyrinthDense-v0"),
                              ("LabyrinthPixels-v0", {}, "LabyrinthPixels-v0 (64x64, 2 frames)")):
        r = _env_rate(env_id, steps, **kw)
        print(f"{label:<34}{r:>14,.0f}{r / base:>10.2f}")


def anchor(rows: list[dict]) -> None:
    """panda-gym's PandaReach-v3: env.step against its own bare stepSimulation calls."""
    try:
        import panda_gym  # noqa: F401
    except ImportError:
        print("n/a   anchor: panda-gym is not installed (pip install panda-gym)")
        return
    env = gym.make("PandaReach-v3")
    sim = env.unwrapped.sim
    n_sub = int(sim.n_substeps)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, size=(300, env.action_space.shape[0])).astype(np.float32)
    ratios, rates = [], []
    for rep in range(3):
        env.reset(seed=rep)
        t0 = time.process_time()
        for a in acts:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        step = (time.process_time() - t0) / len(acts)
        env.reset(seed=rep)
        t0 = time.process_time()
        for _ in range(len(acts) * n_sub):
            sim.physics_client.stepSimulation()
        bare = (time.process_time() - t0) / len(acts)
        ratios.append(bare / step)
        rates.append(1.0 / step)
    env.close()
    ours = {r["name"]: r["step"] / r["bare"] for r in rows}
    ratio, rate = float(np.median(ratios)), float(np.median(rates))
    print(f"anchor PandaReach-v3: {rate:,.0f} env steps/s, env.step {100 * ratio:.0f} % of its "
          f"bare stepSimulation ({n_sub} per step); ours on "
          + ", ".join(f"{k} {100 * v:.0f} %" for k, v in ours.items() if k != rows[-1]["name"])
          + f" ({', '.join(f'{v / ratio:.2f}' for k, v in ours.items() if k != rows[-1]['name'])}"
          f" x panda-gym's share)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.bench sim")
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--wooden", default="wooden", help="the metric board to measure")
    parser.add_argument("--anchor", action="store_true",
                        help="also measure panda-gym's PandaReach-v3 (if installed)")
    parser.add_argument("--stress", type=int, default=0,
                        help="bang-bang episodes on the wooden board (e.g. 10000)")
    args = parser.parse_args(argv)

    from experiments.evaluation import load

    print(f"simulation benchmark (CPU time of this process; {load()})")
    rows = [measure(make, args.steps) for _, make in scenes(args.wooden)]
    print(f"{'scene':<26}{'boxes':>7}{'build s':>9}{'bare/s':>10}{'Board/s':>10}{'env/s':>9}"
          f"{'Board':>7}{'env':>6}")
    for r in rows:
        print(f"{r['name']:<26}{r['boxes']:>7}{r['build_s']:>9.3f}{r['bare']:>10,.0f}"
              f"{r['board']:>10,.0f}{r['step']:>9,.0f}{r['board'] / r['bare']:>7.2f}"
              f"{r['step'] / r['bare']:>6.2f}")
    print("(Board and env: ratio to bare stepSimulation on the same scene)")
    checks = [("classic", "env.step >= 45 % of bare stepSimulation on classic", 0.45),
              (args.wooden, f"env.step >= 45 % of bare stepSimulation on {args.wooden}", 0.45)]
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
    other_ids(args.steps // 5)
    if args.anchor:
        anchor(rows)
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
