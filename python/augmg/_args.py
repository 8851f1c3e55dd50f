"""Checks of the integer arguments users type, before they reach the native module (whose
integer conversion would raise an ``OverflowError`` that names no argument)."""

from __future__ import annotations

import operator
from typing import Any

# The native side takes sizes and counts as 64-bit unsigned integers.
_LIMIT = 2**63 - 1


def count(name: str, value: Any, minimum: int = 0) -> int:
    """``value`` as an int in [``minimum``, 2**63 - 1]; otherwise a ``ValueError`` (a
    ``TypeError`` for a non-integer) naming ``name``."""
    try:
        n = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {value!r}") from None
    if n < minimum:
        least = {0: "a non-negative integer", 1: "a positive integer"}.get(
            minimum, f"an integer of at least {minimum}"
        )
        raise ValueError(f"{name} must be {least}, got {n}")
    if n > _LIMIT:
        raise ValueError(f"{name} must be at most 2**63 - 1, got {n}")
    return n


def size(name: str, value: Any) -> tuple[int, int]:
    """``value`` as a (width, height) pair of non-negative ints, or a ``ValueError`` naming
    ``name`` (a zero size is left to the native check, which says what it needs)."""
    try:
        w, h = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (width, height), got {value!r}") from None
    return count(f"{name} width", w), count(f"{name} height", h)
