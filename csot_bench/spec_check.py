"""Field checks for episode specs: each raises ValueError naming the field path, the value and what is allowed.

The episode specs (`csot_bench.spec`, `csot_bench.external.episode`) check every field of their dicts with these
before building themselves, so a bad value is refused where it enters rather than failing deep in the simulator
or, worse, silently building a different episode.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from typing import Any


def fail(path: str, value: Any, allowed: str) -> None:
    """Raise the one error of this module: `<path>: got <value>; allowed: <allowed>`."""
    raise ValueError(f"episode spec field {path}: got {value!r}; allowed: {allowed}")


def fields(path: str, data: Any, names: Iterable[str], optional: Iterable[str] = ()) -> None:
    """`data` is a dict with exactly the keys `names` (and maybe `optional`)."""
    if not isinstance(data, Mapping):
        fail(path or "<spec>", data, "a dict (JSON object)")
    names, optional = set(names), set(optional)
    missing, extra = sorted(names - optional - set(data)), sorted(set(data) - names)
    if missing or extra:
        where = f"{path}: " if path else ""
        raise ValueError(f"episode spec {where}missing fields {missing}, unknown fields {extra}")


def choice(path: str, value: Any, valid: Iterable) -> None:
    """`value` is one of `valid` (compared with its type, so True is not 1 and 2.0 is not 2)."""
    valid = list(valid)
    if not any(_kind(value) == _kind(v) and _equal(value, v) for v in valid):
        fail(path, value, f"one of {valid}")


def _kind(x: Any) -> str:
    if isinstance(x, bool):
        return "bool"
    if isinstance(x, numbers.Integral):
        return "int"
    if isinstance(x, numbers.Real):
        return "real"
    return "str" if isinstance(x, str) else type(x).__name__


def _equal(a: Any, b: Any) -> bool:
    try:
        return bool(a == b)
    except (TypeError, ValueError):  # an array or another value without a truth value
        return False


def text(path: str, value: Any) -> None:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        fail(path, value, "a non-empty string")


def integer(path: str, value: Any, lo: int | None = None, hi: int | None = None) -> None:
    """An int (not a bool, a float or a string) in [lo, hi]."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if not ok or (lo is not None and value < lo) or (hi is not None and value > hi):
        fail(path, value, f"an int in [{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]")


def real(path: str, value: Any, lo: float = -math.inf, hi: float = math.inf, what: str = "") -> None:
    """A finite number (not a bool or a string) in [lo, hi]; `what` says where the range comes from."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or not lo <= value <= hi:
        fail(path, value, f"a finite number in [{lo}, {hi}]" + (f" ({what})" if what else ""))


def vector(path: str, value: Any, length: int) -> None:
    """A list or tuple of `length` entries (each checked by the caller)."""
    if not isinstance(value, (list, tuple)) or len(value) != length:
        fail(path, value, f"a list of {length} numbers")


def hull(bands: Mapping) -> tuple[float, float]:
    """(lowest, highest) value of a pools table of bands (`{"train": ((lo, hi), ...), 1: (...), ...}`)."""
    values = [v for ranges in bands.values() for band in ranges for v in band]
    return min(values), max(values)


def in_box(path: str, xy, box, what: str) -> None:
    """Each coordinate of the 2-vector `xy` lies in `box` = ((x_lo, x_hi), (y_lo, y_hi))."""
    vector(path, xy, 2)
    for k, (lo, hi) in enumerate(box):
        real(f"{path}[{k}]", xy[k], lo, hi, what)
