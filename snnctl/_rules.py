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
    """A value a rule refuses; ``tail`` completes the field's name into the message.

    Examples
    --------
    >>> Bad(" is 'x'; expected a number").tail
    " is 'x'; expected a number"
    """

    def __init__(self, tail: str) -> None:
        super().__init__(tail)
        self.tail = tail


def show(v: Any) -> str:
    """``repr(v)``, cut to 40 characters.

    Examples
    --------
    >>> show("a" * 50)
    "'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa..."
    """
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def expected(v: Any, allowed: str) -> Bad:
    """The refusal of ``v``, saying what is allowed.

    Examples
    --------
    >>> "lead" + expected(-2, "a number >= 0").tail
    'lead is -2; expected a number >= 0'
    """
    return Bad(f" is {show(v)}; expected {allowed}")


def is_number(v: Any) -> bool:
    """A finite real number (not a bool).

    Examples
    --------
    >>> is_number(1.5), is_number(True), is_number(float("nan"))
    (True, False, False)
    """
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def is_whole(v: Any) -> bool:
    """A whole number (not a bool).

    Examples
    --------
    >>> is_whole(3), is_whole(3.0), is_whole(False)
    (True, False, False)
    """
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def text(v: Any) -> str:
    """A string.

    Examples
    --------
    >>> text("walk")
    'walk'
    >>> text(3)
    Traceback (most recent call last):
    ...
    snnctl._rules.Bad:  is 3; expected a string
    """
    if not isinstance(v, str):
        raise expected(v, "a string")
    return v


def name(v: Any) -> str:
    """A non-empty string.

    Examples
    --------
    >>> name("RightKnee.z")
    'RightKnee.z'
    >>> try:
    ...     name("")
    ... except Bad as bad:
    ...     print("dof" + bad.tail)
    dof is ''; expected a non-empty string
    """
    if not isinstance(v, str) or not v:
        raise expected(v, "a non-empty string")
    return v


def json_object(v: Any) -> dict[str, Any]:
    """A JSON object (a dict).

    Examples
    --------
    >>> json_object({"a": 1})
    {'a': 1}
    >>> try:
    ...     json_object([1])
    ... except Bad as bad:
    ...     print("entry" + bad.tail)
    entry is [1]; expected an object {...}
    """
    if not isinstance(v, dict):
        raise expected(v, "an object {...}")
    return v


def positive(v: Any) -> float:
    """A positive finite number, as a float.

    Examples
    --------
    >>> positive(3)
    3.0
    >>> try:
    ...     positive(0)
    ... except Bad as bad:
    ...     print("dt" + bad.tail)
    dt is 0; expected a positive finite number
    """
    if not (is_number(v) and v > 0):
        raise expected(v, "a positive finite number")
    return float(v)


def seed(v: Any) -> int:
    """A seed: a whole number from 0 to 2**63 - 1.

    Examples
    --------
    >>> seed(7)
    7
    >>> try:
    ...     seed(-1)
    ... except Bad as bad:
    ...     print("seed" + bad.tail)
    seed is -1; expected a whole number >= 0 (and below 2**63)
    """
    from snnctl.network import MAX_SEED

    if not (is_whole(v) and 0 <= v <= MAX_SEED):
        raise expected(v, "a whole number >= 0 (and below 2**63)")
    return int(v)


def count(v: Any) -> int:
    """A whole number >= 0.

    Examples
    --------
    >>> count(0)
    0
    >>> try:
    ...     count(1.5)
    ... except Bad as bad:
    ...     print("n" + bad.tail)
    n is 1.5; expected a whole number >= 0
    """
    if not (is_whole(v) and v >= 0):
        raise expected(v, "a whole number >= 0")
    return int(v)


def error(v: Any) -> float | None:
    """``None`` or a finite number >= 0 (a per-sample ERR).

    Examples
    --------
    >>> error(None), error(2)
    (None, 2.0)
    >>> try:
    ...     error(-0.5)
    ... except Bad as bad:
    ...     print("err" + bad.tail)
    err is -0.5; expected null or a finite number >= 0
    """
    if v is None:
        return None
    if not (is_number(v) and v >= 0):
        raise expected(v, "null or a finite number >= 0")
    return float(v)


def genome(v: Any) -> tuple[int, ...] | None:
    """``None`` or a valid 7-number genome (:func:`snnctl.lang.validate_genome`).

    Examples
    --------
    >>> genome([1, 0, 1, 1, 0, 15, 15])
    (1, 0, 1, 1, 0, 15, 15)
    >>> try:
    ...     genome([1, 0, 1, 1, 0, 15, 16])
    ... except Bad as bad:
    ...     print("genome" + bad.tail)
    genome: gene 7 (n-) is 16; allowed pool sizes are 1, 5, 10, 15, 20, 35, 50
    """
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
    """A drive and its lead (:func:`snnctl.motion.drive.check_drive`).

    Examples
    --------
    >>> drive("staircase", 0)
    ('staircase', 0.0)
    >>> try:
    ...     drive("wobble", 0)
    ... except Bad as bad:
    ...     print("drive" + bad.tail)
    drive: drive 'wobble' is unknown; allowed: staircase, pchip, linear, ease
    """
    from snnctl.motion.drive import check_drive

    try:
        return check_drive(name, lead)
    except ParameterError as exc:
        raise Bad(f": {exc}") from None


def ease(drive: str, value: Any) -> tuple[float, ...] | None:
    """The ``"ease"`` drive's tangents, ``None`` for the other drives (:func:`snnctl.motion.drive.check_ease`).

    Examples
    --------
    >>> ease("staircase", None) is None
    True
    """
    from snnctl.motion.drive import check_ease

    try:
        return check_ease(drive, value)
    except ParameterError as exc:
        raise Bad(f": {exc}") from None


def one_of(allowed: tuple[str, ...]) -> Callable[[Any], Any]:
    """The rule: one of the strings ``allowed``.

    Examples
    --------
    >>> rule = one_of(("fixed", "auto"))
    >>> rule("auto")
    'auto'
    >>> try:
    ...     rule("manual")
    ... except Bad as bad:
    ...     print("trigger_mode" + bad.tail)
    trigger_mode is 'manual'; expected one of fixed, auto
    """
    def rule(v: Any) -> Any:
        if not isinstance(v, str) or v not in allowed:
            raise expected(v, f"one of {', '.join(allowed)}")
        return v
    return rule


def flag(v: Any) -> bool:
    """``True`` or ``False``.

    Examples
    --------
    >>> flag(True)
    True
    >>> try:
    ...     flag(1)
    ... except Bad as bad:
    ...     print("strict" + bad.tail)
    strict is 1; expected true or false
    """
    if not isinstance(v, bool):
        raise expected(v, "true or false")
    return v


def flag_or_null(v: Any) -> bool | None:
    """``True``, ``False`` or ``None``.

    Examples
    --------
    >>> flag_or_null(None), flag_or_null(False)
    (None, False)
    >>> try:
    ...     flag_or_null("yes")
    ... except Bad as bad:
    ...     print("robust" + bad.tail)
    robust is 'yes'; expected true, false or null
    """
    if v is not None and not isinstance(v, bool):
        raise expected(v, "true, false or null")
    return v


def apply(what: str, rule: Callable[..., Any], *values: Any) -> Any:
    """``rule(*values)`` for the field ``what`` of a value being made: a refusal is a :class:`ParameterError`.

    Examples
    --------
    >>> apply("Params.dt", positive, 0.001)
    0.001
    >>> apply("Params.dt", positive, -1)
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: Params.dt is -1; expected a positive finite number
    """
    try:
        return rule(*values)
    except Bad as bad:
        raise ParameterError(f"{what}{bad.tail}") from None
