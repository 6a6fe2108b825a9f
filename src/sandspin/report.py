"""A reproduction's results as one page: ``index.html``, with every figure, the claim table and provenance.

:func:`build` reads what ``sandspin reproduce`` left in a folder (``summary.json``, ``claims.json`` and the
figure files) and writes ``index.html`` beside them from the package's Jinja2 template: plain HTML and CSS
that work opened from disk with no network. The claim table comes from :mod:`sandspin.verdicts`, which
also writes the folder's ``reproduction.md`` (and docs/reproduction.md, with ``markdown=``), so the page and
the documentation cannot disagree. Nothing is run again.

Reproduction folders are shared, so everything read from them is data, never markup: the page is
autoescaped and the Markdown escapes every value it prints. A damaged folder (a file that is not JSON, a
key the page needs that is missing or holds the wrong kind of value, a figure's lost PNG) is refused with
one :class:`DamagedFolder` error that names the file and the key, before anything is written.

Examples
--------
>>> "cores" in machine()
True
>>> sorted(CAPTIONS)[:2]
['figure1', 'figure2']
"""

import contextlib
import datetime
import json
import os
import platform
import re
import subprocess
from collections.abc import Mapping, Sequence
from importlib import resources
from numbers import Number
from pathlib import Path

import jinja2

from . import verdicts
from ._io import atomic_path, check_output
from ._validate import ParameterError
from ._version import __version__

#: What each figure shows, with the numbers that matter (filled from the figure's own numbers).
CAPTIONS = {
    "figure1": "Figure 1: the whole surface (2D model) seen from above and from the side at α = {alpha:g}°. "
    "The fluid-like region is the disc about the axis; its fitted circle has R_k = {R_k:.3f} "
    "(residual {residual:.1f} %), beside R_c = {R_c:.3f} and R_c^φ = {R_c_phi:.3f}, in units of g/ω².",
    "figure2": "Figure 2: the kink radius against ω in the paper's beaker, log–log. r_k ∝ ω^(−2+x) with {fits}.",
    "figure2_surface": "Figure 2 on the whole surface, in the same beaker on its own grid: r_k ∝ ω^(−2+x) with {fits}.",
    "figure3": "Figure 3: the kink radius R_k (automaton) and the critical radius R_c (Eq. 7) against the tilt α. "
    "R_k = {R_k45:.3f} and R_c = {R_c45:.3f} at 45°; the largest R_k is {top:.3f} at {top_alpha:g}°.",
    "figure5": "Figure 5: half a rotation of the steady profile at α = 45° for both preparations: (a) tilt then "
    "spin, R_k = {R_k_a:.3f}; (b) spin upright then tilt, R_k = {R_k_b:.3f}. R_c = {R_c:.3f}.",
    "surface_paths": "The whole surface's tracers over {rotations} rotation(s) in the beaker at α = {alpha:g}°, "
    "{rpm:g} rpm, carried by the sand each step moves over a flowing layer {layer_mm:.1f} mm thick (an assumption: "
    "the distances scale as 1/layer); the kink at {r_k_cm:.3f} cm. The swirl's rms rate is {rms_in:.3g} rad/s inside "
    "the kink and {rms_out:.2g} rad/s outside it.",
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


#: What ``folder`` must be, in every refusal of one.
_REPRODUCTION = "a folder written by sandspin reproduce (this version)"

#: A figure's name is the stem of its files and an anchor of the page: a plain file name, no path, no scheme.
_FILE_STEM = re.compile(r"\w[\w.-]*")


class DamagedFolder(ParameterError):
    """A reproduction folder the page cannot be made from: the ``ParameterError`` of ``folder``.

    Attributes
    ----------
    where : tuple
        What is at fault: the file's name (``"summary.json"``, ``"figure3.png"``), then the keys and list
        indices that lead from the top of that JSON file to the value, e.g.
        ``("summary.json", "figures", "figure3", "numbers", "R_k", 2)``.
    """

    def __init__(self, message, parameter, value, allowed, where=()):
        super().__init__(message, parameter, value, allowed)
        self.where = tuple(where)

    def __reduce__(self):
        return (type(self), (str(self), self.parameter, self.value, self.allowed, self.where))


class _Damaged(Exception):
    """Raised while the page is made: ``where`` (as :attr:`DamagedFolder.where`) and what is wrong there.

    Not a ``LookupError`` or ``TypeError``, so that neither Jinja (which turns those into undefined values)
    nor any code in between can swallow it on its way to :func:`build`.
    """

    def __init__(self, where, problem):
        super().__init__(f"{_place(where)} {problem}" if where else problem)
        self.where = tuple(where or ())


def _place(where):
    """``("summary.json", "figures", "figure3", "R_k", 2)`` as ``summary.json: figures.figure3.R_k[2]``."""
    file, *keys = where
    text = ""
    for key in keys:
        if isinstance(key, int):
            text += f"[{key}]"
        elif re.fullmatch(r"[\w-]+", key):
            text += f".{key}" if text else key
        else:  # a key with dots, spaces or markup: quoted, so that the message stays one readable line
            text += f"[{key!r}]"
    return f"{file}: {text}" if text else file


def _shown(value, limit=40):
    """A value read from the folder as a message shows it: its ``repr`` (one line, control characters
    escaped), cut to ``limit`` characters."""
    if isinstance(value, _Table | _List):
        return "{…}" if isinstance(value, _Table) else "[…]"
    text = repr(str(value) if isinstance(value, str) else value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _refuse_loading(folder, problem, where):
    return DamagedFolder(
        f"folder = {str(folder)!r} is not allowed: {problem}", "folder", str(folder), _REPRODUCTION, where
    )


def load(folder):
    """The :class:`~sandspin.verdicts.Numbers` of a reproduction in ``folder``.

    Raises
    ------
    ParameterError
        If ``summary.json`` or ``claims.json`` is missing (the folder is no reproduction), cannot be read,
        is not JSON or not a JSON object, or an older sandspin wrote them (no provenance, or fewer claims).
        All but the first are a :class:`DamagedFolder` that names the file.
    """
    folder = Path(folder)
    for name in ("summary.json", "claims.json"):
        if not (folder / name).is_file():
            raise ParameterError(
                f"folder = {str(folder)!r} is not allowed: it has no {name} (run sandspin reproduce)",
                "folder",
                str(folder),
                _REPRODUCTION,
            )
    summary, claims = (_read_json(folder, name) for name in ("summary.json", "claims.json"))
    for name, data, key in (("summary.json", summary, "provenance"), ("claims.json", claims, "surface_shapes")):
        if key not in data:
            problem = f"an older sandspin made it ({name} has no {key}; run sandspin reproduce)"
            raise _refuse_loading(folder, problem, (name, key))
    return verdicts.Numbers(summary, claims)


def _read_json(folder, name):
    """The JSON object in ``folder/name``, or the :class:`DamagedFolder` error that says why there is none."""
    try:
        data = json.loads((folder / name).read_bytes())
    except json.JSONDecodeError as err:  # a truncated or hand-edited file
        problem = f"is not valid JSON (line {err.lineno}, column {err.colno}: {err.msg})"
        raise _refuse_loading(folder, f"{name} {problem}", (name,)) from None
    except UnicodeDecodeError as err:
        raise _refuse_loading(folder, f"{name} is not UTF-8 text ({err.reason})", (name,)) from None
    except RecursionError:
        raise _refuse_loading(folder, f"{name} is nested too deeply to be a reproduction's", (name,)) from None
    except OSError as err:
        raise _refuse_loading(folder, f"{name} cannot be read ({err.strerror})", (name,)) from None
    if not isinstance(data, dict):
        kind = {list: "an array", str: "a string", bool: "a boolean", type(None): "null"}.get(type(data), "a number")
        raise _refuse_loading(folder, f"{name} holds {kind}, not a JSON object", (name,))
    return data


# What the page is made from is read through these wrappers, so that a missing key, or a string, table or
# list where a number belongs, stops the build with the key's full path instead of a KeyError or TypeError
# deep in a caption or a claim's judge. Numbers, booleans and None are returned as they are.


def _track(value, where, log):
    """``value`` read at ``where``: tables, lists and strings wrapped; strings and None written to ``log``."""
    if isinstance(value, dict):
        return _Table(value, where, log)
    if isinstance(value, list):
        return _List(value, where, log)
    if isinstance(value, str):
        log.append((where, value))
        return _Text(value, where)
    if value is None:
        log.append((where, value))
    return value


class _NotANumber:
    """Arithmetic, numeric formats and comparisons with numbers: each refuses, naming the value's place.

    ``100 * "0.5"`` would repeat the string and ``"0.5" > 0`` names no key; both raise :class:`_Damaged`.
    """

    def _refuse(self, *_):
        raise _Damaged(self._where, f"= {_shown(self)} is not a number")

    __float__ = __int__ = __abs__ = __neg__ = __pos__ = __round__ = _refuse
    __sub__ = __rsub__ = __truediv__ = __rtruediv__ = __floordiv__ = __rfloordiv__ = __pow__ = __rpow__ = _refuse

    def __mul__(self, other):
        return self._refuse() if isinstance(other, Number) else NotImplemented

    __rmul__ = __radd__ = __mul__

    def __add__(self, other):
        if isinstance(other, Number):
            self._refuse()
        return getattr(super(), "__add__", lambda _: NotImplemented)(other)

    def _compare(name):
        def compare(self, other):
            if isinstance(other, Number):
                self._refuse()
            return getattr(super(), name, lambda _: NotImplemented)(other)

        return compare

    __lt__, __le__, __gt__, __ge__ = _compare("__lt__"), _compare("__le__"), _compare("__gt__"), _compare("__ge__")
    del _compare

    def __format__(self, spec):
        if spec:
            self._refuse()
        return str(self)

    def __getattr__(self, name):  # only for names a table has and this value lacks
        if name in ("items", "keys", "values", "get"):
            raise _Damaged(self._where, f"= {_shown(self)} is not a table")
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


class _Text(_NotANumber, str):
    """A string read from the folder, knowing where it was read."""

    def __new__(cls, value, where):
        text = super().__new__(cls, value)
        text._where = where
        return text

    def __format__(self, spec):
        try:
            return str.__format__(self, spec)
        except ValueError:  # a number's format code, such as ".3f"
            self._refuse()

    def __getitem__(self, key):
        if isinstance(key, str):
            raise _Damaged(self._where, f"= {_shown(self)} is not a table")
        return super().__getitem__(key)


class _Container(_NotANumber):
    """A JSON object or array read from the folder, at ``where``, its reads noted in ``log``."""

    def __init__(self, data, where, log):
        self._data, self._where, self._log = data, where, log

    def __len__(self):
        return len(self._data)

    def __repr__(self):
        return repr(self._data)

    __str__ = __repr__


class _Table(_Container, Mapping):
    """A JSON object read from the folder: a missing key raises :class:`_Damaged` with its path."""

    def __getitem__(self, key):
        if key not in self._data:
            raise _Damaged(self._where + (key,), "is missing")
        return _track(self._data[key], self._where + (key,), self._log)

    def __contains__(self, key):
        return key in self._data

    def get(self, key, default=None):
        return self[key] if key in self._data else default

    def __iter__(self):
        return iter(self._data)


class _List(_Container, Sequence):
    """A JSON array read from the folder: an index past its end raises :class:`_Damaged` with its path."""

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self._data)))]
        if not isinstance(index, int):
            raise _Damaged(self._where, f"= {_shown(self)} is not a table")
        if not -len(self._data) <= index < len(self._data):
            raise _Damaged(self._where + (index,), f"is missing (the list has {len(self._data)} entries)")
        index %= len(self._data)
        return _track(self._data[index], self._where + (index,), self._log)

    def __iter__(self):
        return (self[i] for i in range(len(self._data)))


def _table(parent, key):
    """``parent[key]``, which must be a JSON object."""
    value = parent[key]
    if not isinstance(value, _Table):
        raise _Damaged(parent._where + (key,), f"= {_shown(value)} is not a table")
    return value


#: What a part of the page can raise when the data it reads is of the wrong kind.
_FAULTS = (LookupError, TypeError, ValueError, ArithmeticError, AttributeError, jinja2.UndefinedError)


@contextlib.contextmanager
def _part(log, what, where=()):
    """Make ``what`` (a claim, a caption, a template); turn a failure from the data into :class:`_Damaged`.

    The wrappers name most faults themselves. What they cannot see (None where a number belongs, a string
    that NumPy rejects, a value Jinja cannot look into) is blamed on the last string or None this part read,
    which is the value the failing expression had just been given; a fault with no such value names
    ``where`` and the error.
    """
    start = len(log)
    try:
        yield
    except _Damaged:
        raise
    except _FAULTS as err:
        reads = log[start:]
        if not isinstance(err, TypeError | AttributeError | jinja2.UndefinedError):
            reads = [r for r in reads if isinstance(r[1], str)] if isinstance(err, ValueError) else []
        why = "({}: {})".format(type(err).__name__, " ".join(str(err).split()))
        if reads:
            place, value = reads[-1]
            raise _Damaged(place, f"= {_shown(value)} is of the wrong kind for {what} {why}") from err
        raise _Damaged(where, f"{what} cannot be made from it {why}" if where else f"{what} failed {why}") from err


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
    if name in ("figure2", "figure2_surface"):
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
    if name == "surface_paths":
        rms = numbers["swirl_rms_rad_s"]
        values = {k: numbers[k] for k in ("rotations", "alpha", "rpm", "layer_mm", "r_k_cm")}
        values |= {"rms_in": rms["inside"], "rms_out": rms["outside"]}
        # None: no kink, or no ring on that side of it (JSON has no nan)
        return CAPTIONS[name].format(**{k: float("nan") if v is None else v for k, v in values.items()})
    segments = figure["segments"]
    schedule = " → ".join(f"{s['alpha']:g}°, {s['rpm']:g} rpm" for s in segments)
    borders = [k for k in segments[-1]["kinks"] if k["kind"] == "border"]
    last = f"{borders[0]['r_cm']:.3f} cm" if borders else "none"
    return CAPTIONS["hysteresis"].format(name=name, schedule=schedule, last_rpm=segments[-1]["rpm"], last_border=last)


def _figures(folder, summary, log):
    """Every figure of ``summary`` (tracked) as the page shows it; a figure whose PNG is lost is refused."""
    out = []
    figures, wall_s = _table(summary, "figures"), _table(_table(summary, "provenance"), "wall_s")
    for name in figures:
        if not _FILE_STEM.fullmatch(name):
            raise _Damaged(("summary.json", "figures", name), "is not a figure's name (a plain file name)")
        figure = _table(figures, name)
        command = figure["command"]
        if not (Path(folder) / f"{name}.png").is_file():
            problem = f"is missing: summary.json has the figure, so the page needs it (rebuild: {_shown(command, 80)})"
            raise _Damaged((f"{name}.png",), problem)
        with _part(log, f"the caption of {name}", ("summary.json", "figures", name)):
            caption = _caption(name, figure)
        files = {
            ext: f"{name}.{ext}" for ext in ("png", "pdf", "csv", "nc") if (Path(folder) / f"{name}.{ext}").is_file()
        }
        extra = sorted(p.name for p in Path(folder).glob(f"{name}_*") if p.suffix in (".png", ".gif"))
        out.append(
            {
                "name": name,
                "files": files,
                "extra": extra,
                "caption": caption,
                "command": command,
                "wall_s": wall_s.get(name),
            }
        )
    return out


def _claim_rows(numbers, log):
    """:func:`verdicts.rows` of ``numbers`` (tracked); a failure is judged again claim by claim, to name it."""
    try:
        return verdicts.rows(numbers)
    except _FAULTS:
        for claim in verdicts.CLAIMS:
            with _part(log, f"claim {claim.number}"):
                verdicts.row(claim, numbers)
        raise


def _markdown_text(value):
    """A value as the Markdown shows it: it can neither add HTML nor break its table row or code span.

    MyST and GitHub pass raw HTML in Markdown through, so ``<``, ``>`` and ``&`` become entities (shown as
    the characters in text and table cells; a code span shows the entity itself, which only a value with
    markup in it gets). A backtick, which would close a code span early, becomes an entity too; ``|``,
    which would end a table cell, is escaped; a line break, which would end the row, becomes a space.
    This is the template's ``finalize``: every ``{{ … }}`` goes through it, so no value can be forgotten
    (hence no ``md`` filter, which applied twice would escape ``&`` twice).

    Examples
    --------
    >>> _markdown_text("<img src=x onerror=alert(1)> | `R&D`")
    '&lt;img src=x onerror=alert(1)&gt; \\\\| &#96;R&amp;D&#96;'
    """
    text = str(value).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace("`", "&#96;")
    return " ".join(text.replace("|", "\\|").splitlines())


def _environment(markdown=False):
    """The Jinja2 environment of the page (autoescaped HTML) or of the Markdown (:func:`_markdown_text`)."""
    return jinja2.Environment(
        loader=jinja2.FunctionLoader(lambda name: resources.files("sandspin").joinpath("templates", name).read_text()),
        # Always on for the page: select_autoescape(["html"]) never matched "report.html.j2".
        autoescape=not markdown,
        finalize=_markdown_text if markdown else None,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )


def render_markdown(table, provenance):
    """docs/reproduction.md's text: the introduction and the claim tables of ``table`` (:func:`verdicts.rows`)."""
    return (
        _environment(markdown=True)
        .get_template("reproduction.md.j2")
        .render(
            rows=[r for r in table if not r.by_construction],
            construction=[r for r in table if r.by_construction],
            counts=verdicts.counts(table),
            provenance=provenance,
        )
    )


def _render(folder, numbers):
    """The texts of ``index.html`` and ``reproduction.md``, and the claim table; raises :class:`_Damaged`."""
    log = []
    summary = _track(numbers.summary, ("summary.json",), log)
    tracked = verdicts.Numbers(summary, _track(numbers.claims, ("claims.json",), log))
    provenance = _table(summary, "provenance")
    table = _claim_rows(tracked, log)
    figures = _figures(folder, summary, log)
    for row in table:  # a claim's link to its figure must not point at nothing
        if row.figure and row.figure not in summary["figures"]:
            raise _Damaged(("summary.json", "figures", row.figure), f"is missing (claim {row.number} is shown in it)")
    parameters = _table(provenance, "parameters")
    with _part(log, "the page"):
        page = (
            _environment()
            .get_template("report.html.j2")
            .render(
                version=__version__,
                provenance=provenance,
                figures=figures,
                rows=[r for r in table if not r.by_construction],
                construction=[r for r in table if r.by_construction],
                counts=verdicts.counts(table),
                parameters_json=json.dumps(parameters._data, indent=1),
            )
        )
    with _part(log, "reproduction.md"):
        text = render_markdown(table, provenance)
    return page, text, table


def _is_file(a, b):
    """Whether paths ``a`` and ``b`` are the same file (or would be, once written)."""
    if os.path.exists(a) and os.path.exists(b):
        return os.path.samefile(a, b)
    return os.path.abspath(a) == os.path.abspath(b)


def build(folder, markdown=None):
    """Write ``index.html`` and ``reproduction.md`` of the reproduction in ``folder``; returns their paths.

    ``markdown``, a path, gets the same Markdown as ``reproduction.md`` (docs/reproduction.md is written
    this way). Every file to write is checked, and both texts are made, before any is written; then all
    are written whole, or none of them is.

    Raises
    ------
    ParameterError
        Naming ``folder`` (a :class:`DamagedFolder`, whose ``where`` tells the file and key) when it is no
        reproduction, a JSON file is not valid JSON, a key the page needs is missing or holds the wrong kind
        of value, a claim's figure is missing, or a figure's PNG is lost: the page exists to show every
        figure with its numbers, so a damaged folder is refused, not shown with holes (``sandspin
        reproduce``, or the figure's own command, makes it again). Naming ``folder`` or ``markdown`` when a
        file to write is a folder, its folder is missing or takes no new files, or ``markdown`` would
        overwrite the reproduction's own ``index.html``, ``summary.json`` or ``claims.json``.
    """
    numbers = load(folder)
    path = os.path.join(folder, "index.html")
    targets = [os.path.join(folder, "reproduction.md")] + ([str(markdown)] if markdown else [])
    check_output("folder", path, value=folder, what="its index.html")
    check_output("folder", targets[0], value=folder, what="its reproduction.md")
    if markdown:
        check_output("markdown", markdown)
        for own in ("index.html", "summary.json", "claims.json"):
            if _is_file(markdown, os.path.join(folder, own)):
                raise ParameterError(
                    f"markdown = {str(markdown)!r} is not allowed: it is the reproduction's {own}",
                    "markdown",
                    str(markdown),
                    "a file other than the reproduction's index.html, summary.json and claims.json",
                )
    try:
        page, text, table = _render(folder, numbers)
    except _Damaged as err:
        raise _refuse_loading(folder, str(err), err.where) from None
    with contextlib.ExitStack() as written:  # each file replaced only once every one is written
        for target, content, parameter in [(path, page, "folder"), (targets[0], text, "folder")] + [
            (target, text, "markdown") for target in targets[1:]
        ]:
            tmp = written.enter_context(atomic_path(target))
            try:
                Path(tmp).write_text(content, encoding="utf-8")
            except OSError as err:
                value = folder if parameter == "folder" else markdown
                raise ParameterError(
                    f"{parameter} = {str(value)!r} is not allowed: {target} could not be written ({err.strerror})",
                    parameter,
                    str(value),
                    "a file in a folder that exists and can be written to",
                ) from None
    return {"path": path, "size_bytes": os.path.getsize(path), "claims": len(table), "markdown": targets}
