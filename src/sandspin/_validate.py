"""Checks of user input that raise ``ValueError`` naming the parameter, its value and the allowed range."""

import math


def check_number(name, value, low, high, low_open=False, high_open=False, unit=""):
    """``float(value)``, or ``ValueError`` unless ``low (<|<=) value (<|<=) high`` and finite."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number") from None
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r} is not a number")
    too_low = x <= low if low_open else x < low
    too_high = x >= high if high_open else x > high
    if not math.isfinite(x) or too_low or too_high:
        left = f"{low:g} {'<' if low_open else '<='} " if low != -math.inf else ""
        right = f" {'<' if high_open else '<='} {high:g}" if high != math.inf else ""
        suffix = f" ({unit})" if unit else ""
        raise ValueError(f"{name} = {value!r} is out of range: allowed {left}{name}{right}{suffix}")
    return x


def check_optional_number(name, value, *args, **kwargs):
    """Like :func:`check_number`, letting ``None`` through."""
    return None if value is None else check_number(name, value, *args, **kwargs)


def check_int(name, value, low):
    """``value``, or ``ValueError`` unless it is an integer ``>= low``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} = {value!r} is out of range: allowed integer {name} >= {low}")
    return value


def check_choice(name, value, choices):
    """``value``, or ``ValueError`` unless it is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not allowed: choose one of {', '.join(choices)}")
    return value
