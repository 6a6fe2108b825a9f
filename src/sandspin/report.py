"""A reproduction's results as one page: ``index.html``, with every figure, the claim table and provenance.

:func:`build` reads what ``sandspin reproduce`` left in a folder (``summary.json``, ``claims.json`` and the
figure files) and writes ``index.html`` beside them from the package's Jinja2 template: plain HTML and CSS
that work opened from disk with no network. The claim table comes from :mod:`sandspin.verdicts`, which
also writes the folder's ``reproduction.md`` (and docs/reproduction.md, with ``markdown=``), so the page and
the documentation cannot disagree. Nothing is run again.

Examples
--------
>>> "cores" in machine()
True
>>> sorted(CAPTIONS)[:2]
['figure1', 'figure2']
"""

import datetime
import json
import os
import platform
import subprocess
from importlib import resources
from pathlib import Path

import jinja2

from . import verdicts
from ._io import atomic_path
from ._validate import ParameterError
from ._version import __version__

#: What each figure shows, with the numbers that matter (filled from the figure's own numbers).
CAPTIONS = {
    "figure1": "Figure 1: the whole surface (2D model) seen from above and from the side at α = {alpha:g}°. "
    "The fluid-like region is the disc about the axis; its fitted circle has R_k = {R_k:.3f} "
    "(residual {residual:.1f} %), beside R_c = {R_c:.3f} and R_c^φ = {R_c_phi:.3f}, in units of g/ω².",
    "figure2": "Figure 2: the kink radius against ω in the paper's beaker, log–log. r_k ∝ ω^(−2+x) with {fits}.",
    "figure3": "Figure 3: the kink radius R_k (automaton) and the critical radius R_c (Eq. 7) against the tilt α. "
    "R_k = {R_k45:.3f} and R_c = {R_c45:.3f} at 45°; the largest R_k is {top:.3f} at {top_alpha:g}°.",
    "figure5": "Figure 5: half a rotation of the steady profile at α = 45° for both preparations: (a) tilt then "
    "spin, R_k = {R_k_a:.3f}; (b) spin upright then tilt, R_k = {R_k_b:.3f}. R_c = {R_c:.3f}.",
    "hysteresis": "{name}: the kinks (circles: border, crosses: frozen breaks) through the schedule {schedule}; "
    "the last segment ends at {last_rpm:g} rpm with its border at {last_border}.",
}


def _git_commit():
    """The commit of the checkout this package runs from, or ``None`` when it is not one."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--", "."], capture_output=True, text=True)
    return out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def machine():
    """The machine in words: processor model, cores and Python (also what the benchmark scripts print)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def provenance(parameters, **settings):
    """Where and with what a reproduction ran: version, commit, every parameter, the machine, the date.

    ``parameters`` maps names to parameter objects (their ``as_attrs``); ``settings`` adds plain values.
    ``wall_s`` is left empty for the caller to fill, part by part.
    """
    return {
        "sandspin_version": __version__,
        "git_commit": _git_commit(),
        "machine": machine(),
        "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "parameters": {name: p.as_attrs() for name, p in parameters.items()} | settings,
        "wall_s": {},
    }


def load(folder):
    """The :class:`~sandspin.verdicts.Numbers` of a reproduction in ``folder``.

    Raises
    ------
    ParameterError
        If ``summary.json`` or ``claims.json`` is missing (the folder is no reproduction), or an older
        sandspin wrote them (no provenance, or fewer claims).
    """
    folder = Path(folder)
    allowed = "a folder written by sandspin reproduce (this version)"
    for name in ("summary.json", "claims.json"):
        if not (folder / name).is_file():
            raise ParameterError(
                f"folder = {str(folder)!r} is not allowed: it has no {name} (run sandspin reproduce)",
                "folder",
                str(folder),
                allowed,
            )
    summary = json.loads((folder / "summary.json").read_text())
    claims = json.loads((folder / "claims.json").read_text())
    if "provenance" not in summary or "surface_shapes" not in claims:
        raise ParameterError(
            f"folder = {str(folder)!r} is not allowed: an older sandspin made it (run sandspin reproduce)",
            "folder",
            str(folder),
            allowed,
        )
    return verdicts.Numbers(summary, claims)


def _caption(name, figure):
    numbers = figure["numbers"] if "numbers" in figure else figure
    if name == "figure1":
        return CAPTIONS[name].format(
            alpha=numbers["alpha"],
            R_k=numbers["R_k"],
            residual=100 * numbers["kink_residual"],
            R_c=numbers["R_c"],
            R_c_phi=numbers["R_c_phi"],
        )
    if name == "figure2":
        fits = ", ".join(
            f"x = {v['x']:+.3f} ± {v['x_err']:.3f} at {a}° (R_k = {v['R_k_mean']:.3f})" for a, v in numbers.items()
        )
        return CAPTIONS[name].format(fits=fits)
    if name == "figure3":
        table = dict(zip(numbers["alpha"], zip(numbers["R_k"], numbers["R_c"], strict=True), strict=True))
        top_alpha = max(table, key=lambda a: table[a][0] or 0.0)
        at45 = table.get(45.0, (float("nan"), float("nan")))
        return CAPTIONS[name].format(R_k45=at45[0], R_c45=at45[1], top=table[top_alpha][0], top_alpha=top_alpha)
    if name == "figure5":
        return CAPTIONS[name].format(
            R_k_a=numbers["R_k"]["tilt"], R_k_b=numbers["R_k"]["spin-then-tilt"], R_c=numbers["R_c"]
        )
    segments = figure["segments"]
    schedule = " → ".join(f"{s['alpha']:g}°, {s['rpm']:g} rpm" for s in segments)
    borders = [k for k in segments[-1]["kinks"] if k["kind"] == "border"]
    last = f"{borders[0]['r_cm']:.3f} cm" if borders else "none"
    return CAPTIONS["hysteresis"].format(name=name, schedule=schedule, last_rpm=segments[-1]["rpm"], last_border=last)


def _figures(folder, numbers):
    out = []
    for name, figure in numbers.summary["figures"].items():
        files = {
            ext: f"{name}.{ext}" for ext in ("png", "pdf", "csv", "nc") if (Path(folder) / f"{name}.{ext}").is_file()
        }
        extra = sorted(p.name for p in Path(folder).glob(f"{name}_*") if p.suffix in (".png", ".gif"))
        out.append(
            {
                "name": name,
                "files": files,
                "extra": extra,
                "caption": _caption(name, figure),
                "command": figure["command"],
                "wall_s": numbers.summary["provenance"]["wall_s"].get(name),
            }
        )
    return out


def _environment():
    env = jinja2.Environment(
        loader=jinja2.FunctionLoader(lambda name: resources.files("sandspin").joinpath("templates", name).read_text()),
        autoescape=jinja2.select_autoescape(["html"]),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    env.filters["md"] = lambda text: str(text).replace("|", "\\|")
    return env


def render_markdown(table, provenance):
    """docs/reproduction.md's text: the introduction and the claim tables of ``table`` (:func:`verdicts.rows`)."""
    return (
        _environment()
        .get_template("reproduction.md.j2")
        .render(
            diameter=[r for r in table if not r.whole_surface],
            surface=[r for r in table if r.whole_surface],
            provenance=provenance,
        )
    )


def build(folder, markdown=None):
    """Write ``index.html`` and ``reproduction.md`` of the reproduction in ``folder``; returns their paths.

    ``markdown``, a path, gets the same Markdown as ``reproduction.md`` (docs/reproduction.md is written
    this way). Both files are written whole or not at all.
    """
    numbers = load(folder)
    provenance = numbers.summary["provenance"]
    table = verdicts.rows(numbers)
    page = (
        _environment()
        .get_template("report.html.j2")
        .render(
            version=__version__,
            provenance=provenance,
            figures=_figures(folder, numbers),
            rows=table,
            counts={v: sum(r.verdict == v for r in table) for v in verdicts.VERDICTS},
            parameters_json=json.dumps(provenance["parameters"], indent=1),
        )
    )
    path = os.path.join(folder, "index.html")
    with atomic_path(path) as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    text = render_markdown(table, provenance)
    targets = [os.path.join(folder, "reproduction.md")] + ([str(markdown)] if markdown else [])
    for target in targets:
        with atomic_path(target) as tmp:
            Path(tmp).write_text(text, encoding="utf-8")
    return {"path": path, "size_bytes": os.path.getsize(path), "claims": len(table), "markdown": targets}
