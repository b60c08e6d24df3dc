"""Old name of :mod:`vision.mapping` (the module itself, not a copy, once imported)."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("vision.mapping")
