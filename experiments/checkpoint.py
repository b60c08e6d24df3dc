"""Checkpoint tools: ``python -m experiments.checkpoint <seal|verify> <file.pt> [...]``.

- ``seal``: rewrites a checkpoint written before checksums existed with its content checksum
  (:mod:`rl.checkpoint`); the tensors and values stay the same, so the policy acts bitwise the
  same. ``checkpoints/ddpg_local.pt`` was sealed this way.
- ``verify``: loads each file and checks its checksum (exit 1 when one is damaged).
"""

from __future__ import annotations

import argparse
import logging
import sys

from rl.checkpoint import CheckpointError, seal
from rl.ddpg import DDPG


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m experiments.checkpoint",
        description="Checkpoint tools: `seal` adds the content checksum to a file written before "
                    "checksums; `verify` loads a file and checks it.")
    parser.add_argument("command", choices=["seal", "verify"])
    parser.add_argument("files", nargs="+", help=".pt checkpoints")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    status = 0
    for name in args.files:
        try:
            if args.command == "seal":
                print(f"sealed {seal(name)}")
            else:
                payload = DDPG.read_checkpoint(name)
                state = "legacy, no checksum" if "checksum" not in payload else "checksum ok"
                print(f"{name}: {state}")
        except (CheckpointError, FileNotFoundError) as err:
            print(f"error: {err}", file=sys.stderr)
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
