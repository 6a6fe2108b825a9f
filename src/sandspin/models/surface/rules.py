"""The rules that step the whole surface, by name, and what every rule shares: its arguments and its record.

A rule is one folder under ``models/surface/`` with two parts:

* an options class (a frozen dataclass of the rule's own options, with their defaults and metadata, and a
  ``check(params)`` that validates them against the run and returns them), imported when the parameters are
  made: it must not import Numba;
* a stepping module, imported only when a run uses the rule: ``new_state(params, grid)``, whose state has
  ``arrays()``, ``restore(arrays)`` and ``check(params, grid)``, and
  ``advance(h, params, grid, phases, alphas, w2g=1.0, frame_steps=(), state=None)`` returning a
  :class:`StepStats`.

:func:`register` adds a rule; ``SurfaceParams(rule=name)`` then runs it through the same driver, dataset and
command line as the built-in ones (docs/architecture.md, "Adding a surface rule").

Examples
--------
>>> sorted(RULES)
['bond-clip', 'projection']
>>> rule_named("projection").options()
ProjectionOptions(line_map='exact')
"""

import importlib
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from ..._validate import check_choice
from .bondclip.options import BondClipOptions
from .projection.options import ProjectionOptions


@dataclass(frozen=True)
class SurfaceRule:
    """One rule of the whole surface.

    Attributes
    ----------
    name : str
        What ``SurfaceParams(rule=…)`` and ``--rule`` call it.
    options : type
        Its options class (see the module's docstring).
    stepper : str or object
        Its stepping module, or its import path (imported on first use).
    description : str
        The ``model`` attribute of a run's dataset.
    """

    name: str
    options: type
    stepper: object
    description: str

    def load(self):
        """The stepping module (``new_state``, ``advance``), imported now if it was given by name."""
        return importlib.import_module(self.stepper) if isinstance(self.stepper, str) else self.stepper


#: Every rule of the whole surface, by name; the first is the default.
RULES = {}


def register(rule):
    """Add ``rule`` (a :class:`SurfaceRule`) under its name; returns it. A name already taken is refused."""
    if rule.name in RULES:
        raise ValueError(f"rule = {rule.name!r} is already registered: give the new rule another name")
    RULES[rule.name] = rule
    return rule


def unregister(name):
    """Remove the rule ``name`` (a test's own rule, say); the built-in rules stay."""
    if name in _BUILT_IN:
        raise ValueError(f"rule = {name!r} is built in: it cannot be removed")
    RULES.pop(name, None)


def rule_named(name):
    """The registered :class:`SurfaceRule` called ``name``; a message naming the choices otherwise."""
    check_choice("rule", name, RULES)
    return RULES[name]


register(
    SurfaceRule(
        "projection",
        ProjectionOptions,
        "sandspin.models.surface.projection.rule",
        "2D surface automaton, each step the L2 projection onto the stable surfaces (a sweeping process), "
        "after Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)",
    )
)
register(
    SurfaceRule(
        "bond-clip",
        BondClipOptions,
        "sandspin.models.surface.bondclip.rule",
        "2D surface automaton, the 1D rules along every line with a cross slope (bond clipping), "
        "after Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)",
    )
)
_BUILT_IN = tuple(RULES)


def option_fields():
    """Every registered rule's own options, as ``(rule, dataclass field)`` pairs, in the order of the registry."""
    return [(rule, f) for rule in RULES.values() for f in fields(rule.options)]


@dataclass
class StepStats:
    """What a rule's ``advance`` saw: per-cell extremes, saved frames, relaxation rounds per step, and, from a
    rule that knows which grains it moved, ``flux``: the sand the steps carried, ``(q_x, q_y)`` at each cell
    (shape ``(2, ny, nx)``, a length squared: height times distance, added up over the steps), or ``None``."""

    h_min: np.ndarray
    h_max: np.ndarray
    frames: np.ndarray
    rounds: np.ndarray
    flux: np.ndarray | None = None

    def record(self, frame_steps):
        """The :class:`StepRecord` a rule's kernel writes these into (flat views, no copies)."""
        return StepRecord(
            h_min=self.h_min.reshape(-1),
            h_max=self.h_max.reshape(-1),
            frames=self.frames.reshape(frame_steps.size, self.h_min.size),
            rounds=self.rounds,
            frame_steps=frame_steps,
        )


class StepRecord(NamedTuple):
    """What a rule's kernel ``advance`` writes: per-cell extremes, saved surfaces and the rounds of each step.

    Attributes
    ----------
    h_min, h_max : ndarray of float, one per cell
        The lowest and highest height of each cell (updated in place, from their values on entry).
    frames : ndarray of float, shape (len(frame_steps), n_cells)
        ``frames[f]`` receives the surface after step ``frame_steps[f]``.
    rounds : ndarray of int64, one per step
        The rounds each step took (the projection's rounds, or the sweeps over the directions of a line rule).
    frame_steps : ndarray of int64, increasing
        The steps whose surface is kept.
    """

    h_min: np.ndarray
    h_max: np.ndarray
    frames: np.ndarray
    rounds: np.ndarray
    frame_steps: np.ndarray


def state_for(kind, state, params, grid):
    """The state a rule's ``advance`` uses: ``state`` checked against ``params`` and ``grid``, or a fresh
    ``kind`` (the rule's ``State``) for them when it is ``None``."""
    if state is None:
        return kind.of(params, grid)
    state.check(params, grid)
    return state


def step_arguments(h, grid, phases, alphas, w2g, frame_steps):
    """The arguments of a rule's ``advance`` as its kernel takes them, and a fresh :class:`StepStats` for its
    record.

    Writable C-contiguous copies, so each kernel is only ever compiled for one signature. Refuses integer
    ``w2g`` (step indices meant for ``frame_steps``) and an ``h`` the kernel cannot change in place.
    """
    if np.ndim(w2g) and np.asarray(w2g).dtype.kind in "biu":
        # Step indices where frame_steps came sixth, before w2g did.
        raise TypeError(f"w2g must be floats (omega^2/g), not {np.asarray(w2g).dtype}: pass frame_steps=... by name")
    phases = np.array(phases, dtype=float)
    alphas = np.array(alphas, dtype=float)
    w2gs = np.array(np.broadcast_to(np.asarray(w2g, dtype=float), phases.shape))
    frame_steps = np.array(frame_steps, dtype=np.int64)
    if not h.flags.c_contiguous or not h.flags.writeable or h.dtype != np.float64 or h.shape != grid.mask.shape:
        raise ValueError(
            f"h must be a writable C-contiguous float64 array of shape {grid.mask.shape}: it is changed in place"
        )
    stats = StepStats(h.copy(), h.copy(), np.empty((frame_steps.size, *h.shape)), np.empty(phases.size, np.int64))
    return phases, alphas, w2gs, frame_steps, stats
