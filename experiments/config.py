"""Checks of composed configs at the edge, before any object is built.

Hydra composes whatever a command line says (``episodes=-1``, ``seed=abc``); these helpers turn
such values into a :class:`ConfigError` that names the key, the value and what is expected, so a
run fails in one line before it sets anything up (and leaves no ``metrics.json``).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from typing import Any

from hydra.errors import CompactHydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import MissingMandatoryValue

__all__ = ["ConfigError", "boolean", "integer", "number", "one_line_errors", "plain_number",
           "value"]


class ConfigError(ValueError, CompactHydraException):
    """A config option that no object accepts, or a bad value (the message names the key).

    A compact Hydra error: the command line prints its one-line message, not a traceback.
    """


@contextlib.contextmanager
def one_line_errors() -> Iterator[None]:
    """Turns the errors of bad input an entry point meets (a layout file, a checkpoint) into
    :class:`ConfigError`, so that the command line prints their message in one line (the
    cause stays chained for ``error.txt`` and ``HYDRA_FULL_ERROR=1``)."""
    from maze.geometry import LayoutError
    from rl.replay import CheckpointError

    try:
        yield
    except ConfigError:
        raise
    except (LayoutError, CheckpointError) as exc:
        raise ConfigError(str(exc)) from exc


_MISSING = object()


def value(cfg: DictConfig, key: str, default: Any = _MISSING) -> Any:
    """``cfg``'s value at dotted ``key``; a ConfigError when it is mandatory (``???``) and unset.

    Args:
        cfg: the composed config.
        key: dotted key, e.g. ``"maze.path"``.
        default: returned when the key is absent; absent without a default is a ConfigError.
    """
    try:
        got = OmegaConf.select(cfg, key, default=_MISSING, throw_on_missing=True)
    except MissingMandatoryValue as err:
        raise ConfigError(f"{key}: needs a value ({key}=<value>)") from err
    if got is _MISSING:
        if default is _MISSING:
            raise ConfigError(f"{key}: missing from the config")
        return default
    return got


def integer(cfg: DictConfig, key: str, *, low: int | None = None, high: int | None = None,
            allow_none: bool = False, default: Any = _MISSING) -> int | None:
    """An integer option within ``[low, high]``.

    Raises:
        ConfigError: not an integer (``seed=abc``, ``episodes=1.5``) or out of range.
    """
    v = value(cfg, key, default)
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, int):
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        else:
            raise ConfigError(f"{key}: must be an integer{_range(low, high)}, got {v!r}")
    if (low is not None and v < low) or (high is not None and v > high):
        raise ConfigError(f"{key}: must be an integer{_range(low, high)}, got {v}")
    return int(v)


def number(cfg: DictConfig, key: str, *, low: float | None = None, high: float | None = None,
           strict_low: bool = False, allow_none: bool = False,
           default: Any = _MISSING) -> float | None:
    """A finite number within ``[low, high]`` (``(low, high]`` with ``strict_low``).

    Raises:
        ConfigError: not a number, NaN / inf, or out of range.
    """
    v = value(cfg, key, default)
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ConfigError(f"{key}: must be a finite number{_range(low, high, strict_low)}, "
                          f"got {v!r}")
    if (low is not None and (v <= low if strict_low else v < low)) or (
            high is not None and v > high):
        raise ConfigError(f"{key}: must be a finite number{_range(low, high, strict_low)}, "
                          f"got {plain_number(v)}")
    return float(v)


def boolean(cfg: DictConfig, key: str, default: Any = _MISSING) -> bool:
    """A true / false option.

    Raises:
        ConfigError: anything but a boolean.
    """
    v = value(cfg, key, default)
    if not isinstance(v, bool):
        raise ConfigError(f"{key}: must be true or false, got {v!r}")
    return v


def plain_number(x: Any, digits: int = 4) -> str:
    """A number as plain text with ``digits`` significant digits (``0.07``, not
    ``np.float64(0.07000000029802322)``)."""
    try:
        f = float(x)
    except (TypeError, ValueError):
        return repr(x)
    if f.is_integer() and abs(f) < 1e15:
        return str(int(f))
    return f"{f:.{digits}g}"


def _range(low, high, strict_low: bool = False) -> str:
    if low is not None and high is not None:
        return f" in {'(' if strict_low else '['}{low}, {high}]"
    if low is not None:
        return f" > {low}" if strict_low else f" >= {low}"
    if high is not None:
        return f" <= {high}"
    return ""
