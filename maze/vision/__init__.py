"""Old name of the perception layer, now the top-level package :mod:`vision`.

``maze.vision`` keeps working: ``from maze.vision import map_from_image``,
``maze.vision.map_from_file(...)`` and ``from maze.vision.reference import find_markers`` give
the very objects of :mod:`vision` (not copies). The world (``maze``) does not depend on
perception: nothing here is imported until a name is asked for.
"""

from __future__ import annotations

import importlib

SUBMODULES = ("mapping", "rectangles", "reference", "tracking", "wrapper")


def __getattr__(name: str):
    if name in SUBMODULES:
        return importlib.import_module(f"vision.{name}")
    vision = importlib.import_module("vision")
    try:
        return getattr(vision, name)
    except AttributeError:
        raise AttributeError(f"module 'maze.vision' (now 'vision') has no attribute "
                             f"{name!r}") from None


def __dir__() -> list[str]:
    return sorted({*importlib.import_module("vision").__all__, *SUBMODULES})
