"""Field rules shared by the readers and the frozen values that check their fields where they are made.

Each rule takes a value and returns it normalised, or raises :class:`Bad` whose ``tail`` completes the field's
name into a message (`` is 'x'; expected ...``): the controller-file reader prefixes the file, the DOF and the
field, a dataclass its own name, so both say the same thing about the same value.

>>> positive(2)
2.0
>>> try:
...     positive(-1)
... except Bad as bad:
...     print("gain" + bad.tail)
gain is -1; expected a positive finite number
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from typing import Any

from snnctl.errors import ParameterError, SnnctlError

__all__ = ["Bad", "show", "expected", "is_number", "is_whole", "text", "name", "json_object", "positive", "seed",
           "count", "error", "genome", "drive", "ease", "one_of", "flag", "flag_or_null", "apply"]


class Bad(Exception):
    """A value a rule refuses; ``tail`` completes the field's name into the message."""

    def __init__(self, tail: str) -> None:
        super().__init__(tail)
        self.tail = tail


def show(v: Any) -> str:
    """``repr(v)``, cut to 40 characters."""
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def expected(v: Any, allowed: str) -> Bad:
    """The refusal of ``v``, saying what is allowed."""
    return Bad(f" is {show(v)}; expected {allowed}")


def is_number(v: Any) -> bool:
    """A finite real number (not a bool)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def is_whole(v: Any) -> bool:
    """A whole number (not a bool)."""
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def text(v: Any) -> str:
    """A string."""
    if not isinstance(v, str):
        raise expected(v, "a string")
    return v


def name(v: Any) -> str:
    """A non-empty string."""
    if not isinstance(v, str) or not v:
        raise expected(v, "a non-empty string")
    return v


def json_object(v: Any) -> dict[str, Any]:
    """A JSON object (a dict)."""
    if not isinstance(v, dict):
        raise expected(v, "an object {...}")
    return v


def positive(v: Any) -> float:
    """A positive finite number, as a float."""
    if not (is_number(v) and v > 0):
        raise expected(v, "a positive finite number")
    return float(v)


def seed(v: Any) -> int:
    """A seed: a whole number from 0 to 2**63 - 1."""
    from snnctl.network import MAX_SEED

    if not (is_whole(v) and 0 <= v <= MAX_SEED):
        raise expected(v, "a whole number >= 0 (and below 2**63)")
    return int(v)


def count(v: Any) -> int:
    """A whole number >= 0."""
    if not (is_whole(v) and v >= 0):
        raise expected(v, "a whole number >= 0")
    return int(v)


def error(v: Any) -> float | None:
    """``None`` or a finite number >= 0 (a per-sample ERR)."""
    if v is None:
        return None
    if not (is_number(v) and v >= 0):
        raise expected(v, "null or a finite number >= 0")
    return float(v)


def genome(v: Any) -> tuple[int, ...] | None:
    """``None`` or a valid 7-number genome (:func:`snnctl.lang.validate_genome`)."""
    from snnctl.lang import validate_genome

    if v is None:
        return None
    if not isinstance(v, (list, tuple)) or not all(is_whole(x) for x in v):
        raise expected(v, "null or a list of 7 whole numbers")
    try:
        return validate_genome(v)
    except SnnctlError as exc:
        raise Bad(f": {exc}") from None


def drive(name: Any, lead: Any) -> tuple[str, float]:
    """A drive and its lead (:func:`snnctl.motion.drive.check_drive`)."""
    from snnctl.motion.drive import check_drive

    try:
        return check_drive(name, lead)
    except ParameterError as exc:
        raise Bad(f": {exc}") from None


def ease(drive: str, value: Any) -> tuple[float, ...] | None:
    """The ``"ease"`` drive's tangents, ``None`` for the other drives (:func:`snnctl.motion.drive.check_ease`)."""
    from snnctl.motion.drive import check_ease

    try:
        return check_ease(drive, value)
    except ParameterError as exc:
        raise Bad(f": {exc}") from None


def one_of(allowed: tuple[str, ...]) -> Callable[[Any], Any]:
    """The rule: one of the strings ``allowed``."""
    def rule(v: Any) -> Any:
        if not isinstance(v, str) or v not in allowed:
            raise expected(v, f"one of {', '.join(allowed)}")
        return v
    return rule


def flag(v: Any) -> bool:
    """``True`` or ``False``."""
    if not isinstance(v, bool):
        raise expected(v, "true or false")
    return v


def flag_or_null(v: Any) -> bool | None:
    """``True``, ``False`` or ``None``."""
    if v is not None and not isinstance(v, bool):
        raise expected(v, "true, false or null")
    return v


def apply(what: str, rule: Callable[..., Any], *values: Any) -> Any:
    """``rule(*values)`` for the field ``what`` of a value being made: a refusal is a :class:`ParameterError`."""
    try:
        return rule(*values)
    except Bad as bad:
        raise ParameterError(f"{what}{bad.tail}") from None
