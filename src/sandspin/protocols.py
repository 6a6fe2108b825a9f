"""Protocols as data: schedules of the bucket's tilt α and rotation rate ω.

A :class:`Schedule` is an initial surface, a starting tilt and rate, and a
list of :class:`Segment` s, each lasting a number of rotations during which α
and ω are held, ramped linearly or jumped to a new value. The bucket turns by
δφ every step whatever ω is: the automaton is quasi-static, so only the phase
and the current ``ω²/g`` matter, not time. A schedule without ``rpm`` is
dimensionless (lengths in ``g/ω²``, ω fixed).

Schedules are built in Python, taken ready-made from :data:`PROTOCOLS`, or read
from TOML (:func:`read_toml`)::

    name = "omega-up"
    alpha = 45          # tilt at the start, degrees
    rpm = 150           # rotation rate at the start
    surface = "level"   # or "cone"
    # theta_start = 36  # optional: the rule's two angles for this run, degrees
    # theta_stop = 34   #   (default: the run's, i.e. the material's or theta_f)

    [[segment]]
    rotations = 60
    until_steady = true

    [[segment]]
    rotations = 60
    rpm = 250           # change defaults to "jump" when a target is given
    until_steady = true

Examples
--------
>>> s = omega_steps([150, 250], alpha=45)
>>> [(seg.change, seg.rpm) for seg in s.segments]
[('hold', None), ('jump', 250.0)]
>>> Segment(rotations=-1)
Traceback (most recent call last):
...
sandspin._validate.ParameterError: rotations = -1 is out of range: allowed 0 < rotations (rotations)
>>> Schedule([{"rotations": 2, "rpm": 0}], rpm=100)
Traceback (most recent call last):
...
sandspin._validate.ParameterError: segment 1: rpm = 0 is out of range: allowed 0 < rpm <= 1e+06 (rev/min)

Every bad value raises :class:`~sandspin._validate.ParameterError` (a
``ValueError``) with one line naming it; inside a segment its ``parameter``
says where, e.g. ``segment[1].rpm``.
"""

import math
import numbers
import os
import tomllib
from dataclasses import asdict, dataclass, fields

import numpy as np

from ._validate import (
    ParameterError,
    check_bool,
    check_choice,
    check_int,
    check_number,
    check_optional_number,
    check_string,
)
from .params.units import omega_squared_over_g  # noqa: F401  (schedules are in rpm; the one conversion is there)

CHANGES = ("hold", "ramp", "jump")
SURFACES = ("level", "cone")


def _check_alpha(name, value):
    return check_optional_number(name, value, 0.0, 90.0, high_open=True, unit="degrees")


#: The fastest rate a schedule may ask for, rev/min: ten times an ultracentrifuge's, far past any bucket of
#: sand, and low enough that ω²/g and every length times it stay finite (1e308 rpm gave R_k = nan, exit 0).
RPM_MAX = 1e6


def _check_rpm(name, value):
    return check_optional_number(name, value, 0.0, RPM_MAX, low_open=True, unit="rev/min")


def _check_rotations(name, value, low_open=True):
    return check_number(name, value, 0.0, math.inf, low_open=low_open, unit="rotations")


@dataclass(frozen=True)
class Segment:
    """A stretch of ``rotations`` during which α and ω are held, ramped or jumped.

    Parameters
    ----------
    rotations : float
        Duration, rotations (> 0); the longest it may last when ``until_steady``.
    alpha, rpm : float or None
        Targets for the tilt (degrees) and the rate (rev/min); ``None`` keeps
        the current value.
    change : {"hold", "ramp", "jump"} or None
        ``"jump"``: the targets hold from the segment's first step;
        ``"ramp"``: linear from the current values to the targets, reached at
        its last step; ``"hold"``: no targets. ``None`` picks ``"jump"`` when a
        target is given, else ``"hold"``.
    until_steady : bool
        End the segment early once the kink has stopped moving (after
        ``min_rotations``, over ``steady_rotations``; not for ramps).
    """

    rotations: float
    alpha: float | None = None
    rpm: float | None = None
    change: str | None = None
    until_steady: bool = False

    def __post_init__(self):
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        set_("rotations", _check_rotations("rotations", self.rotations))
        set_("alpha", _check_alpha("alpha", self.alpha))
        set_("rpm", _check_rpm("rpm", self.rpm))
        targets = self.alpha is not None or self.rpm is not None
        change = self.change if self.change is not None else ("jump" if targets else "hold")
        set_("change", check_choice("change", change, CHANGES))
        if change == "hold" and targets:
            raise ParameterError(
                "change = 'hold' is not allowed with a target alpha or rpm: use 'jump' or 'ramp'",
                "change",
                change,
                ["jump", "ramp"],
            )
        if change != "hold" and not targets:
            raise ParameterError(
                f"change = {change!r} needs a target: give alpha or rpm", "change", change, "a target alpha or rpm"
            )
        check_bool("until_steady", self.until_steady)
        if self.until_steady and change == "ramp":
            raise ParameterError(
                "until_steady = true is not allowed for a ramp: a ramp ends when it reaches its target",
                "until_steady",
                True,
                "false for a ramp",
            )

    def steps(self, steps_per_rotation):
        """Number of steps, ``round(rotations · steps_per_rotation)`` (at least one)."""
        return max(1, round(self.rotations * steps_per_rotation))

    def values(self, alpha, rpm, steps, first=0, count=None):
        """Tilt (degrees) and rate of steps ``first … first + count - 1`` of ``steps``, starting from ``alpha``
        and ``rpm`` (default: every step).

        Only the steps asked for are made, so that a driver taking a rotation at a time needs memory for a
        rotation, not for the whole segment.

        Examples
        --------
        >>> ramp = Segment(rotations=1, alpha=50, change="ramp")
        >>> whole, _ = ramp.values(40.0, None, 10)
        >>> part, _ = ramp.values(40.0, None, 10, first=4, count=3)
        >>> bool((part == whole[4:7]).all()), part.tolist()
        (True, [45.0, 46.0, 47.0])
        """
        count = steps - first if count is None else count
        index = np.arange(first + 1, first + count + 1)
        fraction = index / steps if self.change == "ramp" else np.ones(count)

        def follow(start, target):
            if target is None or start is None:
                return np.full(count, np.nan if start is None else start)
            return start + (target - start) * fraction

        return follow(alpha, self.alpha), follow(rpm, self.rpm)


@dataclass(frozen=True)
class Schedule:
    """A protocol: the initial surface, the starting α and ω, and the segments.

    Parameters
    ----------
    segments : sequence of Segment or dict
        What happens, in order (dicts are passed to :class:`Segment`).
    alpha : float
        Tilt at the start, degrees.
    rpm : float or None
        Rate at the start, rev/min; ``None`` for a dimensionless run.
    surface : {"level", "cone"}
        ``"level"``: the sand's free surface is level (horizontal in the lab)
        at the starting tilt, as after tilting a bucket at rest;
        ``"cone"``: a conical heap at the angle of repose, apex on the axis.
    name : str
        A label carried into results.
    theta_start, theta_stop : float or None
        The rule's two angles for the run, degrees (a property of the sand,
        not of a segment); ``None`` keeps the run's parameters'.
    """

    segments: tuple
    alpha: float = 45.0
    rpm: float | None = None
    surface: str = "level"
    name: str = "custom"
    theta_start: float | None = None
    theta_stop: float | None = None

    def __post_init__(self):
        if self.alpha is None:  # a schedule starts somewhere
            raise ParameterError(
                "alpha = None is not allowed: give the tilt at the start", "alpha", None, "0 <= alpha < 90 (degrees)"
            )
        object.__setattr__(self, "alpha", _check_alpha("alpha", self.alpha))
        object.__setattr__(self, "rpm", _check_rpm("rpm", self.rpm))
        check_choice("surface", self.surface, SURFACES)
        check_string("name", self.name)
        for angle in ("theta_start", "theta_stop"):
            value = check_optional_number(angle, getattr(self, angle), 0.0, 90.0, True, True, "degrees")
            object.__setattr__(self, angle, value)
        if None not in (self.theta_start, self.theta_stop) and self.theta_stop > self.theta_start:
            allowed = f"theta_stop <= theta_start = {self.theta_start:g} (degrees)"
            raise ParameterError(
                f"theta_stop = {self.theta_stop:g} is out of range: allowed {allowed}",
                "theta_stop",
                self.theta_stop,
                allowed,
            )
        _check_segment_list("segments", self.segments)
        segments = []
        for i, seg in enumerate(self.segments, start=1):
            if not isinstance(seg, Segment | dict):
                what = f"a table of segment keys ({', '.join(f.name for f in fields(Segment))})"
                raise ParameterError(
                    f"segment {i} = {seg!r} is not allowed: give {what}",
                    f"segment[{i}]",
                    seg,
                    "a table of segment keys",
                )
            try:
                segments.append(_segment(seg))
            except ParameterError as err:
                raise err.within(f"segment {i}", f"segment[{i}].{err.parameter}") from None
            if self.rpm is None and segments[-1].rpm is not None:
                raise ParameterError(
                    f"segment {i}: rpm is not allowed in a dimensionless schedule (give the schedule an rpm)",
                    f"segment[{i}].rpm",
                    segments[-1].rpm,
                    "no rpm in a dimensionless schedule",
                )
        object.__setattr__(self, "segments", tuple(segments))

    def _repr_html_(self):
        """A table of the segments for a notebook, under where the schedule starts."""
        from ._html import table

        start = f"schedule {self.name!r}: from alpha = {self.alpha:g} deg" + (
            f", {self.rpm:g} rpm" if self.physical else " (dimensionless)"
        )
        start += f", a {self.surface} surface"
        header = ("segment", "rotations", "alpha (deg)", "rpm", "change", "until steady")
        rows = [
            (i, s.rotations, s.alpha, s.rpm, s.change, "yes" if s.until_steady else "no")
            for i, s in enumerate(self.segments, start=1)
        ]
        return table(start, header, rows)

    @property
    def physical(self):
        """True when the schedule sets a rotation rate (the run is in metres)."""
        return self.rpm is not None

    def final_rpm(self):
        """The rate at the end of the schedule."""
        rpm = self.rpm
        for seg in self.segments:
            rpm = seg.rpm if seg.rpm is not None else rpm
        return rpm

    def as_dict(self):
        """Plain data (what :func:`from_dict` reads and TOML holds)."""
        out = {k: v for k, v in asdict(self).items() if k != "segments" and v is not None}
        out["segment"] = [{k: v for k, v in asdict(s).items() if v is not None} for s in self.segments]
        return out


def _check_segment_list(name, segments):
    """A non-empty list (or tuple) of segments, not one segment, a number or a string."""
    if not isinstance(segments, list | tuple) or not segments:
        what = "one or more [[segment]] tables" if name == "segment" else "a non-empty list of segments"
        raise ParameterError(f"{name} = {segments!r} is not allowed: give {what}", name, segments, what)


def _segment(seg):
    if isinstance(seg, Segment):
        return seg
    allowed = [f.name for f in fields(Segment)]
    unknown = sorted(set(seg) - set(allowed), key=str)
    if unknown:
        raise ParameterError(
            f"unknown key {unknown[0]!r}: allowed keys are {', '.join(allowed)}",
            str(unknown[0]),
            seg[unknown[0]],
            allowed,
        )
    if "rotations" not in seg:
        raise ParameterError(
            "rotations is missing: give the segment's duration in rotations", "rotations", None, "0 < rotations"
        )
    return Segment(**seg)


def from_dict(data):
    """A :class:`Schedule` from plain data: top-level keys and a ``segment`` list."""
    if not isinstance(data, dict):
        raise ParameterError(f"protocol = {data!r} is not allowed: give a table", "protocol", data, "a table")
    allowed = ["name", "alpha", "rpm", "surface", "theta_start", "theta_stop", "segment"]
    unknown = sorted(set(data) - set(allowed), key=str)
    if unknown:
        raise ParameterError(
            f"unknown key {unknown[0]!r} in the protocol: allowed keys are {', '.join(allowed)}",
            str(unknown[0]),
            data[unknown[0]],
            allowed,
        )
    if "segment" not in data:
        raise ParameterError(
            "segment is missing: give at least one [[segment]] table",
            "segment",
            None,
            "one or more [[segment]] tables",
        )
    _check_segment_list("segment", data["segment"])
    return Schedule(
        data["segment"],
        **{k: data[k] for k in ("alpha", "rpm", "surface", "name", "theta_start", "theta_stop") if k in data},
    )


def read_toml(path):
    """Read a :class:`Schedule` from a TOML file (format in the module docstring)."""
    try:
        with open(path, "rb") as f:
            raw = f.read()
        # A byte-order mark is no part of TOML, but editors on Windows write one: read past it.
        data = tomllib.loads(raw.removeprefix(b"\xef\xbb\xbf").decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ParameterError(
            f"protocol = {str(path)!r} is not UTF-8 text (byte {raw[err.start]:#04x} at {err.start}): give a TOML file",
            "protocol",
            str(path),
            "a TOML file",
        ) from None
    except OSError as err:
        raise ParameterError(
            f"protocol = {str(path)!r} cannot be read: {err.strerror}", "protocol", str(path), "a readable TOML file"
        ) from None
    except tomllib.TOMLDecodeError as err:
        message = " ".join(str(err).split())  # one line
        raise ParameterError(
            f"protocol = {str(path)!r} is not valid TOML: {message}", "protocol", str(path), "a TOML file"
        ) from None
    data.setdefault("name", os.path.splitext(os.path.basename(str(path)))[0])
    return from_dict(data)


# Ready-made protocols of the paper --------------------------------------------------------------

#: Longest a segment that waits for the steady state may last, rotations.
STEADY_ROTATIONS_MAX = 60


def tilt_then_spin(alpha=45.0, rpm=None, rotations=STEADY_ROTATIONS_MAX):
    """Fig. 5(a): tilt the bucket at rest (level surface), then spin until the kink is steady."""
    rotations = _check_rotations("rotations", rotations)
    return Schedule([Segment(rotations, until_steady=True)], alpha=alpha, rpm=rpm, name="tilt-then-spin")


def spin_then_tilt(alpha=45.0, rpm=None, tilt_rotations=10, rotations=STEADY_ROTATIONS_MAX):
    """Fig. 5(b): a conical heap spun upright for one rotation, tilted linearly over ``tilt_rotations``."""
    alpha = _check_alpha("alpha", alpha)
    tilt_rotations = _check_rotations("tilt_rotations", tilt_rotations, low_open=False)
    rotations = _check_rotations("rotations", rotations)
    if tilt_rotations:
        tilt = [Segment(tilt_rotations, alpha=alpha, change="ramp"), Segment(rotations, until_steady=True)]
    else:
        tilt = [Segment(rotations, alpha=alpha, change="jump", until_steady=True)]
    return Schedule([Segment(1), *tilt], alpha=0.0, rpm=rpm, surface="cone", name="spin-then-tilt")


def alpha_jump(alpha_from=40.0, alpha_to=65.0, rpm=230.0, rotations=STEADY_ROTATIONS_MAX):
    """The paper's hysteresis run: a steady kink at ``alpha_from``, then α jumps to ``alpha_to`` at fixed ω."""
    alpha_from, alpha_to = _check_alpha("alpha_from", alpha_from), _check_alpha("alpha_to", alpha_to)
    rotations = _check_rotations("rotations", rotations)
    steady = Segment(rotations, until_steady=True)
    jump = Segment(rotations, alpha=alpha_to, until_steady=True)
    return Schedule([steady, jump], alpha=alpha_from, rpm=rpm, name="alpha-jump")


def omega_steps(rpms, alpha=45.0, rotations=STEADY_ROTATIONS_MAX, name="omega-steps"):
    """Tilt then spin at ``rpms[0]``; then jump to each next rate, each held until the kink is steady."""
    if isinstance(rpms, str) or not hasattr(rpms, "__iter__"):
        raise ParameterError(
            f"rpms = {rpms!r} is not allowed: give a list of rates (rev/min)", "rpms", rpms, "a list of rates"
        )
    rpms = list(rpms)
    if not rpms:
        raise ParameterError("rpms = [] is not allowed: give at least one rate", "rpms", [], "at least one rate")
    rpms = [_check_rpm(f"rpms[{i}]", r) for i, r in enumerate(rpms)]
    rotations = _check_rotations("rotations", rotations)
    segments = [Segment(rotations, until_steady=True)]
    segments += [Segment(rotations, rpm=r, until_steady=True) for r in rpms[1:]]
    return Schedule(segments, alpha=alpha, rpm=rpms[0], name=name)


def omega_up(rpm_from=150.0, rpm_to=250.0, alpha=45.0, rotations=STEADY_ROTATIONS_MAX):
    """ω raised in one step."""
    rpm_from, rpm_to = _check_rpm("rpm_from", rpm_from), _check_rpm("rpm_to", rpm_to)
    return omega_steps([rpm_from, rpm_to], alpha, rotations, name="omega-up")


def omega_down(rpm_from=250.0, rpm_to=150.0, alpha=45.0, rotations=STEADY_ROTATIONS_MAX):
    """ω lowered in one step."""
    rpm_from, rpm_to = _check_rpm("rpm_from", rpm_from), _check_rpm("rpm_to", rpm_to)
    return omega_steps([rpm_from, rpm_to], alpha, rotations, name="omega-down")


def omega_random(rng=0, rpm_to=200.0, alpha=45.0, changes=4, low=150.0, high=300.0, rotations=STEADY_ROTATIONS_MAX):
    """``changes`` rates drawn uniformly from ``[low, high]`` (seeded), then ``rpm_to``.

    ``rng`` is a :class:`numpy.random.Generator` or a seed (an integer >= 0).

    Examples
    --------
    >>> omega_random(changes=-1)
    Traceback (most recent call last):
    ...
    sandspin._validate.ParameterError: changes = -1 is out of range: allowed integer changes >= 0
    """
    if not isinstance(rng, np.random.Generator):
        allowed = "a numpy.random.Generator or an integer seed rng >= 0"
        integer = isinstance(rng, numbers.Integral) and not isinstance(rng, bool)
        if not integer or rng < 0:
            why = "is out of range" if integer else "is not an integer"
            raise ParameterError(f"rng = {rng!r} {why}: allowed {allowed}", "rng", rng, allowed)
        rng = np.random.default_rng(int(rng))
    changes = check_int("changes", changes, 0)
    rpm_to = _check_rpm("rpm_to", rpm_to)
    given_high = high
    low, high = _check_rpm("low", low), _check_rpm("high", high)
    if low is None or high is None:
        raise ParameterError(
            f"low, high = {low!r}, {high!r} is not allowed: give both rates (rev/min)",
            "low" if low is None else "high",
            None,
            "0 < rate (rev/min)",
        )
    if high < low:
        allowed = f"high >= low = {low:g} (rev/min)"
        raise ParameterError(f"high = {given_high!r} is out of range: allowed {allowed}", "high", given_high, allowed)
    rates = rng.uniform(low, high, size=changes).round(1).tolist()
    return omega_steps([*rates, rpm_to], alpha, rotations, name="omega-random")


#: The ready-made protocols by name.
PROTOCOLS = {
    "tilt-then-spin": tilt_then_spin,
    "spin-then-tilt": spin_then_tilt,
    "alpha-jump": alpha_jump,
    "omega-up": omega_up,
    "omega-down": omega_down,
    "omega-random": omega_random,
}


def preparation(alpha=None, rpm=None, init="tilt", tilt_rotations=None, rotations=None):
    """The schedule of a preparation of Fig. 5 (``init``: ``"tilt"`` or ``"spin-then-tilt"``) at ``rpm``
    (``None``: dimensionless); the tilt and the rotations left out take :class:`~sandspin.params.RunParams`'
    defaults.

    >>> [seg.change for seg in preparation(50, 230, "spin-then-tilt").segments]
    ['hold', 'ramp', 'hold']
    """
    from .params import INIT_CHOICES, RunParams

    check_choice("init", init, INIT_CHOICES)
    defaults = RunParams()
    alpha = defaults.alpha if alpha is None else alpha
    rotations = defaults.max_rotations if rotations is None else rotations
    if init == "tilt":
        return tilt_then_spin(alpha, rpm, rotations)
    tilt_rotations = defaults.tilt_rotations if tilt_rotations is None else tilt_rotations
    return spin_then_tilt(alpha, rpm, tilt_rotations, rotations)


def for_params(params):
    """The dimensionless schedule of a :class:`~sandspin.params.RunParams` run."""
    return preparation(params.alpha, None, params.init, params.tilt_rotations, params.max_rotations)


def ready_made(name, **options):
    """The ready-made protocol ``name`` built with ``options`` (``None`` values are left at their defaults).

    Examples
    --------
    >>> ready_made("omega-up", rpm_to=300).segments[-1].rpm
    300.0
    >>> try:
    ...     ready_made("alpha-jump", rpm_from=100)
    ... except ValueError as err:
    ...     print(err)
    rpm_from is not allowed for protocol 'alpha-jump': allowed alpha_from, alpha_to, rpm, rotations
    """
    import inspect

    build = PROTOCOLS.get(name) if isinstance(name, str) else None
    if build is None:
        raise ParameterError(
            f"protocol = {name!r} is not allowed: choose one of {', '.join(PROTOCOLS)}, or a TOML file",
            "protocol",
            name,
            [*PROTOCOLS, "a TOML file"],
        )
    allowed = list(inspect.signature(build).parameters)
    given = {k: v for k, v in options.items() if v is not None}
    for key in given:
        if key not in allowed:
            raise ParameterError(
                f"{key} is not allowed for protocol {name!r}: allowed {', '.join(allowed)}", key, given[key], allowed
            )
    return build(**given)
