"""Typed checks of user-supplied values: real numbers, integers and booleans.

Every check takes the value and ``name``, the words that tell the user which value is meant (a
parameter name, ``"--seed"``, ``"resolution in map file m.yaml"``), and either returns the value
in its canonical Python type or raises :class:`~base_placement.core.errors.InvalidParameterError`
naming it. The rules, the same wherever a value comes from (a flag, a YAML file, a caller):

* a *number* is an ``int`` or ``float`` (NumPy scalars too), never a ``bool`` or a string; it must
  fit in a float (``int(1e400)`` does not) and be finite;
* an *integer* is a number with no fractional part (``10`` or ``10.0``), in the int64 range;
* a *boolean* is ``True``/``False`` or one of the words YAML 1.1 reads as booleans
  (``true``/``false``, ``yes``/``no``, ``on``/``off``, any case) when they arrive quoted as text;
  with ``allow_01`` also the integers 0 and 1 (map_server's ``negate``). Anything else, such as
  ``"maybe"`` or ``2``, is an error rather than Python's truthiness.
"""

from __future__ import annotations

import math
import numbers
import reprlib

from base_placement.core.errors import InvalidParameterError

_TRUE_WORDS = frozenset({"true", "yes", "on"})
_FALSE_WORDS = frozenset({"false", "no", "off"})
INT64_MAX = 2**63 - 1


def describe(value: object, limit: int = 60) -> str:
    """A short, plain rendering of ``value`` for an error message (``null`` for None).

    Bounded whatever the value: a YAML alias bomb (a list of lists of lists ... sharing one
    object) is shown by its first few items, never expanded.
    """
    if value is None:
        return "null (no value)"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int) and abs(value) > 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
    text = _SHORT.repr(value)
    if len(text) > limit:
        text = text[:limit] + "..."
    if isinstance(value, str):
        return "the text " + text
    if isinstance(value, (list, tuple, dict, set)):
        return f"a {type(value).__name__} {text}"
    return text


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxtuple, _SHORT.maxdict = 2, 5, 5, 4
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 60, 60, 40


def real(value: object, name: str, *, minimum: float | None = None, maximum: float | None = None,
         exclusive_minimum: bool = False) -> float:
    """``value`` as a finite float, optionally within ``[minimum, maximum]`` (or ``(minimum, ...``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParameterError(f"{name} must be a number, got {describe(value)}")
    try:
        number = float(value)
    except (OverflowError, ValueError, TypeError):
        raise InvalidParameterError(
            f"{name} must be a number a float can hold (|x| < 1.8e308), got {describe(value)}"
        ) from None
    if not math.isfinite(number):
        raise InvalidParameterError(f"{name} must be finite, got {number}")
    if minimum is not None:
        if exclusive_minimum and not number > minimum:
            raise InvalidParameterError(f"{name} must be greater than {minimum:g}, got {number:g}")
        if not exclusive_minimum and number < minimum:
            raise InvalidParameterError(f"{name} must be at least {minimum:g}, got {number:g}")
    if maximum is not None and number > maximum:
        raise InvalidParameterError(f"{name} must be at most {maximum:g}, got {number:g}")
    return number


def positive(value: object, name: str, *, maximum: float | None = None) -> float:
    """``value`` as a finite float > 0 (and <= ``maximum``)."""
    number = real(value, name, maximum=maximum)
    if number <= 0:
        raise InvalidParameterError(f"{name} must be positive, got {number:g}")
    return number


def integer(value: object, name: str, *, minimum: int | None = None,
            maximum: int | None = None) -> int:
    """``value`` as an int (integral floats accepted), optionally within ``[minimum, maximum]``."""
    bounds = _bounds_text(minimum, maximum)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParameterError(f"{name} must be an integer{bounds}, got {describe(value)}")
    if isinstance(value, numbers.Integral):
        number = int(value)
    else:
        as_float = float(value)
        if not (math.isfinite(as_float) and as_float == int(as_float)):
            raise InvalidParameterError(f"{name} must be an integer{bounds}, got {describe(value)}")
        number = int(as_float)
    low = -INT64_MAX - 1 if minimum is None else minimum
    high = INT64_MAX if maximum is None else maximum
    if not low <= number <= high:
        raise InvalidParameterError(f"{name} must be an integer{bounds or ' in the int64 range'}, "
                                    f"got {describe(number)}")
    return number


def boolean(value: object, name: str, *, allow_01: bool = False) -> bool:
    """``value`` as a bool: a real boolean or a YAML boolean word (see the module docstring)."""
    if isinstance(value, bool) or type(value).__name__ == "bool_":  # NumPy's bool_ as well
        return bool(value)
    if isinstance(value, str):
        word = value.strip().lower()
        if word in _TRUE_WORDS:
            return True
        if word in _FALSE_WORDS:
            return False
    if allow_01 and isinstance(value, numbers.Integral) and int(value) in (0, 1):
        return bool(int(value))
    accepted = "true or false" + (" (or 0 or 1)" if allow_01 else "")
    raise InvalidParameterError(f"{name} must be {accepted}, got {describe(value)}")


def _bounds_text(minimum: int | None, maximum: int | None) -> str:
    if minimum is not None and maximum is not None:
        return f" in {minimum}..{maximum}"
    if minimum is not None:
        return f" >= {minimum}"
    if maximum is not None:
        return f" <= {maximum}"
    return ""
