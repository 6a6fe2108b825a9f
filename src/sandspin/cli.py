"""The ``sandspin`` command line: parses arguments and calls the API, nothing more.

Bad input ends with a one-line message naming the parameter, exit code 2, no
traceback and no file written; with ``--json`` the error is also one JSON
object on standard output (``{"error", "parameter", "value", "allowed"}``).
Options left out keep the defaults of :mod:`sandspin.params`; those that do
not fit the run asked for are refused. The run parameters' flags are made
from their fields' metadata (:mod:`sandspin.params.metadata`): help, unit,
flag, choices and which runs take them are declared there, once. Only light
modules are imported here: each command imports what it needs, so
``sandspin --help`` starts fast.
"""

import argparse
import contextlib
import json
import logging
import math
import os
import re
import sys
import threading
import time
import warnings
from dataclasses import fields

import shtab

from ._io import check_output
from ._validate import ParameterError
from ._version import __version__
from .dem.params import DEMRun
from .models.outputs import text_number as _fmt
from .models.surface.rules import rule_named
from .params import (
    RUN_CLASSES,
    ExperimentParams,
    ModelOptions,
    RunParams,
    SurfaceExperimentParams,
    SurfaceOptions,
    SurfaceParams,
    material_angles,
    params_class,
)
from .params.metadata import parameters

_DEFAULTS = RunParams()
MODELS = ("1d", "2d")
_DEM_DEFAULTS = DEMRun()
#: What a sweep's parameters take, in its help.
_VALUES = "each takes start:stop:step (stop excluded), a,b,c, or one value (held fixed)"


class UsageError(ValueError):
    """A command line argparse refused (unknown option, bad choice, missing argument)."""


class _Parser(argparse.ArgumentParser):
    """Refuses abbreviated options (``--radius`` is not ``--radius-cm``) and raises :class:`UsageError`."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        raise UsageError(message)


def _count(name, low=1):
    """The parser of an option that takes an integer >= ``low``, checked here so the message names it."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{name} = {value} is out of range: allowed integer {name} >= {low}")
        return value

    return parse


def add_params(p, classes, skip=()):
    """Add to ``p`` the flag of every parameter that runs of ``classes`` take, but those named in ``skip``.

    Help, type, choices and flags come from the fields' metadata (:mod:`sandspin.params.metadata`); the rules'
    options are those of every rule registered now. Parameters only a sweep sets get no flag.
    """
    shared = {f.name for f in fields(ModelOptions)}
    listed = sorted(parameters().values(), key=lambda param: (param.surface_only, param.name in shared))
    for param in listed:  # the run's own first, then what every model shares, then the whole surface's
        if param.name in skip or param.metadata.get("sweep_only"):
            continue
        if any(param.takes(cls) for cls in classes):
            p.add_argument(*param.flags, dest=param.dest, help=_help(param), **_argument(param))


def _help(param):
    return param.help_text().replace("%", "%%")


def _argument(param):
    """``add_argument``'s type, choices, nargs and metavar of ``param``."""
    meta, kw = param.metadata, {}
    if "metavar" in meta:
        kw.update(type=float, nargs=len(meta["metavar"]), metavar=meta["metavar"])
    elif "min" in meta:
        kw["type"] = _count(param.dest, meta["min"])
    elif param.type is int:
        kw["type"] = int
    elif "float" in str(param.type):
        kw["type"] = float
    if param.choices is not None:
        kw["choices"] = list(param.choices)
    return kw


def _common_options(p, json_help="print one JSON object with the numbers"):
    p.add_argument("--json", action="store_true", help=json_help)
    memory = "refuse a run whose estimated memory is over SIZE, e.g. 8G (default: half the machine's memory)"
    p.add_argument("--max-memory", metavar="SIZE", help=memory)


def _model_option(p):
    p.add_argument(
        "--model", choices=MODELS, default="1d", help="1d: the paper's diameter (default); 2d: the whole surface"
    )


def _frames_option(p, frames):
    p.add_argument(
        "--frames",
        type=_count("frames", low=0),
        default=frames,
        help=f"2D: surfaces of the last rotation to keep (default {frames})",
    )


def _surface_only():
    """The options only the whole surface (2D) takes, as their names in ``args``: those of SurfaceOptions and of
    every rule's options, and ``frames``."""
    return [p.dest for p in parameters().values() if p.surface_only] + ["frames"]


def _sweep_parameters():
    """Every parameter a sweep may vary, as ``(name, flags, help)``: the runs' and the rate (not the pairs)."""
    out = [
        (p.name, p.flags, _help(p))
        for p in parameters().values()
        if "metavar" not in p.metadata  # box and axis: pairs, not swept
    ]
    return [*out, ("rpm", ("--rpm",), "rotation rate, rev/min: the runs are in physical units")]


def _given(args, *names):
    return {name: getattr(args, name) for name in names if getattr(args, name, None) is not None}


def _refuse(args, names, why):
    for name in names:
        value = getattr(args, name, None)
        if value is not None and not (name == "frames" and value == 0):
            flag = "--" + name.replace("_", "-")
            raise ParameterError(f"{flag} is not allowed here: {why}", name, value, why)


def _kwargs(args, cls):
    """The fields of ``cls`` that ``args`` gives, as keywords (pairs as tuples)."""
    names = {f.name for f in fields(cls)}
    out = {}
    for param in parameters().values():
        value = getattr(args, param.dest, None)
        if param.name in names and value is not None:
            out[param.name] = tuple(value) if isinstance(value, list) else value
    return out


def _params(args, physical, model, strict=True):
    """The class of the run ``args`` describe and its keywords; refuses the options such a run would ignore.

    The whole surface's options are refused in a 1D run; with ``strict``, so are those of runs in the other
    units (a dimensionless run still takes ``--material``: it lends its angles).
    """
    cls = params_class(physical, model)
    missing = [p for p in parameters().values() if not p.takes(cls)]
    if not issubclass(cls, SurfaceOptions):
        _refuse(args, _surface_only(), "it belongs to the whole surface: give --model 2d")
    if strict:
        why = (
            "a run in physical units takes --dr-mm and --radius-cm"
            if physical
            else "give --rpm or --protocol for a run in physical units"
        )
        _refuse(args, [p.dest for p in missing if p.name != "material"], why)
    kw = _kwargs(args, cls)
    kw.update(_surface_kwargs(args, kw))
    return cls, kw


def _surface_kwargs(args, kw):
    """The rule's options ``args`` give (refusing another rule's), and the check of ``--box``."""
    rule = kw.get("rule", SurfaceOptions.rule)  # the default rule
    options = rule_named(rule).options
    own = {f.name for f in fields(options)}
    given = {}
    for param in parameters().values():
        value = getattr(args, param.dest, None)
        if param.rule is None or value is None:
            continue
        if param.name not in own:
            why = f"it is an option of another rule than {rule!r}"
            raise ParameterError(f"{param.flag} is not allowed here: {why}", param.name, value, why)
        given[param.name] = value
    if kw.get("box") is not None:
        for name in ("R_max", "radius_cm"):
            if getattr(args, name, None) is not None:
                why = "give one container: --box or the disk's radius"
                flag = "--" + name.replace("_", "-")
                raise ParameterError(f"{flag} is not allowed with --box: {why}", name, getattr(args, name), why)
    return {"rule_options": options(**given)} if given else {}


def _run_params(args, strict=True, model=None):
    """A dimensionless run (1D or 2D); ``--material`` only lends its angles (unless ``--theta-f`` is given)."""
    cls, kw = _params(args, False, model or getattr(args, "model", None) or "1d", strict)
    if "theta_f" not in kw and getattr(args, "material", None) is not None:
        kw = material_angles(args.material) | kw
    return cls(**kw)


def _experiment(args, strict=True, model=None):
    """A bucket in physical units (1D or 2D); the tilt and the rotations belong to the schedule."""
    cls, kw = _params(args, True, model or getattr(args, "model", None) or "1d", strict)
    return cls(**kw)


def build_parser():
    parser = _Parser(prog="sandspin", description="Circular kinks on sand in a tilted spinning bucket.")
    parser.add_argument("--version", action="version", version=f"sandspin {__version__}")
    shtab.add_argument_to(
        parser, ["--print-completion"], help="print the shell's completion script (bash, zsh or tcsh) and exit"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser(
        "critical-radius", help="R_c (Eq. 7), the azimuthal R_c^phi and the kink radius R_k (closed form)"
    )
    p.add_argument("--alpha", type=float, required=True, help="tilt, degrees")
    p.add_argument("--theta-f", type=float, default=_DEFAULTS.theta_f, help="angle of internal friction, degrees")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    for name, text in (
        ("run", "run a model to its steady state (dimensionless, or in cm and rpm with --rpm or --protocol)"),
        ("run2d", "the whole surface: run --model 2d into a folder with Figure 1 and its animation"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("--rpm", type=float, help="rotation rate, rev/min: a run in physical units")
        p.add_argument("--protocol", help="a schedule in a TOML file (docs/protocols.md): a run in physical units")
        if name == "run":
            p.add_argument("--out", help="write the run to this NetCDF file")
        else:
            p.add_argument("--out", help="folder for the run (run2d.nc) and Figure 1 (PNG, PDF, CSV, NetCDF, GIF)")
        p.add_argument(
            "--checkpoint",
            help="save the run's state to this file (.npz) and resume from it if it exists; removed once --out is "
            "written (without --out it keeps the finished state)",
        )
        p.add_argument(
            "--checkpoint-every",
            type=_count("checkpoint_every"),
            default=10,
            help="rotations between checkpoints (default 10)",
        )
        if name == "run":
            _model_option(p)
        add_params(p, RUN_CLASSES)
        _frames_option(p, 0 if name == "run" else 24)
        _common_options(p)

    p = sub.add_parser("figure", help="make one of the paper's figures (1: the whole surface, run2d's defaults)")
    p.add_argument("number", type=int, choices=(1, 2, 3, 5), help="figure number")
    p.add_argument("--out", required=True, help="folder for PNG, PDF, CSV and NetCDF")
    p.add_argument(
        "--surface-dR",
        type=float,
        help="figure 3: add the whole surface's R_k at alpha = 35...85 (11 2D runs on a grid of this spacing)",
    )
    p.add_argument(
        "--pair",
        type=float,
        nargs=2,
        metavar=("THETA_START", "THETA_STOP"),
        help="figure 3: the two-angle series beside the one-angle one (default theta_f + 4 and theta_f)",
    )
    p.add_argument(
        "--model",
        choices=MODELS,
        help="figure 2: 1d, the paper's diameter (default), or 2d, the whole surface (figure2_surface, at 175, 225 "
        "and 275 rpm)",
    )
    add_params(p, (RunParams, ExperimentParams), skip=("alpha", "init"))
    _common_options(p)

    p = sub.add_parser(
        "paths",
        help="the whole surface's tracers: grains carried by its flux, their paths and the swirl about the kink",
    )
    p.add_argument("--out", required=True, help="folder for surface_paths (PNG, PDF, CSV and NetCDF)")
    p.add_argument("--alpha", type=float, default=45.0, help="tilt, degrees (default 45)")
    p.add_argument("--rpm", type=float, default=230.0, help="rate, rev/min (default 230, the paper's photo)")
    p.add_argument(
        "--follow", type=_count("follow"), default=1, help="rotations to follow once the kink is steady (default 1)"
    )
    p.add_argument(
        "--layer-mm",
        type=float,
        help="thickness of the flowing layer that carries the tracers, mm (default ten grains of the material)",
    )
    p.add_argument(
        "--every", type=_count("every"), default=2, help="a tracer at every N-th cell in x and y (default 2)"
    )
    add_params(p, (SurfaceExperimentParams,), skip=("alpha", "init"))
    _common_options(p)

    p = sub.add_parser("hysteresis", help="a protocol of changing omega or alpha, with every kink after each change")
    p.add_argument("--protocol", required=True, help="alpha-jump, omega-up, omega-down, omega-random, or a TOML file")
    p.add_argument("--out", required=True, help="folder for PNG, PDF, CSV and NetCDF")
    p.add_argument("--alpha", type=float, help="tilt, degrees (omega protocols)")
    p.add_argument("--rpm", type=float, help="rate, rev/min (alpha-jump)")
    p.add_argument("--alpha-from", type=float, help="alpha-jump: first tilt, degrees")
    p.add_argument("--alpha-to", type=float, help="alpha-jump: second tilt, degrees")
    p.add_argument("--rpm-from", type=float, help="omega-up/-down: first rate")
    p.add_argument("--rpm-to", type=float, help="omega protocols: final rate")
    p.add_argument("--seed", type=int, help="omega-random: seed of the random rates")
    p.add_argument("--changes", type=int, help="omega-random: how many random rates before the final one")
    _model_option(p)
    add_params(p, (ExperimentParams, SurfaceExperimentParams), skip=("alpha", "init"))
    _frames_option(p, 0)
    _common_options(p)

    p = sub.add_parser(
        "sweep",
        help="a grid of runs on Dask (local cores, or --scheduler) into a resumable Zarr store",
        description=f"A grid of runs: {_VALUES}. With --rpm the runs are in physical units.",
    )
    p.add_argument("--store", required=True, help="the Zarr store (a folder); run again to finish an interrupted sweep")
    p.add_argument("--scheduler", help="address of a Dask scheduler, e.g. tcp://127.0.0.1:8786 (default: local cores)")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--profiles", action="store_true", help="also store every point's final surface (1D)")
    p.add_argument("--retry-failed", action="store_true", help="also run again the points that failed before")
    _model_option(p)
    _common_options(p, json_help="print one JSON object")
    grid = p.add_argument_group("the parameters of the runs", _VALUES)
    for name, flags, text in _sweep_parameters():
        grid.add_argument(*flags, dest=f"grid_{name}", metavar="VALUES", help=text)

    p = sub.add_parser("dem", help="a particle simulation of the bucket on LAMMPS (needs sandspin[dem])")
    dem = p.add_subparsers(dest="dem_command", required=True, parser_class=_Parser)
    q = dem.add_parser("repose", help="the DEM material's angle: lifted cylinder (repose) or tilted bed (failure)")
    q.add_argument("--out", required=True, help="folder for the run and repose.nc or failure.nc")
    q.add_argument("--test", choices=("lifted-cylinder", "tilted-bed"), default="lifted-cylinder", help="which test")
    q.add_argument("--grains", type=int, help="grains (default 2000 in the cylinder, 1500 in the bed)")
    q.add_argument("--radius-cm", type=float, default=2.5, help="cylinder radius, cm (default 2.5)")
    q.add_argument("--np", type=int, default=1, help="MPI ranks (default 1)")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q = dem.add_parser("run", help="the tilted spinning bucket, grain by grain, its kink beside the automaton's")
    q.add_argument("--out", required=True, help="folder for restarts, dumps, snapshots.nc, figures, summary.json")
    q.add_argument("--repose", help="folder of a 'sandspin dem repose' run: its angle is the automaton's theta_f")
    q.add_argument("--theta-f", type=float, help="the DEM material's angle of repose, degrees (instead of --repose)")
    q.add_argument(
        "--also-theta-f",
        type=float,
        action="append",
        default=[],
        help="run the automaton at this angle too (repeatable)",
    )
    q.add_argument(
        "--no-surface-automata",
        action="store_true",
        help="leave out the whole-surface automata (the slow part); a later run without it adds them",
    )
    for name in ("alpha", "rpm", "radius_cm", "grains", "rotations", "snapshots_per_rotation", "seed"):
        kind = int if name in ("grains", "rotations", "snapshots_per_rotation", "seed") else float
        default = getattr(_DEM_DEFAULTS, name)
        q.add_argument("--" + name.replace("_", "-"), type=kind, default=default, help=f"default {default}")
    q.add_argument(
        "--frictionless-side-wall",
        action="store_true",
        help="the bucket's curved wall without sliding or rolling friction (the floor keeps it)",
    )
    q.add_argument("--np", type=int, default=1, help="MPI ranks (default 1)")
    q.add_argument(
        "--checkpoint-every", type=_count("checkpoint_every"), default=1, help="rotations between restarts (default 1)"
    )
    q.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("materials", help="the registered granular materials")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("reproduce", help="every figure and claim this package reproduces, into one folder")
    p.add_argument("--out", required=True, help="folder")
    add_params(p, (RunParams, ExperimentParams), skip=("alpha", "init"))
    _common_options(p)

    p = sub.add_parser("export", help="a saved whole-surface run for other tools: a VTK file for ParaView")
    p.add_argument("run", help="a run's NetCDF file (sandspin run --model 2d --out RUN.nc)")
    p.add_argument("--vtk", required=True, metavar="FILE", help="write the surface, its fluid map and kink here (.vtu)")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("report", help="(re)build index.html and reproduction.md of a reproduce folder, running nothing")
    p.add_argument("folder", help="a folder written by sandspin reproduce")
    p.add_argument("--markdown", help="also write the claim tables' Markdown here (docs/reproduction.md)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    for leaf in _leaf_parsers(parser):
        _verbosity_options(leaf)
    return parser


def _leaf_parsers(parser):
    """The parsers of ``parser``'s commands that take arguments (``dem run``, not ``dem``)."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        return [parser]
    return [leaf for sub in subs for p in dict.fromkeys(sub.choices.values()) for leaf in _leaf_parsers(p)]


def _verbosity_options(p):
    group = p.add_mutually_exclusive_group()
    group.add_argument("-v", "--verbose", action="store_true", help="log what the work does (segments, parts)")
    group.add_argument("-q", "--quiet", action="store_true", help="errors only: no warnings, no progress bars")


class _StandardError(logging.StreamHandler):
    """A handler that writes to the standard error of the moment: ``main`` may run again under another one (a
    test's capture, which is closed once the test ends), and a handler holding the old one would write there."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, _):  # StreamHandler sets it; the property always reads sys.stderr
        pass


def _configure_logging(args):
    """The package's log to standard error: warnings by default, everything with --verbose, errors alone with
    --quiet (which also silences Python's warnings)."""
    level = logging.INFO if args.verbose else logging.ERROR if args.quiet else logging.WARNING
    log = logging.getLogger("sandspin")
    log.setLevel(level)
    if not any(isinstance(h, _StandardError) for h in log.handlers):
        handler = _StandardError()
        handler.setFormatter(logging.Formatter("sandspin: %(message)s"))
        log.addHandler(handler)
    if args.quiet:
        warnings.simplefilter("ignore")


def _critical_radius(args):
    from . import theory

    RunParams(alpha=args.alpha, theta_f=args.theta_f)  # validates both angles
    out = {
        "alpha": args.alpha,
        "theta_f": args.theta_f,
        "R_c": float(theory.critical_radius(args.alpha, args.theta_f)),
        "R_c_phi": float(theory.azimuthal_critical_radius(args.alpha, args.theta_f)),
        "R_k": float(theory.kink_radius(args.alpha, args.theta_f)),
    }
    angles = f"alpha = {args.alpha:g}, theta_f = {args.theta_f:g}"
    text = (
        f"R_c = {out['R_c']:.4f}   R_c_phi = {out['R_c_phi']:.4f}   R_k = {out['R_k']:.4f} (closed form)   ({angles})"
    )
    return out, text


def _schedule(args):
    """The schedule of ``sandspin run``: a TOML protocol, or a preparation at ``--rpm``."""
    from . import protocols

    if args.protocol is not None:
        _refuse(
            args, ("rpm", "alpha", "init", "rotations"), "the protocol file sets the tilt, the rate and the rotations"
        )
        return protocols.read_toml(args.protocol)
    return protocols.preparation(args.alpha, args.rpm, args.init or "tilt", rotations=args.rotations)


def _run_dataset(args, model, out=None):
    """The run ``sandspin run`` and ``run2d`` describe: validated first, then computed (and written to ``out``)."""
    check_output("checkpoint", args.checkpoint)
    if args.rpm is not None or args.protocol is not None:
        params, schedule = _experiment(args, model=model), _schedule(args)
    else:
        params, schedule = _run_params(args, model=model), None
    from .simulate import run  # once the input is known to be good: it brings Numba and xarray

    if out is not None:
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)  # run2d's folder, checked before
    return run(
        params,
        schedule,
        progress=_tty(args),
        checkpoint=args.checkpoint,
        checkpoint_every=args.checkpoint_every,
        frames=args.frames,
        out=out,
    )


def _run(args):
    if args.out is not None and (not args.out.endswith(".nc") or os.path.basename(args.out) == ".nc"):
        raise ParameterError(
            f"out = {args.out!r} is not allowed: give a file name ending in .nc", "out", args.out, "NAME.nc"
        )
    check_output("out", args.out)
    ds = _run_dataset(args, args.model, out=args.out)
    from .simulate import summary

    out = summary(ds)
    if args.out:
        out["out"] = args.out
    return out, _run_text(out)


def _run2d(args):
    """``run --model 2d`` into a folder: the run (run2d.nc), Figure 1 and the animation of the last rotation."""
    from .simulate import summary

    check_output("out", args.out, kind="folder")
    path = None if args.out is None else os.path.join(args.out, "run2d.nc")
    ds = _run_dataset(args, "2d", out=path)
    out = summary(ds)
    if args.out:
        from .figures.fig1 import figure1

        out["paths"] = figure1(ds, args.out) | {"run": path}
    return out, "\n".join([_run_text(out), *out.get("paths", {}).values()])


def _run_text(out):
    """The summary of a run, 1D or 2D, as a few lines of text."""
    from .models.base import model_class

    if out.get("kink_outside_container"):
        head = f"outside the container, R_k = {_fmt(out['R_k'])} at {out['rpm']:g} rpm"
    else:
        head = model_class(out["model"]).describe(out)
    lines = [
        f"{head}, R_c = {out['R_c']:.4f}, R_c_phi = {out['R_c_phi']:.4f}, "
        f"{out['rotations']} rotations, steady: {out['steady']}"
    ]
    for k in out["kinks"]:
        radius = f"r = {k['r_cm']:.3f} cm" if "r_cm" in k else f"R = {k['radius']:.3f}"
        lines.append(f"  kink: {k['kind']:<6} {radius}  (R = {k['R']:.3f}, {k['sides']})")
    return "\n".join(lines)


def _figure(args):
    from .figures import FIGURE2_RPMS, FIGURE2_SURFACE_RPMS
    from .reproduce import make_figure

    check_output("out", args.out, kind="folder")
    if args.number != 3:
        _refuse(args, ("surface_dR", "pair"), "it belongs to figure 3")
    if args.number != 2:
        _refuse(args, ("model",), "it belongs to figure 2 (figure 1 is the whole surface, 3 and 5 the diameter)")
    if args.number == 1:
        result = make_figure(1, args.out, progress=_tty(args), surface=_run_params(args, model="2d"))
    elif args.number == 2:
        rpms = FIGURE2_SURFACE_RPMS if args.model == "2d" else FIGURE2_RPMS
        experiment = _experiment(args)
        result = make_figure(
            2, args.out, experiment=experiment, progress=_tty(args), rotations=args.rotations, rpms=rpms
        )
    else:
        params = _run_params(args)
        surface = None
        if args.surface_dR is not None:
            kw = _kwargs(args, RunParams)  # the 1D series' model options and rotations, on the surface's own grid
            shared = {k: kw[k] for k in kw.keys() & {*(f.name for f in fields(ModelOptions)), "max_rotations"}}
            surface = SurfaceParams(dR=args.surface_dR, theta_f=params.theta_f, **shared)
        pair = None
        if args.pair is not None:
            start, stop = args.pair
            pair = params.replace(theta_start=start, theta_stop=stop).angles  # validates the pair
        result = make_figure(args.number, args.out, params, progress=_tty(args), surface=surface, pair=pair)
    return result, "\n".join(result["paths"].values())


def _paths(args):
    from ._validate import check_number
    from .reproduce import make_surface_paths

    check_output("out", args.out, kind="folder")
    experiment = _experiment(args, model="2d")
    check_number("alpha", args.alpha, 0.0, 90.0, unit="degrees")
    check_number("rpm", args.rpm, 0.0, math.inf, low_open=True, high_open=True, unit="rev/min")
    layer = args.layer_mm
    if layer is not None:
        layer = 1e-3 * check_number("layer_mm", layer, 0.0, math.inf, low_open=True, high_open=True, unit="mm")
    follow = {"alpha": args.alpha, "rpm": args.rpm, "rotations": args.follow, "layer": layer, "every": args.every}
    result = make_surface_paths(args.out, experiment, progress=_tty(args), **follow)
    n = result["numbers"]
    rms, just = n["swirl_rms_rad_s"], n["bands"]["just inside"]
    text = [
        f"kink r_k = {_fmt(n['r_k_cm'])} cm at {n['alpha']:g} deg, {n['rpm']:g} rpm; layer {n['layer_mm']:.2f} mm",
        f"swirl (rms): {_fmt(rms['inside'])} rad/s inside the kink, {_fmt(rms['outside'])} outside",
        f"just inside: {just['grains']} tracers, drift {_fmt(just.get('drift_d_per_rotation'))} cells a rotation",
        *result["paths"].values(),
    ]
    return result, "\n".join(text)


def _hysteresis(args):
    from . import protocols
    from .reproduce import make_hysteresis

    check_output("out", args.out, kind="folder")
    experiment = _experiment(args)
    if args.protocol.endswith(".toml") or os.path.sep in args.protocol:
        _refuse(
            args,
            ("alpha", "rpm", "alpha_from", "alpha_to", "rpm_from", "rpm_to", "seed", "changes", "rotations"),
            "the protocol file sets the tilt, the rate and the rotations",
        )
        schedule = protocols.read_toml(args.protocol)
    else:
        options = _given(args, "alpha", "rpm", "alpha_from", "alpha_to", "rpm_from", "rpm_to", "changes", "rotations")
        if args.seed is not None:
            options["rng"] = args.seed
        schedule = protocols.ready_made(args.protocol, **options)
    result = make_hysteresis(schedule, args.out, experiment, progress=_tty(args))
    lines = [*result["paths"].values()]
    for seg in result["segments"]:
        kinks = ", ".join(f"{k['kind']} {k['r_cm']:.3f} cm ({k['sides']})" for k in seg["kinks"]) or "none"
        lines.append(f"after segment {seg['segment']} ({seg['rpm']:g} rpm, {seg['alpha']:g}°): {kinks}")
    return result, "\n".join(lines)


def _sweep(args):
    from .sweeps import parse_values, sweep

    grid, fixed = {}, {}
    for name, _, _ in _sweep_parameters():
        text = getattr(args, f"grid_{name}")
        if text is not None:
            values = parse_values(name, text)
            (grid if len(values) > 1 else fixed)[name] = values if len(values) > 1 else values[0]
    if not grid:
        raise ValueError("grid is empty: give at least one parameter with two or more values, e.g. --alpha 0:90:1")
    physical = "rpm" in grid or "rpm" in fixed
    report = {}
    ds = sweep(
        args.store,
        grid,
        base=params_class(physical, args.model)(),
        fixed=fixed,
        scheduler=args.scheduler,
        workers=args.workers,
        profiles=args.profiles,
        progress=_tty(args),
        report=report,
        retry_failed=args.retry_failed,
    )
    out = {"store": args.store, "model": args.model, **report, "dims": {k: int(v) for k, v in ds.sizes.items()}}
    repaired = f" ({report['repaired']} of them damaged in the store, run again)" if report.get("repaired") else ""
    text = (
        f"{args.store}: {report['computed']} points computed{repaired}, {report['failed']} failed, "
        f"{report['already_done']} already there, {report['points']} in all"
    )
    return out, text


def _dem(args):
    check_output("out", args.out, kind="folder")
    if args.np < 1:
        raise ParameterError(
            f"np = {args.np} is out of range: allowed integer np >= 1", "np", args.np, "integer np >= 1"
        )
    if args.dem_command == "repose":
        from .dem.repose import measure_failure, measure_repose

        grains = _given(args, "grains")  # the tests' own defaults (2000, 1500) and their check, >= 50
        if args.test == "tilted-bed":
            ds = measure_failure(args.out, ranks=args.np, **grains)
            out = {
                "creep_angle": float(ds.creep_angle),
                "failure_angle": float(ds.failure_angle),
                "flow_angle": float(ds.flow_angle),
                "out": args.out,
            }
            return out, (
                f"the bed creeps from {out['creep_angle']:.1f}°, starts to flow at a tilt of "
                f"{out['failure_angle']:.1f}° and flows fully from {out['flow_angle']:.1f}° ({args.out}/failure.nc)"
            )
        ds = measure_repose(args.out, radius_cm=args.radius_cm, ranks=args.np, progress=_tty(args), **grains)
        out = {"theta_f": float(ds.theta_f), "theta_f_err": float(ds.theta_f_err), "out": args.out}
        return out, f"angle of repose {out['theta_f']:.1f} ± {out['theta_f_err']:.1f}° ({args.out}/repose.nc)"
    from .dem.compare import dem_experiment
    from .dem.params import DEMRun

    if (args.repose is None) == (args.theta_f is None):
        raise ParameterError(
            "give either --repose DIR or --theta-f DEGREES: the automaton needs the DEM material's angle",
            "repose" if args.repose is not None else "theta_f",
            args.repose if args.repose is not None else args.theta_f,
            "one of --repose DIR and --theta-f DEGREES",
        )
    theta_f, theta_err = args.theta_f, 0.0
    if args.repose is not None:
        import xarray as xr

        path = os.path.join(args.repose, "repose.nc")
        if not os.path.exists(path):
            why = "a folder of 'sandspin dem repose --out DIR', holding repose.nc"
            raise ParameterError(f"repose = {args.repose!r} holds no repose.nc: give {why}", "repose", args.repose, why)
        rep = xr.load_dataset(path)
        theta_f, theta_err = float(rep.theta_f), float(rep.theta_f_err)
    kw = {
        k: getattr(args, k)
        for k in ("alpha", "rpm", "radius_cm", "grains", "rotations", "snapshots_per_rotation", "seed")
    }
    run = DEMRun(**kw, frictionless_side_wall=args.frictionless_side_wall)
    out = dem_experiment(
        run,
        args.out,
        theta_f,
        theta_err,
        args.np,
        args.checkpoint_every,
        progress=_tty(args),
        also=args.also_theta_f,
        surface=not args.no_surface_automata,
    )
    text = (
        f"DEM R_k = {_fmt(out['R_k_dem'])} ± {_fmt(out['R_k_dem_err'])}, automaton at theta_f = {theta_f:.1f}: "
        f"{_fmt(out['R_k_automaton'])}, R_c = {out['R_c']:.3f}; free flight {out['free_flight_mean']:.1f} grains, "
        f"a share of {_fmt(out['separated_surface_share'])} of the surface grains separated from it"
    )
    return out, text


def _materials(args):
    from .materials import MATERIALS

    out = {name: m.as_dict() for name, m in MATERIALS.items()}
    lines = [f"{'name':<11} {'theta_f (deg)':<14} {'start/stop':<11} {'density (g/cm3)':<16} {'grain (mm)':<10} source"]
    for m in MATERIALS.values():
        theta = "none: give one" if m.theta_f is None else f"{m.theta_f:g} ± {m.theta_f_error:g}"
        start, stop = m.angles
        angles = "-" if start is None else f"{start:g}/{stop:g}"
        density = "-" if m.density is None else f"{m.density:g}"
        lines.append(f"{m.name:<11} {theta:<14} {angles:<11} {density:<16} {m.grain_mm:<10g} {m.source}")
    return out, "\n".join(lines)


def _reproduce(args):
    from .reproduce import reproduce

    check_output("out", args.out, kind="folder")
    params = _run_params(args, strict=False)
    surface = SurfaceParams(theta_f=params.theta_f, dphi_deg=params.dphi_deg, backward=params.backward)
    result = reproduce(args.out, params, _experiment(args, strict=False), progress=_tty(args), surface=surface)
    lines = [p for fig in result["figures"].values() for p in fig["paths"].values()]
    return result, "\n".join([*lines, result["claims_path"], result["report"]["path"]])


def _report(args):
    from .report import build

    start = time.perf_counter()
    out = build(args.folder, markdown=args.markdown) | {"wall_s": round(time.perf_counter() - start, 3)}
    return out, "\n".join([out["path"], *out["markdown"]])


def _export(args):
    import xarray as xr

    from .export import write_vtu

    check_output("vtk", args.vtk)
    try:
        ds = xr.load_dataset(args.run)
    except (OSError, ValueError) as err:
        raise ParameterError(
            f"run = {args.run!r} cannot be read: {err}", "run", args.run, "a run's NetCDF file"
        ) from None
    mesh = write_vtu(ds, args.vtk)
    out = {
        "path": args.vtk,
        "points": len(mesh.points),
        "cells": {block.type: len(block.data) for block in mesh.cells},
        "point_data": sorted(mesh.point_data),
        "R_k": float(ds.R_k),
    }
    cells = ", ".join(f"{n} {kind}s" for kind, n in out["cells"].items())
    return out, f"{args.vtk}: {out['points']} points, {cells}; point data {', '.join(out['point_data'])}"


def _tty(args):
    return not args.json and not args.quiet and sys.stderr.isatty()


COMMANDS = {
    "critical-radius": _critical_radius,
    "sweep": _sweep,
    "run": _run,
    "figure": _figure,
    "hysteresis": _hysteresis,
    "paths": _paths,
    "materials": _materials,
    "dem": _dem,
    "export": _export,
    "reproduce": _reproduce,
    "report": _report,
    "run2d": _run2d,
}


def main(argv=None):
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit code.

    0: done; 1: failed for a reason the command cannot fix (the model, the disk, memory); 2: bad input;
    130 and 143: interrupted by SIGINT or SIGTERM (nothing finished is lost: run it again to resume);
    141: the reader of standard output went away.
    """
    argv_given = argv is not None
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    want_json = "--json" in argv
    command = next((a for a in argv if a in COMMANDS), None)
    prog = "sandspin" if command is None else f"sandspin {command}"
    try:
        args = build_parser().parse_args(argv)
    except UsageError as err:
        return _report_error(prog, _usage_error(str(err)), want_json)
    except SystemExit as done:  # --help and --version print and end here
        return int(done.code or 0)
    try:
        # As the program (no argv given), signals stay off after the command: one landing while the interpreter
        # shuts down would end a finished command with -15 instead of its own exit code.
        with (
            _signals_as_exceptions(ignore_after=not argv_given),
            _memory_limit(getattr(args, "max_memory", None)),
        ):
            _configure_logging(args)
            out, text = COMMANDS[args.command](args)
            return _print(json.dumps(out) if args.json else text)
    except BaseException as err:
        # First whether a signal is behind it: raised inside a library's callback (Numba's dispatcher, say),
        # the interruption arrives wrapped in that library's SystemError or ValueError.
        stop = _interruption(err)
        if stop is not None:
            print(f"{prog}: interrupted; resume with the same command", file=sys.stderr)
            return 128 + stop.signal
        if isinstance(err, ValueError):
            return _report_error(prog, err, want_json)
        if isinstance(err, RuntimeError | OSError | MemoryError):  # the model or the machine: not the command's fault
            why = f"out of memory ({err})" if isinstance(err, MemoryError) else str(err)
            print(f"{prog}: failed: {why}", file=sys.stderr)
            if want_json:
                _print(json.dumps({"error": why}))
            return 1
        raise


def _interruption(err):
    """The :class:`_Interrupted` that ``err`` is, or was caused by or raised during; ``None`` if none."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, _Interrupted):
            return err
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return None


class _Interrupted(BaseException):
    """SIGINT or SIGTERM arrived: a BaseException, so that every ``except Exception`` lets it through and every
    ``atomic_path`` removes its ``.part`` file on the way out."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signal = int(signum)


@contextlib.contextmanager
def _signals_as_exceptions(ignore_after=False):
    """Raise :class:`_Interrupted` on SIGINT and SIGTERM while a command runs; the old handlers come back after,
    or, with ``ignore_after``, both signals are ignored from then on (the process is about to exit)."""
    import signal

    from ._signals import handle_later, in_finalizer

    if threading.current_thread() is not threading.main_thread():  # only the main thread may set handlers
        yield
        return

    def stop(signum, frame):
        if in_finalizer(frame):  # raised there, it would be dropped, and might leave a lock held: see _signals
            handle_later(signum)
            return
        for sig in old:  # once: a second Ctrl-C must not break the cleanup the first one started
            signal.signal(sig, signal.SIG_IGN)
        raise _Interrupted(signum)

    old = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    except KeyboardInterrupt:  # raised by code that installed Python's own handler again (Dask, say)
        raise _Interrupted(signal.SIGINT) from None
    finally:
        for sig, handler in old.items():
            signal.signal(sig, signal.SIG_IGN if ignore_after else handler)


@contextlib.contextmanager
def _memory_limit(size):
    """Hold every run of the command (a sweep's workers too: they inherit it) to ``--max-memory``."""
    if size is None:
        yield
        return
    from .budget import ENVIRONMENT, parse_size

    old = os.environ.get(ENVIRONMENT)
    os.environ[ENVIRONMENT] = str(parse_size("max_memory", size))
    try:
        yield
    finally:
        if old is None:
            del os.environ[ENVIRONMENT]
        else:
            os.environ[ENVIRONMENT] = old


def _print(text):
    """Print ``text``; a reader that went away (``| head``) ends the command quietly, as a pipe would."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        # Python flushes stdout again at exit: point it at /dev/null so that flush cannot fail too.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return 0


def _usage_error(message):
    """A :class:`~sandspin._validate.ParameterError` from argparse's message, naming the option where it can."""
    from ._validate import ParameterError

    found = re.match(r"argument (-[-\w]+)(?:/[-\w]+)?: (.*)", message)
    unknown = re.match(r"unrecognized arguments: (--?[A-Za-z][-\w]*)", message)
    if unknown:  # abbreviations are not taken: --radius is not --radius-cm
        return ParameterError(message, unknown.group(1).lstrip("-").replace("-", "_"), None, None)
    if not found:
        return ParameterError(message, None, None, None)
    flag, detail = found.groups()
    name = flag.lstrip("-").replace("-", "_")
    value = re.search(r"invalid .*?: '(.*?)'", detail) or re.search(r" = '?(.*?)'? is ", detail)
    choices = re.search(r"\(choose from (.*)\)", detail)
    stated = re.search(r"allowed (.*)", detail)
    if choices:
        allowed = [c.strip().strip("'") for c in choices.group(1).split(",")]
    else:
        allowed = stated.group(1) if stated else detail
    return ParameterError(message, name, value.group(1) if value else None, allowed)


#: "segment 2: rpm = 0 is out of range…": the parameter and value of a message that carries no attributes.
_NAMED = re.compile(r"^(?:[\w ]+: )?(?P<name>-{0,2}[A-Za-z_][\w.\[\]-]*) = (?P<value>'[^']*'|\S+) ")


def _report_error(prog, err, want_json):
    """The one-line message on standard error and, with ``--json``, one JSON object on standard output."""
    print(f"{prog}: error: {err}", file=sys.stderr)
    if want_json:
        data = err.as_dict() if isinstance(err, ParameterError) else {"error": str(err)}
        named = None if len(data) > 1 else _NAMED.match(str(err))  # a plain ValueError still says "name = value"
        if named:
            data |= {"parameter": named["name"].lstrip("-").replace("-", "_"), "value": named["value"]}
        _print(json.dumps(data, default=repr))
    return 2


if __name__ == "__main__":
    sys.exit(main())
