"""Faults of ``sandspin report`` (issue 27): nothing injected, nothing lost, one line for a damaged folder.

A reproduction folder is shared, so whatever its JSON holds must reach the page and the Markdown as text,
never as markup: every value and every key is replaced with a script and an image with ``onerror`` (the
JSON is walked, so a field added later is covered too). A damaged folder (a key missing, a string where a
number belongs, a lost PNG, a file that is no JSON) and an output that cannot be written are refused on the
command line with one line and exit code 2, before ``index.html`` is touched.

The tests change copies of the small reproduction of tests/test_report.py, made once for the session.
"""

import json
import os
import shutil
import subprocess
import time
from html.parser import HTMLParser

import pytest
from markupsafe import escape

from sandspin.cli import main
from sandspin.report import DamagedFolder, build
from test_report import chromium, small_reproduction

pytestmark = pytest.mark.slow

#: What a hostile value holds; ``{n}`` makes each one findable.
HOSTILE = "<script>alert({n})</script><img src=x onerror=alert({n})>"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return small_reproduction(tmp_path_factory)


def _places(data, path=()):
    """The path (keys and list indices) of every value in ``data`` that is neither an object nor an array."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _places(value, path + (key,))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            yield from _places(value, path + (index,))
    else:
        yield path


def _at(data, path):
    for key in path:
        data = data[key]
    return data


def _documents(folder):
    return {name: json.loads((folder / name).read_text()) for name in ("summary.json", "claims.json")}


def _save(folder, documents):
    for name, data in documents.items():
        (folder / name).write_text(json.dumps(data))


class _Tags(HTMLParser):
    """How many of each element a page has, and every attribute whose name starts with ``on``."""

    def __init__(self, text):
        super().__init__()
        self.counts, self.handlers = {}, []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.counts[tag] = self.counts.get(tag, 0) + 1
        self.handlers += [(tag, name) for name, _ in attrs if name.startswith("on")]


@pytest.fixture(scope="module")
def hostile(folder, tmp_path_factory):
    """A copy of the reproduction with a hostile string in every value of its JSON, and the page built from it.

    Where the page needs a number, the build refuses the string, naming it; that value gets its number back
    and the build is tried again, until the page is built. Returns the copy, the original value of every
    place (``(file, *path)``) and the places refused.
    """
    copy = shutil.copytree(folder, tmp_path_factory.mktemp("hostile") / "reproduction")
    documents = _documents(copy)
    original = {}
    for name, data in documents.items():
        for path in list(_places(data)):
            original[(name, *path)] = _at(data, path)
            _at(data, path[:-1])[path[-1]] = HOSTILE.format(n=len(original))
    poisoned = {HOSTILE.format(n=n): place for n, place in enumerate(original, start=1)}
    refused = []
    for _ in range(len(original) + 1):
        _save(copy, documents)
        try:
            build(copy, markdown=copy / "docs.md")
            break
        except DamagedFolder as err:
            # The refusal names a hostile value, or the missing key that a hostile value was used as.
            place = err.where if err.where in original else poisoned.get(err.where[-1])
            assert place is not None and "Traceback" not in str(err), str(err)
            name, *path = place
            assert _at(documents[name], path) == HOSTILE.format(n=list(original).index(place) + 1), str(err)
            _at(documents[name], path[:-1])[path[-1]] = original[place]
            refused.append(place)
    else:
        pytest.fail("the build never succeeded")
    return copy, original, refused


def test_a_hostile_string_in_any_value_reaches_the_page_as_text_or_is_refused(hostile):
    copy, original, refused = hostile
    page, markdown = (copy / "index.html").read_text(), (copy / "docs.md").read_text()
    assert (copy / "reproduction.md").read_text() == markdown
    tags = _Tags(page)
    assert "script" not in tags.counts and tags.handlers == []
    assert "<script" not in page and "<img src=x" not in page and "<script" not in markdown and "<img" not in markdown
    assert "&lt;script&gt;alert(" in page and "&lt;script&gt;alert(" in markdown
    # Only numbers are refused: a field that holds a string takes any string.
    assert refused and all(not isinstance(original[place], str) for place in refused)
    kept = {place: HOSTILE.format(n=n) for n, place in enumerate(original, start=1) if place not in refused}
    summary = json.loads((copy / "summary.json").read_text())
    shown = [("summary.json", "provenance", key) for key in ("sandspin_version", "git_commit", "machine", "started")]
    shown += [("summary.json", "figures", name, "command") for name in summary["figures"]]
    shown += [p for p in kept if p[:3] == ("summary.json", "provenance", "parameters")]  # all of them: the <pre>
    shown += [p for p in kept if p[:3] == ("summary.json", "provenance", "wall_s")]
    assert all(place in kept and str(escape(kept[place])) in page for place in shown), [
        place for place in shown if place not in kept or str(escape(kept[place])) not in page
    ]
    for place, length in (("git_commit", 12), ("machine", None), ("started", None)):  # the Markdown prints these
        value = kept[("summary.json", "provenance", place)][:length]
        assert value.replace("<", "&lt;").replace(">", "&gt;") in markdown


def test_a_hostile_string_in_any_key_reaches_the_page_as_text_or_is_refused(folder, tmp_path):
    """The same with keys: every key of both files gets a hostile suffix; a key the page looks up is refused,
    naming it, and its object gets its keys back; the keys the page only shows (the parameters, the parts
    of the wall time) reach it as text."""
    suffix = HOSTILE.format(n="'key'")
    copy = shutil.copytree(folder, tmp_path / "copy")
    documents = _documents(copy)

    def poison(data):
        if isinstance(data, list):
            return [poison(v) for v in data]
        return {k + suffix: poison(v) for k, v in data.items()} if isinstance(data, dict) else data

    documents = {name: poison(data) for name, data in documents.items()}
    for _ in range(10_000):
        _save(copy, documents)
        try:
            build(copy)
            break
        except DamagedFolder as err:
            name, *path = err.where
            parent = _at(documents[name], path[:-1])
            assert isinstance(parent, dict) and any(k.endswith(suffix) for k in parent), str(err)
            restored = {k.removesuffix(suffix): v for k, v in parent.items()}
            parent.clear()
            parent.update(restored)
    else:
        pytest.fail("the build never succeeded")
    page = (copy / "index.html").read_text()
    assert "<script" not in page and "<img src=x" not in page and _Tags(page).handlers == []
    assert str(escape(suffix)) in page
    assert "<script" not in (copy / "reproduction.md").read_text()


@pytest.mark.browser
def test_the_hostile_page_in_a_real_browser_runs_nothing(folder, hostile):
    """Headless Chromium opens the page with the hostile strings: no alert, no script, no ``on…`` handler,
    and the same elements, tag by tag, as the page of the untouched reproduction."""
    from selenium.common.exceptions import NoAlertPresentException

    count = (
        "return Array.from(document.querySelectorAll('*')).reduce((n, e) => "
        "(n[e.tagName] = (n[e.tagName] || 0) + 1, n), {});"
    )
    handlers = (
        "return Array.from(document.querySelectorAll('*')).flatMap(e => "
        "Array.from(e.attributes).filter(a => a.name.startsWith('on')).map(a => e.tagName + ' ' + a.name));"
    )
    settled = "return document.readyState === 'complete' && Array.from(document.images).every(i => i.complete);"
    with chromium() as driver:
        driver.get((folder / "index.html").as_uri())
        clean = driver.execute_script(count)
        driver.get((hostile[0] / "index.html").as_uri())
        for _ in range(50):  # an onerror handler would run once its image has failed to load
            if driver.execute_script(settled):
                break
            time.sleep(0.1)
        with pytest.raises(NoAlertPresentException):
            driver.switch_to.alert  # noqa: B018 (the property raises when no alert is open)
        assert driver.execute_script(count) == clean
        assert driver.execute_script(handlers) == []
        assert "<script>alert(" in driver.find_element("tag name", "dl").text  # shown, as text
        driver.execute_script("alert('the check sees an alert')")  # and the check would see one
        assert driver.switch_to.alert.text == "the check sees an alert"
        driver.switch_to.alert.accept()


def _json_edit(name, change):
    def edit(folder):
        data = json.loads((folder / name).read_text())
        change(data)
        (folder / name).write_text(json.dumps(data))

    return edit


def _text_edit(name, change):
    def edit(folder):
        (folder / name).write_text(change((folder / name).read_text()))

    return edit


def _delete(*path):
    return lambda data: _at(data, path[:-1]).pop(path[-1])


def _put(value, *path):
    return lambda data: _at(data, path[:-1]).__setitem__(path[-1], value)


FIG = ("figures",)

DAMAGE = {
    "no figure entry": (
        _json_edit("summary.json", _delete(*FIG, "figure3")),
        "summary.json: figures.figure3 is missing",
    ),
    "no hysteresis figure entry": (
        _json_edit("summary.json", _delete(*FIG, "hysteresis_omega-up")),
        "summary.json: figures.hysteresis_omega-up is missing (claim 12 is shown in it)",
    ),
    "no key of a figure": (
        _json_edit("summary.json", _delete(*FIG, "figure3", "numbers", "R_k")),
        "summary.json: figures.figure3.numbers.R_k is missing",
    ),
    "no command of a figure": (
        _json_edit("summary.json", _delete(*FIG, "figure1", "command")),
        "summary.json: figures.figure1.command is missing",
    ),
    "no machine": (
        _json_edit("summary.json", _delete("provenance", "machine")),
        "summary.json: provenance.machine is missing",
    ),
    "no parameter": (
        _json_edit("summary.json", _delete("provenance", "parameters", "surface", "dR")),
        "summary.json: provenance.parameters.surface.dR is missing",
    ),
    "no key of a claim": (
        _json_edit("claims.json", _delete("omega_up", "new_border_cm")),
        "claims.json: omega_up.new_border_cm is missing",
    ),
    "no provenance": (
        _json_edit("summary.json", _delete("provenance")),
        "an older sandspin made it (summary.json has no provenance",
    ),
    "a string for a number": (
        _json_edit("summary.json", _put("1.2", *FIG, "figure5", "numbers", "R_k", "tilt")),
        "summary.json: figures.figure5.numbers.R_k.tilt = '1.2' is not a number",
    ),
    "a string in a list of numbers": (
        _json_edit("summary.json", _put("x", *FIG, "figure3", "numbers", "R_k", 2)),
        "summary.json: figures.figure3.numbers.R_k[2] = 'x' is not a number",
    ),
    "a string for a parameter": (
        _json_edit("summary.json", _put("34°", "provenance", "parameters", "params", "theta_f")),
        "summary.json: provenance.parameters.params.theta_f = '34°' is not a number",
    ),
    "a string for a number of a claim": (
        _json_edit("claims.json", _put("wide", "path_independence", "spread_cm")),
        "claims.json: path_independence.spread_cm = 'wide' is not a number",
    ),
    "null for a number": (
        _json_edit("summary.json", _put(None, *FIG, "figure1", "numbers", "R_k")),
        "summary.json: figures.figure1.numbers.R_k = None is of the wrong kind for claim 9",
    ),
    "an object for a number": (
        _json_edit("summary.json", _put({}, *FIG, "figure5", "numbers", "R_c")),
        "summary.json: figures.figure5.numbers.R_c = {…} is not a number",
    ),
    "a list for an object": (
        _json_edit("summary.json", _put([1, 2], *FIG, "figure5", "numbers", "R_k")),
        "summary.json: figures.figure5.numbers.R_k = […] is not a table",
    ),
    "a string for an object": (
        _json_edit("summary.json", _put("fast", "provenance", "wall_s")),
        "summary.json: provenance.wall_s = 'fast' is not a table",
    ),
    "a lost PNG": (
        lambda folder: os.remove(folder / "figure3.png"),
        "figure3.png is missing: summary.json has the figure",
    ),
    "a truncated summary.json": (
        _text_edit("summary.json", lambda text: text[: len(text) // 2]),
        "summary.json is not valid JSON (line ",
    ),
    "an empty summary.json": (
        _text_edit("summary.json", lambda text: ""),
        "summary.json is not valid JSON (line 1, column 1: Expecting value)",
    ),
    "claims.json not JSON": (
        _text_edit("claims.json", lambda text: "{'omega_up': 1}"),
        "claims.json is not valid JSON (line 1, column 2: Expecting property name enclosed in double quotes)",
    ),
    "summary.json not an object": (
        _text_edit("summary.json", lambda text: "[1, 2]"),
        "summary.json holds an array, not a JSON object",
    ),
}


def _run_refused(capsys, folder, *extra):
    """``sandspin report folder …``: exit code 2, one line on standard error, and nothing written."""
    names = ("index.html", "reproduction.md")
    before = {name: ((folder / name).read_bytes(), (folder / name).stat().st_mtime_ns) for name in names}
    rc = main(["report", str(folder), *extra])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("sandspin report: error: ") and "Traceback" not in err
    for name, (data, mtime) in before.items():
        assert (folder / name).read_bytes() == data and (folder / name).stat().st_mtime_ns == mtime, name
    assert not list(folder.glob("*.part")) and not list(folder.glob(".sandspin-*"))
    return err


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_folder_is_refused_in_one_line_naming_the_file_and_key(folder, tmp_path, capsys, damage):
    edit, expected = DAMAGE[damage]
    copy = shutil.copytree(folder, tmp_path / "copy")
    edit(copy)
    err = _run_refused(capsys, copy)
    assert err.startswith(f"sandspin report: error: folder = {str(copy)!r} is not allowed: "), err
    assert expected in err, err


def test_a_damaged_folder_with_json_gives_the_file_and_key_as_data(folder, tmp_path, capsys):
    copy = shutil.copytree(folder, tmp_path / "copy")
    DAMAGE["a string for a number"][0](copy)
    assert main(["report", str(copy), "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["parameter"] == "folder" and out["value"] == str(copy)
    assert "figures.figure5.numbers.R_k.tilt" in out["error"]
    with pytest.raises(DamagedFolder) as raised:
        build(copy)
    assert raised.value.where == ("summary.json", "figures", "figure5", "numbers", "R_k", "tilt")


def _unwritable(tmp_path):
    """A folder this process cannot add a file to (root writes anywhere on disk, but not in /proc)."""
    if os.geteuid() == 0:
        return "/proc"
    path = tmp_path / "read-only"
    path.mkdir()
    path.chmod(0o555)
    return str(path)


@pytest.mark.parametrize(
    "where, expected",
    [
        (lambda tmp: tmp / "docs", "it is a folder"),
        (lambda tmp: tmp / "no-such-folder" / "reproduction.md", "the folder '{tmp}/no-such-folder' does not exist"),
        (lambda tmp: os.path.join(_unwritable(tmp), "reproduction.md"), "cannot be written to"),
        (lambda tmp: tmp / "copy" / "summary.json", "it is the reproduction's summary.json"),
        (lambda tmp: tmp / "copy" / "index.html", "it is the reproduction's index.html"),
    ],
    ids=["a folder", "in a missing folder", "in a read-only folder", "summary.json", "index.html"],
)
def test_a_markdown_path_that_cannot_be_written_is_refused_first(folder, tmp_path, capsys, where, expected):
    copy = shutil.copytree(folder, tmp_path / "copy")
    (tmp_path / "docs").mkdir()
    markdown = where(tmp_path)
    summary = (copy / "summary.json").read_bytes()
    err = _run_refused(capsys, copy, "--markdown", markdown)
    assert err.startswith(f"sandspin report: error: markdown = {str(markdown)!r} is not allowed: "), err
    assert expected.format(tmp=tmp_path) in err, err
    assert (copy / "summary.json").read_bytes() == summary
    assert not (tmp_path / "no-such-folder").exists() and list((tmp_path / "docs").iterdir()) == []


def test_a_reproduction_md_that_is_a_folder_is_refused_before_index_html_is_written(folder, tmp_path, capsys):
    copy = shutil.copytree(folder, tmp_path / "copy")
    (copy / "reproduction.md").unlink()
    (copy / "reproduction.md").mkdir()
    index = (copy / "index.html").read_bytes(), (copy / "index.html").stat().st_mtime_ns
    assert main(["report", str(copy)]) == 2
    err = capsys.readouterr().err
    assert err == f"sandspin report: error: folder = {str(copy)!r} is not allowed: its reproduction.md is a folder\n"
    assert ((copy / "index.html").read_bytes(), (copy / "index.html").stat().st_mtime_ns) == index


def test_a_read_only_reproduction_is_refused_before_anything_is_written(folder, tmp_path, capsys):
    """On a file system mounted read-only (a tmpfs, remounted: root writes through permission bits)."""
    mount = tmp_path / "ro"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256m", "tmpfs", str(mount)], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.decode().strip()}")
    try:
        copy = shutil.copytree(folder, mount / "copy")
        subprocess.run(["mount", "-o", "remount,ro", str(mount)], check=True)
        err = _run_refused(capsys, copy)
    finally:
        subprocess.run(["umount", str(mount)], check=True)
    assert f"the folder {str(copy)!r} cannot be written to" in err
