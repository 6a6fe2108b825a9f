"""Checks of user input that raise :class:`ParameterError` naming the parameter, its value and what is allowed.

Examples
--------
>>> check_number("rpm", "fast", 0.0, math.inf, low_open=True, unit="rev/min")
Traceback (most recent call last):
...
sandspin._validate.ParameterError: rpm = 'fast' is not a number: allowed 0 < rpm (rev/min)
>>> try:
...     check_int("max_rotations", 2.5, 3)
... except ParameterError as err:
...     print(err)
...     print(err.parameter, err.value, err.allowed, sep=" | ")
max_rotations = 2.5 is not an integer: allowed integer max_rotations >= 3
max_rotations | 2.5 | integer max_rotations >= 3
>>> import numpy as np
>>> check_int("max_rotations", np.int64(10), 3), type(check_int("seed", np.uint8(1), 0))
(10, <class 'int'>)
"""

import math
import numbers


class ParameterError(ValueError):
    """Bad input: a ``ValueError`` whose one-line message names the parameter, its value and what is allowed.

    Attributes
    ----------
    parameter : str
        The parameter's name, e.g. ``"rpm"``, or where it sits, e.g. ``"segment[2].rpm"``.
    value
        The value given, as plain JSON data: ``None``, a bool, int, finite
        float or str, a list of those, else its ``repr`` (NaN as ``"nan"``).
    allowed : str or list of str
        What is allowed: a range such as ``"0 < rpm (rev/min)"``, a sentence,
        or the list of choices for a parameter that takes one of a few values.

    :meth:`as_dict` gives ``{"error", "parameter", "value", "allowed"}``, ready for ``json.dumps``.
    """

    def __init__(self, message, parameter, value, allowed):
        super().__init__(message)
        self.parameter = None if parameter is None else str(parameter)  # None: no one parameter is at fault
        self.value = plain(value)
        self.allowed = (
            list(allowed) if isinstance(allowed, list | tuple) else (None if allowed is None else str(allowed))
        )

    def __reduce__(self):  # pickles (Dask sends errors between processes) with its attributes
        return (type(self), (str(self), self.parameter, self.value, self.allowed))

    def as_dict(self):
        """The error as JSON-ready data: ``{"error": message, "parameter", "value", "allowed"}``, leaving out
        what is not known (no ``null`` fields)."""
        known = {"parameter": self.parameter, "value": self.value, "allowed": self.allowed}
        return {"error": str(self)} | {k: v for k, v in known.items() if v is not None}

    def within(self, prefix, parameter=None):
        """The same error, its message prefixed with ``prefix: `` and ``parameter`` (default: unchanged)."""
        return ParameterError(f"{prefix}: {self}", parameter or self.parameter, self.value, self.allowed)


def plain(value):
    """``value`` as plain JSON data (NumPy scalars as Python ones), else its ``repr``."""
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
        value = value.item()
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return repr(value)


def number_range(name, low, high, low_open=False, high_open=False, unit=""):
    """What :func:`check_number` allows, as text: ``0 <= alpha < 90 (degrees)``."""
    left = f"{low:g} {'<' if low_open else '<='} " if low != -math.inf else ""
    right = f" {'<' if high_open else '<='} {high:g}" if high != math.inf else ""
    middle = name if left or right else f"finite {name}"
    return f"{left}{middle}{right}" + (f" ({unit})" if unit else "")


def check_number(name, value, low, high, low_open=False, high_open=False, unit=""):
    """``float(value)``, or :class:`ParameterError` unless a finite ``low (<|<=) value (<|<=) high``.

    Strings and bools are not numbers, even ``"3"`` and ``True``.
    """
    allowed = number_range(name, low, high, low_open, high_open, unit)
    x = None
    if not isinstance(value, str | bytes | bool):
        try:
            x = float(value)
        except (TypeError, ValueError):
            pass
    if x is None:
        raise ParameterError(f"{name} = {value!r} is not a number: allowed {allowed}", name, value, allowed)
    too_low = x <= low if low_open else x < low
    too_high = x >= high if high_open else x > high
    if not math.isfinite(x) or too_low or too_high:
        raise ParameterError(f"{name} = {value!r} is out of range: allowed {allowed}", name, value, allowed)
    return x


def check_optional_number(name, value, *args, **kwargs):
    """Like :func:`check_number`, letting ``None`` through."""
    return None if value is None else check_number(name, value, *args, **kwargs)


def check_int(name, value, low, high=None):
    """``int(value)``, or :class:`ParameterError` unless an integer ``>= low`` (and ``<= high``).

    Any :class:`numbers.Integral` but a bool is an integer (NumPy's too); the
    result is a plain ``int``, so store it.
    """
    allowed = f"integer {name} >= {low}" if high is None else f"integer {low} <= {name} <= {high}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(f"{name} = {value!r} is not an integer: allowed {allowed}", name, value, allowed)
    if value < low or (high is not None and value > high):
        raise ParameterError(f"{name} = {value!r} is out of range: allowed {allowed}", name, value, allowed)
    return int(value)


def check_choice(name, value, choices):
    """``value``, or :class:`ParameterError` unless it is one of ``choices`` (``allowed`` is their list)."""
    choices = list(choices)
    try:
        known = not isinstance(value, bool) and value in choices
    except (TypeError, ValueError):  # an array, say
        known = False
    if not known:
        raise ParameterError(
            f"{name} = {value!r} is not allowed: choose one of {', '.join(map(str, choices))}", name, value, choices
        )
    return value


def check_bool(name, value):
    """``value``, or :class:`ParameterError` unless it is ``True`` or ``False``."""
    if not isinstance(value, bool):
        raise ParameterError(f"{name} = {value!r} is not allowed: choose true or false", name, value, ["true", "false"])
    return value


def check_string(name, value, what="a string"):
    """``value``, or :class:`ParameterError` unless it is a string."""
    if not isinstance(value, str):
        raise ParameterError(f"{name} = {value!r} is not allowed: give {what}", name, value, what)
    return value
