"""The ``sandspin`` command line: parses arguments and calls the API, nothing more.

Bad input ends with a one-line message naming the parameter, exit code 2, no
traceback and no file written.
"""

import argparse
import json
import math
import sys

from . import theory
from ._version import __version__
from .params import BACKWARD_CHOICES, INIT_CHOICES, RunParams
from .theory import BETA_CHOICES

_DEFAULTS = RunParams()


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _rotation_count(text):
    """``--rotations``: an integer >= 1, checked here so the message names the flag."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"rotations = {text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"rotations = {value} is out of range: allowed integer rotations >= 1")
    return value


def _model_options(p):
    p.add_argument("--theta-f", type=float, default=_DEFAULTS.theta_f, help="angle of internal friction, degrees")
    p.add_argument("--dR", type=float, default=_DEFAULTS.dR, help="grid spacing of R = r omega^2/g")
    p.add_argument("--R-max", type=float, default=_DEFAULTS.R_max, help="half width of the container")
    p.add_argument("--dphi-deg", type=float, default=_DEFAULTS.dphi_deg, help="rotation per step, degrees")
    p.add_argument("--beta", choices=BETA_CHOICES, default=_DEFAULTS.beta, help="which beta centres the band")
    p.add_argument("--backward", choices=BACKWARD_CHOICES, default=_DEFAULTS.backward, help="backward propagation")
    p.add_argument(
        "--rotations", type=_rotation_count, default=_DEFAULTS.max_rotations, help="most rotations at the final tilt"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object with the numbers")


def _params(args, **extra):
    return RunParams(
        theta_f=args.theta_f,
        dR=args.dR,
        R_max=args.R_max,
        dphi_deg=args.dphi_deg,
        beta=args.beta,
        backward=args.backward,
        max_rotations=args.rotations,
        min_rotations=min(_DEFAULTS.min_rotations, args.rotations),
        **extra,
    )


def build_parser():
    parser = _Parser(prog="sandspin", description="Circular kinks on sand in a tilted spinning bucket.")
    parser.add_argument("--version", action="version", version=f"sandspin {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("critical-radius", help="R_c (Eq. 7) and the azimuthal R_c^phi")
    p.add_argument("--alpha", type=float, required=True, help="tilt, degrees")
    p.add_argument("--theta-f", type=float, default=_DEFAULTS.theta_f, help="angle of internal friction, degrees")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("run", help="run the automaton to its steady state")
    p.add_argument("--alpha", type=float, default=_DEFAULTS.alpha, help="tilt, degrees")
    p.add_argument("--init", choices=INIT_CHOICES, default=_DEFAULTS.init, help="preparation of Fig. 5")
    p.add_argument("--out", help="write the run to this NetCDF file")
    _model_options(p)

    p = sub.add_parser("figure", help="make one of the paper's figures")
    p.add_argument("number", type=int, choices=(3, 5), help="figure number")
    p.add_argument("--out", required=True, help="folder for PNG, PDF, CSV and NetCDF")
    _model_options(p)

    p = sub.add_parser("reproduce", help="every figure this package makes, into one folder")
    p.add_argument("--out", required=True, help="folder")
    _model_options(p)
    return parser


def _critical_radius(args):
    RunParams(alpha=args.alpha, theta_f=args.theta_f)  # validates both angles
    out = {
        "alpha": args.alpha,
        "theta_f": args.theta_f,
        "R_c": float(theory.critical_radius(args.alpha, args.theta_f)),
        "R_c_phi": float(theory.azimuthal_critical_radius(args.alpha, args.theta_f)),
    }
    angles = f"alpha = {args.alpha:g}, theta_f = {args.theta_f:g}"
    text = f"R_c = {out['R_c']:.4f}   R_c_phi = {out['R_c_phi']:.4f}   ({angles})"
    return out, text


def _run(args):
    from .simulate import run, save, summary

    params = _params(args, alpha=args.alpha, init=args.init)
    if args.out and not args.out.endswith(".nc"):
        raise ValueError(f"out = {args.out!r} is not allowed: the file name must end in .nc")
    ds = run(params, progress=_tty(args))
    if args.out:
        save(ds, args.out)
    out = summary(ds)
    if args.out:
        out["out"] = args.out
    text = (
        f"R_k = {_fmt(out['R_k'])} (left {_fmt(out['R_k_left'])}, right {_fmt(out['R_k_right'])}), "
        f"R_c = {out['R_c']:.4f}, {out['rotations']} rotations, steady: {out['steady']}"
    )
    return out, text


def _figure(args):
    from .reproduce import make_figure

    params = _params(args)
    result = make_figure(args.number, args.out, params, progress=_tty(args))
    return result, "\n".join(result["paths"].values())


def _reproduce(args):
    from .reproduce import reproduce

    result = reproduce(args.out, _params(args), progress=_tty(args))
    lines = [p for fig in result["figures"].values() for p in fig["paths"].values()]
    return result, "\n".join(lines)


def _tty(args):
    return not args.json and sys.stderr.isatty()


def _fmt(x):
    return "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3f}"


COMMANDS = {"critical-radius": _critical_radius, "run": _run, "figure": _figure, "reproduce": _reproduce}


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        out, text = COMMANDS[args.command](args)
    except ValueError as err:
        print(f"sandspin {args.command}: error: {err}", file=sys.stderr)
        return 2
    print(json.dumps(out) if args.json else text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
