"""Simulation throughput: ``python -m experiments.bench sim``.

Measures, on the same scene in the same run:

- bare ``stepSimulation`` calls per second on the board's own PyBullet client (the baseline:
  physics alone, same substeps, no Python around it);
- ``Board.step`` per second (actuator, events, drag);
- ``env.step`` per second (observation, reward, info on top);
- overhead camera frames per second at 64, 128 and 256 pixels square.

and prints each as a ratio to the baseline. Target: ``env.step`` at least 25 % of bare
``stepSimulation``; a 128x128 render at least 200 frames/s.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import maze  # noqa: F401  (registers the env ids)


def _rate(fn, n: int) -> float:
    fn()  # warm-up
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return n / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.bench sim")
    parser.add_argument("--maze", default="classic")
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--frames", type=int, default=200)
    args = parser.parse_args(argv)

    env = gym.make("Labyrinth-v0", maze=args.maze, max_steps=10**9)
    env.reset(seed=0)
    board = env.unwrapped.board
    client = board.client
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(args.steps + 1, 2)).astype(np.float32)

    def env_steps():
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()

    # Interleave the measurements so that machine noise hits all of them alike.
    bare, boards, envs = [], [], []
    for _ in range(3):
        env.reset(seed=0)
        bare.append(_rate(client.stepSimulation, args.steps))
        env.reset(seed=0)
        boards.append(_rate(board.step, args.steps))
        env.reset(seed=0)
        t0 = time.perf_counter()
        env_steps()
        envs.append(len(actions) / (time.perf_counter() - t0))
    bare_r, board_r, env_r = (float(np.median(v)) for v in (bare, boards, envs))
    print(f"scene: {args.maze} {board.maze.shape}, dt={board.dt}s, substeps={board.substeps}")
    print(f"{'what':<34}{'per second':>14}{'vs bare':>10}")
    print(f"{'bare stepSimulation (baseline)':<34}{bare_r:>14,.0f}{1.0:>10.2f}")
    print(f"{'Board.step':<34}{board_r:>14,.0f}{board_r / bare_r:>10.2f}")
    print(f"{'env.step':<34}{env_r:>14,.0f}{env_r / bare_r:>10.2f}")
    print(f"simulated seconds per wall second (env.step): {env_r * board.dt:,.0f}x real time")
    target = env_r / bare_r >= 0.25
    print(f"target env.step >= 25 % of bare stepSimulation: {'PASS' if target else 'MISS'} "
          f"({100 * env_r / bare_r:.0f} %)")
    print(f"{'render (overhead camera)':<34}{'frames/s':>14}{'vs 64px':>10}")
    base = None
    for size in (64, 128, 256):
        fps = _rate(lambda s=size: board.camera_image(s, s), args.frames)
        base = base or fps
        print(f"{f'{size}x{size}':<34}{fps:>14,.0f}{fps / base:>10.2f}")
        if size == 128:
            fps128 = fps
    print(f"target 128x128 render >= 200 frames/s: {'PASS' if fps128 >= 200 else 'MISS'} "
          f"({fps128:.0f})")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
