"""Benchmarks: ``python -m experiments.bench <name> [options]``.

Each benchmark prints its figures next to a baseline measured in the same run (a ratio), so the
numbers mean the same on a slow or a fast machine. Names: ``sim``, ``planners``, ``control``,
``rl``, ``robustness`` (bad inputs: each must fail with a message that names the problem),
``vision`` and ``sim2real`` (perturbed physics, adaptation, the identified model).
"""

from __future__ import annotations

import importlib
import sys

BENCHES = {
    "sim": "experiments.bench_sim",
    "planners": "experiments.bench_planners",
    "control": "experiments.bench_control",
    "rl": "experiments.bench_rl",
    "robustness": "experiments.bench_robustness",
    "vision": "experiments.bench_vision",
    "sim2real": "experiments.bench_sim2real",
}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in BENCHES:
        print(f"unknown benchmark {name!r}; known: {', '.join(BENCHES)}", file=sys.stderr)
        return 2
    try:
        module = importlib.import_module(BENCHES[name])
    except ModuleNotFoundError as exc:
        print(f"benchmark {name!r} is not available: {exc}", file=sys.stderr)
        return 2
    return int(module.main(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
