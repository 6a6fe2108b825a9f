"""What each parameter says of itself: read from ``dataclasses.field(metadata=...)`` of the run classes.

Every user-facing field of the four run classes (:mod:`sandspin.params.runs`, :mod:`sandspin.params.options`)
and of each registered surface rule's options class declares, once:

``help``
    What the command line shows; ``(default …)`` is appended (:meth:`Parameter.help_text`) unless it
    speaks of its default itself (``{default}`` in it becomes the defaults).
``unit``
    Its unit, shown after the help (``"degrees"``, ``"cm"``).
``default_help``
    What the help says of the default when the defaults alone do not tell (``"default theta_f"``);
    ``{default}`` in it becomes them (:meth:`Parameter.default_text`).
``flag``
    Its flag, or a tuple of flags (the first names the parsed value), when it is not ``--`` + the name with
    ``_`` made ``-``.
``choices``
    Its choices: a tuple, or a function that gives them when asked (the rules registered by then).
``metavar``
    One name for each of its values (two: a pair, such as ``box``); such a parameter is not swept.
``min``
    The smallest integer its flag takes, checked by the parser so that the message names the flag.
``schedule``
    ``True``: a run in physical units takes it too, in its schedule rather than its parameters (the tilt,
    the preparation, the rotations).
``sweep_only``
    ``True``: only a sweep sets it; the commands that run one point (``run``, ``run2d``, ...) have no flag
    for it.

Which runs take a parameter is where it is declared: a field of :class:`~.runs.RunParams` and not of
:class:`~.runs.ExperimentParams` belongs to dimensionless runs, one of :class:`~.options.SurfaceOptions` or
of a rule's options to the whole surface (2D). A field without ``help`` is not the user's to set
(``rule_options``: the rule's options come one by one).

Examples
--------
>>> p = parameters()["dR"]
>>> p.flags, p.dest, p.dimensionless_only, p.default_text()
(('--dR',), 'dR', True, '0.01; 2D 0.05')
>>> parameters()["max_rotations"].flags
('--rotations', '--max-rotations')
>>> parameters()["line_map"].rule
'projection'
"""

from dataclasses import dataclass, fields
from types import MappingProxyType

from .options import SurfaceOptions
from .runs import RUN_CLASSES


@dataclass(frozen=True)
class Parameter:
    """One user-facing parameter: its name, metadata, and where it is declared.

    ``classes`` are the run classes (of :data:`~.runs.RUN_CLASSES`) with the field; a rule's option has
    none, its ``rule`` says whose it is. ``defaults`` pairs each declaring class (or the rule's options
    class) with its default.
    """

    name: str
    metadata: MappingProxyType
    type: object
    classes: tuple
    defaults: tuple
    rule: str | None = None

    @property
    def flags(self):
        """Its flags, the first giving :attr:`dest`."""
        flag = self.metadata.get("flag", "--" + self.name.replace("_", "-"))
        return (flag,) if isinstance(flag, str) else tuple(flag)

    @property
    def flag(self):
        return self.flags[0]

    @property
    def dest(self):
        """The name of its parsed value (``args.rotations`` for ``max_rotations``)."""
        return self.flag.lstrip("-").replace("-", "_")

    @property
    def choices(self):
        choices = self.metadata.get("choices")
        return choices() if callable(choices) else choices

    @property
    def surface_only(self):
        """Whether only the whole surface (2D) takes it."""
        return self.rule is not None or all(issubclass(cls, SurfaceOptions) for cls in self.classes)

    @property
    def physical_only(self):
        """Whether only runs in physical units take it."""
        return bool(self.classes) and not self.metadata.get("schedule") and all(map(_physical, self.classes))

    @property
    def dimensionless_only(self):
        """Whether only dimensionless runs take it."""
        return bool(self.classes) and not self.metadata.get("schedule") and not any(map(_physical, self.classes))

    def takes(self, cls):
        """Whether a run of class ``cls`` takes it: as a field, or (physical runs) in its schedule."""
        if self.rule is not None:
            return issubclass(cls, SurfaceOptions)
        return cls in self.classes or bool(self.metadata.get("schedule"))

    def default_text(self):
        """The defaults as the help says them: the first class's, then each that differs (``0.01; 2D 0.05``)."""
        shown = []
        first = None
        for cls, value in self.defaults:
            if value is None:
                continue
            if first is None:
                first = cls
                shown.append((value, _show(value)))
            elif all(value != v for v, _ in shown):
                shown.append((value, f"{_tag(cls, first)} {_show(value)}".strip()))
        return "; ".join(text for _, text in shown)

    def help_text(self):
        """The help of its flag: the help, its unit, its defaults."""
        text, default = self.metadata["help"], self.default_text()
        if self.metadata.get("unit"):
            text = f"{text}, {self.metadata['unit']}"
        said = self.metadata.get("default_help", "default {default}" if default else None)
        if "{default}" in text:
            text = text.replace("{default}", default)
        elif said and "default" not in text:
            text = f"{text} ({said.format(default=default)})"
        return text


def _physical(cls):
    return hasattr(cls, "radius_cm")


def _tag(cls, first):
    """How ``cls`` differs from ``first``: ``2D``, ``physical``, ``2D physical``."""
    parts = []
    if getattr(cls, "dimensions", 2) != getattr(first, "dimensions", 2):
        parts.append(f"{cls.dimensions}D")
    if _physical(cls) != _physical(first):
        parts.append("physical" if _physical(cls) else "dimensionless")
    return " ".join(parts)


def _show(value):
    return " ".join(map(str, value)) if isinstance(value, tuple) else str(value)


def _default(f):
    return f.default_factory() if callable(f.default_factory) else f.default


def parameters():
    """Every user-facing parameter, by name: the run classes' fields, then the rules' options (every rule
    registered now), in the order of :data:`~.runs.RUN_CLASSES` and of their fields.

    A field declared again by a subclass (a new default) keeps the metadata of its first declaration.
    """
    from ..models.surface.rules import option_fields

    found = {}
    for cls in RUN_CLASSES:
        for f in fields(cls):
            entry = found.setdefault(f.name, {"metadata": {}, "type": f.type, "classes": [], "defaults": []})
            entry["metadata"] = entry["metadata"] or f.metadata
            entry["classes"].append(cls)
            entry["defaults"].append((cls, _default(f)))
    out = {
        name: Parameter(
            name, MappingProxyType(dict(e["metadata"])), e["type"], tuple(e["classes"]), tuple(e["defaults"])
        )
        for name, e in found.items()
        if "help" in e["metadata"]
    }
    for rule, f in option_fields():
        if "help" in f.metadata and f.name not in out:
            metadata = MappingProxyType(dict(f.metadata))
            out[f.name] = Parameter(f.name, metadata, f.type, (), ((rule.options, _default(f)),), rule.name)
    return out
