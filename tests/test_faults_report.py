"""Faults of ``sandspin report`` (issue 27): nothing lost, one line for a damaged folder.

A damaged folder (a key missing, a string where a
number belongs, a lost PNG, a file that is no JSON) and an output that cannot be written are refused on the
command line with one line and exit code 2, before ``index.html`` is touched.

The tests change copies of the small reproduction of tests/test_report.py, made once for the session.
"""

import json
import os
import shutil

import pytest

from sandspin.cli import main
from sandspin.report import DamagedFolder, build
from test_report import small_reproduction

pytestmark = pytest.mark.slow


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
        "summary.json: figures.figure1.numbers.R_k = None is of the wrong kind for claim 18",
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


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_a_read_only_reproduction_is_refused_before_anything_is_written(folder, tmp_path, capsys):
    copy = shutil.copytree(folder, tmp_path / "copy")
    copy.chmod(0o555)
    try:
        err = _run_refused(capsys, copy)
    finally:
        copy.chmod(0o755)
    assert f"the folder {str(copy)!r} cannot be written to" in err
