"""The checks that options share: whole numbers and finite numbers in a range, with the field named."""

from __future__ import annotations

import math

from nogo.errors import NogoError


def check_whole(name: str, value, low: int = 1, high: int | None = None) -> int:
    """``value`` as a whole number in [low, high], or a :class:`~nogo.errors.NogoError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low or (high is not None and value > high):
        where = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise NogoError(f"{name} must be a whole number {where}, got {value!r}")
    return int(value)


def check_number(name: str, value, low: float = 0.0, high: float = math.inf, low_open: bool = True) -> float:
    """``value`` as a finite number in (low, high] (or [low, high] with ``low_open=False``)."""
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    if ok:
        ok = (value > low if low_open else value >= low) and value <= high
    if not ok:
        left = "(" if low_open else "["
        raise NogoError(f"{name} must be a finite number in {left}{low:g}, {high:g}], got {value!r}")
    return float(value)


def check_choice(name: str, value, choices) -> str:
    """``value`` as one of ``choices``, or an error naming ``name`` and the choices."""
    if not isinstance(value, str) or value not in choices:
        raise NogoError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return value
