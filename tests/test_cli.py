"""The command line as a user meets it: real subprocesses."""

import contextlib
import io
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from sandspin import protocols
from sandspin.cli import main
from sandspin.simulate import run, summary


def sandspin(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "sandspin", *args], capture_output=True, text=True, cwd=cwd)


def sandspin_here(*args, cwd):
    """The command line run in this process (``cli.main``, as the console script calls it): for the many cases
    of bad input, which would otherwise spend most of their time starting interpreters."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def test_critical_radius_json():
    out = sandspin("critical-radius", "--alpha", "45", "--theta-f", "34", "--json")
    assert out.returncode == 0
    data = json.loads(out.stdout)
    assert round(data["R_c"], 4) == 0.6356 and data["R_c_phi"] > data["R_c"]


def test_critical_radius_text():
    out = sandspin("critical-radius", "--alpha", "45")
    assert out.returncode == 0 and "R_c = 0.6356" in out.stdout


def test_run_json_and_netcdf_report_what_the_api_computes(tmp_path):
    """The command line adds nothing to the numbers: they are the API's (the physics is pinned in test_simulate)."""
    path = tmp_path / "run.nc"
    out = sandspin("run", "--alpha", "45", "--theta-f", "34", "--init", "spin-then-tilt", "--out", str(path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    ds = run(alpha=45.0, theta_f=34.0, init="spin-then-tilt")
    assert data == {**summary(ds), "out": str(path)}
    assert float(xr.load_dataset(path).R_k) == data["R_k"]


def test_run_without_kink_reports_zero():
    data = json.loads(sandspin("run", "--alpha", "20", "--json").stdout)
    assert data["R_k"] == 0.0


@pytest.mark.parametrize(
    "args,needle",
    [
        (["run", "--alpha", "90"], "alpha = 90.0 is out of range"),
        (["run", "--alpha", "-5"], "alpha = -5.0 is out of range"),
        (["run", "--theta-f", "0"], "theta_f = 0.0 is out of range"),
        (["run", "--theta-f", "95"], "theta_f = 95.0 is out of range"),
        (["run", "--dR", "0"], "dR = 0.0 is out of range"),
        (["run", "--dR", "nan"], "dR = nan is out of range"),
        (["run", "--dphi-deg", "-1"], "dphi_deg = -1.0 is out of range"),
        (["run", "--R-max", "0.001"], "R_max = 0.001 is out of range"),
        (["run", "--init", "shake"], "argument --init: invalid choice: 'shake'"),
        (["run", "--beta", "full"], "argument --beta: invalid choice"),
        (["figure", "4", "--out", "figs"], "argument number: invalid choice: 4"),
        (["run", "--rotations", "0"], "rotations = 0 is out of range: allowed integer rotations >= 1"),
        (["critical-radius", "--alpha", "100"], "alpha = 100.0 is out of range"),
        (["figure", "3", "--out", "figs", "--dR", "-1"], "dR = -1.0 is out of range"),
        (["reproduce", "--out", "figs", "--theta-f", "100"], "theta_f = 100.0 is out of range"),
        (["run", "--rpm", "0"], "rpm = 0.0 is out of range: allowed 0 < rpm <= 1e+06 (rev/min)"),
        (["run", "--rpm", "-50"], "rpm = -50.0 is out of range"),
        (["run", "--rpm", "200", "--material", "glass"], "material = 'glass' is not allowed: choose one of sand"),
        (["run", "--rpm", "200", "--material", "sugar"], "theta_f is required for material 'sugar'"),
        (["run", "--material", "sugar"], "theta_f is required for material 'sugar', which has none: give --theta-f"),
        (["run", "--rpm", "200", "--radius-cm", "0"], "radius_cm = 0.0 is out of range"),
        (["run", "--rpm", "200", "--dR", "0.02"], "--dR is not allowed here"),
        (["run", "--radius-cm", "4"], "--radius-cm is not allowed here: give --rpm or --protocol"),
        (["run", "--protocol", "missing.toml"], "protocol = 'missing.toml' cannot be read"),
        (["hysteresis", "--protocol", "spin", "--out", "figs"], "protocol = 'spin' is not allowed"),
        (["hysteresis", "--protocol", "alpha-jump", "--rpm-from", "90", "--out", "figs"], "rpm_from is not allowed"),
        (["hysteresis", "--protocol", "omega-up", "--rpm-to", "-1", "--out", "figs"], "rpm_to = -1.0 is out of range"),
        (["figure", "2", "--out", "figs", "--dR", "0.1"], "--dR is not allowed here"),
        (["figure", "3", "--out", "figs", "--model", "2d"], "--model is not allowed here: it belongs to figure 2"),
        (["figure", "2", "--out", "figs", "--model", "2d", "--dr-mm", "3.5"], "rpm = 275 is out of range"),
        (["paths", "--out", "figs", "--layer-mm", "0"], "layer_mm = 0.0 is out of range: allowed 0 < layer_mm"),
        (["paths", "--out", "figs", "--follow", "0"], "follow = 0 is out of range"),
        (["paths", "--out", "figs", "--alpha", "95"], "alpha = 95.0 is out of range"),
        (["paths", "--out", "figs", "--rule", "bond-clip"], "the tracers need the whole surface's projection rule"),
    ],
)
def test_bad_input_exit_2_no_traceback_no_file(tmp_path, args, needle):
    out = (
        sandspin_here(*args, "--out", "run.nc", cwd=tmp_path)
        if args[0] == "run"
        else sandspin_here(*args, cwd=tmp_path)
    )
    assert out.returncode == 2
    assert needle in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) <= 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_figure5_writes_png_pdf_csv_netcdf(tmp_path):
    out = sandspin("figure", "5", "--out", str(tmp_path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert sorted(data["paths"]) == ["csv", "nc", "pdf", "png"]
    for name in ("figure5.png", "figure5.pdf", "figure5.csv", "figure5.nc"):
        assert (tmp_path / name).stat().st_size > 0
    assert not list(tmp_path.glob("*.part"))


BAD_SCHEDULES = {
    "negative duration": ("rpm = 150\n[[segment]]\nrotations = -2\n", "segment 1: rotations = -2 is out of range"),
    "rpm zero": ("rpm = 150\n[[segment]]\nrotations = 2\nrpm = 0\n", "segment 1: rpm = 0 is out of range"),
    "rpm negative at start": ("rpm = -150\n[[segment]]\nrotations = 2\n", "rpm = -150 is out of range"),
    "unknown key": ("rpm = 150\n[[segment]]\nturns = 2\n", "segment 1: unknown key 'turns'"),
    "no rate": ("alpha = 45\n[[segment]]\nrotations = 2\n", "a run of ExperimentParams needs a schedule"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCHEDULES))
def test_bad_schedule_file_exit_2_no_traceback_no_file(tmp_path, case):
    text, needle = BAD_SCHEDULES[case]
    (tmp_path / "p.toml").write_text(text)
    out = sandspin_here("run", "--protocol", "p.toml", "--out", "run.nc", cwd=tmp_path)
    assert out.returncode == 2 and needle in out.stderr, out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]


def test_physical_run_json_has_kinks_in_cm(tmp_path):
    out = sandspin("run", "--rpm", "230", "--alpha", "45", "--radius-cm", "5.25", "--material", "sand", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["rpm"] == 230.0 and not data["kink_outside_container"]
    # In units of g/omega^2 the beaker's kink is the dimensionless run's, within a grid spacing of each.
    w2g = float(protocols.omega_squared_over_g(230.0, 9.81))
    dimensionless = float(run(alpha=45.0).R_k)
    assert data["r_k_cm"] / 100 * w2g == pytest.approx(dimensionless, abs=0.0003 * w2g + 0.01)
    assert data["kinks"][-1]["kind"] == "border"
    for kink in data["kinks"]:
        assert set(kink) >= {"r_cm", "R", "kind", "sides"} and kink["kind"] in ("border", "frozen")
    assert [k["r_cm"] for k in data["kinks"]] == sorted((k["r_cm"] for k in data["kinks"]), reverse=True)


def test_physical_run_in_a_container_smaller_than_the_kink_says_so():
    out = sandspin("run", "--rpm", "120", "--alpha", "45")
    assert out.returncode == 0 and out.stdout.startswith("outside the container")
    data = json.loads(sandspin("run", "--rpm", "120", "--alpha", "45", "--json").stdout)
    assert data["kink_outside_container"] and data["r_k_cm"] is None and data["kinks"] == []


@pytest.mark.slow
def test_protocol_file_run_writes_netcdf(tmp_path):
    (tmp_path / "up.toml").write_text(
        "alpha = 45\nrpm = 150\n[[segment]]\nrotations = 30\nuntil_steady = true\n"
        "[[segment]]\nrotations = 30\nrpm = 250\nuntil_steady = true\n"
    )
    out = sandspin("run", "--protocol", "up.toml", "--out", "up.nc", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["protocol"] == "up" and data["rpm"] == 250.0 and (tmp_path / "up.nc").stat().st_size > 0


def test_materials_lists_the_registry():
    data = json.loads(sandspin("materials", "--json").stdout)
    assert data["sand"]["theta_f"] == 34.0 and data["sugar"]["theta_f"] is None
    assert "none: give one" in sandspin("materials").stdout


@pytest.mark.slow
@pytest.mark.parametrize("protocol", ["alpha-jump", "omega-up", "omega-down", "omega-random"])
def test_hysteresis_writes_figure_and_reports_kinks_per_segment(tmp_path, protocol):
    out = sandspin("hysteresis", "--protocol", protocol, "--out", str(tmp_path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["segments"][-1]["kinks"] and all(s["steady"] for s in data["segments"])
    for ext in ("png", "pdf", "nc", "csv"):
        assert (tmp_path / f"hysteresis_{protocol}.{ext}").stat().st_size > 0


@pytest.mark.slow
def test_paths_writes_the_tracers_figure_and_their_numbers(tmp_path):
    out = sandspin("paths", "--out", str(tmp_path), "--dr-mm", "3.5", "--dphi-deg", "12", "--layer-mm", "1", "--json")
    assert out.returncode == 0, out.stderr
    n = json.loads(out.stdout)["numbers"]
    assert (n["alpha"], n["rpm"], n["layer_mm"], n["dr_cm"]) == (45.0, 230.0, 1.0, pytest.approx(0.35))
    assert set(n["bands"]) == {"inside", "just inside", "outside"} and n["bands"]["inside"]["grains"] > 0
    for ext in ("png", "pdf", "nc", "csv"):
        assert (tmp_path / f"surface_paths.{ext}").stat().st_size > 0


@pytest.mark.slow
def test_figure2_writes_png_pdf_csv_netcdf(tmp_path):
    out = sandspin("figure", "2", "--out", str(tmp_path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert -0.2 <= data["numbers"]["45"]["x"] <= 0.1 and -0.2 <= data["numbers"]["60"]["x"] <= 0.1
    assert (tmp_path / "figure2.png").stat().st_size > 0


@pytest.mark.slow
def test_figure2_on_the_whole_surface_is_its_own_figure(tmp_path):
    """``--model 2d`` runs Figure 2 on the whole surface (in the beaker, on its own grid) into figure2_surface: its
    R_k is the same at every rate to the grid's spacing in R at the fastest rate (the only length is g/ω²)."""
    args = ["figure", "2", "--model", "2d", "--dr-mm", "2.5", "--dphi-deg", "12", "--out", str(tmp_path), "--json"]
    out = sandspin(*args)
    assert out.returncode == 0, out.stderr
    numbers = json.loads(out.stdout)["numbers"]
    ds = xr.load_dataset(tmp_path / "figure2_surface.nc")
    assert ds.attrs["dimensions"] == 2 and list(ds.rpm.values) == [175.0, 225.0, 275.0]
    dR = 0.25 * (2 * math.pi * 275 / 60) ** 2 / 9.81 / 100  # 2.5 mm in units of g/ω² at 275 rpm
    for alpha in ("45", "60"):
        assert numbers[alpha]["R_k_spread"] * numbers[alpha]["R_k_mean"] <= dR
    assert not (tmp_path / "figure2.png").exists()


TOML_CASES = {
    "rpm is text": (
        'rpm = "fast"\n[[segment]]\nrotations = 2\n',
        "rpm = 'fast' is not a number: allowed 0 < rpm <= 1e+06 (rev/min)",
    ),
    "segment is a number": (
        "rpm = 150\nsegment = 5\n",
        "segment = 5 is not allowed: give one or more [[segment]] tables",
    ),
    "rotations is a list": (
        "rpm = 150\n[[segment]]\nrotations = [1]\n",
        "segment 1: rotations = [1] is not a number: allowed 0 < rotations (rotations)",
    ),
}


@pytest.mark.parametrize("case", sorted(TOML_CASES))
def test_toml_protocols_of_the_wrong_type_are_refused_on_one_line(tmp_path, case):
    text, message = TOML_CASES[case]
    (tmp_path / "p.toml").write_text(text)
    out = sandspin_here("run", "--protocol", "p.toml", "--out", "run.nc", "--json", cwd=tmp_path)
    assert out.returncode == 2 and message in out.stderr, out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    error = json.loads(out.stdout)
    assert error["error"].endswith(message) and set(error) == {"error", "parameter", "value", "allowed"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]


BAD_CASES = [
    (
        ["sweep", "--alpha", "40:60:10", "--store", "/no/such/dir/s.zarr"],
        "store = '/no/such/dir/s.zarr' is not allowed (its folder '/no/such/dir' does not exist)",
    ),
    (
        ["run", "--alpha", "45", "--checkpoint", "missing/run.npz"],
        "checkpoint = 'missing/run.npz' is not allowed: the folder",
    ),
    (
        ["hysteresis", "--protocol", "omega-random", "--changes", "-1", "--out", "figs"],
        "changes = -1 is out of range: allowed integer changes >= 0",
    ),
    (
        ["sweep", "--alpha", "40:60:10", "--max-rotations", "2.5", "--store", "s.zarr"],
        "max_rotations = '2.5' is not an integer",
    ),
    (["dem", "run", "--theta-f", "95", "--out", "dem"], "theta_f = 95.0 is out of range: allowed 0 < theta_f < 90"),
    (["dem", "repose", "--out", "dem", "--radius-cm", "-1"], "radius_cm = -1.0 is out of range"),  # no empty folder
    (["run", "--box", "2", "2"], "--box is not allowed here: it belongs to the whole surface: give --model 2d"),
    (["figure", "1", "--out", "figs", "--radius-cm", "5"], "--radius-cm is not allowed here"),
    (["figure", "1", "--out", "figs", "--beta", "eq6"], "beta = 'eq6' is not allowed in the 2D model"),
    (["run", "--model", "2d", "--box", "2", "2", "--R-max", "1"], "--R-max is not allowed with --box"),
    (["run", "--model", "2d", "--neighbours", "6"], "argument --neighbours: invalid choice: 6"),
    (["run", "--model", "3d"], "argument --model: invalid choice: '3d'"),
]


@pytest.mark.parametrize("args,message", BAD_CASES, ids=[" ".join(a[:3]) for a, _ in BAD_CASES])
def test_bad_input_of_every_kind_exit_2_one_line_json_and_nothing_written(tmp_path, args, message):
    out = sandspin_here(*args, "--json", cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert message in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    error = json.loads(out.stdout)
    assert set(error) <= {"error", "parameter", "value", "allowed"} and message in error["error"]
    assert error["parameter"] and error["parameter"] != "None"  # every case names what is wrong
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_an_unreachable_scheduler_is_refused_within_10_s_and_no_store_is_made(tmp_path):
    import time

    start = time.monotonic()
    out = sandspin(
        "sweep", "--alpha", "40:60:10", "--store", "s.zarr", "--scheduler", "tcp://127.0.0.1:1", cwd=tmp_path
    )
    assert time.monotonic() - start < 10
    assert out.returncode == 2 and "scheduler = 'tcp://127.0.0.1:1' cannot be reached" in out.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_json_error_names_the_parameter_its_value_and_what_is_allowed():
    out = sandspin("run", "--alpha", "95", "--json")
    assert out.returncode == 2
    assert json.loads(out.stdout) == {
        "error": "alpha = 95.0 is out of range: allowed 0 <= alpha < 90 (degrees)",
        "parameter": "alpha",
        "value": 95.0,
        "allowed": "0 <= alpha < 90 (degrees)",
    }
    choice = json.loads(sandspin("run", "--init", "shake", "--json").stdout)
    assert choice["parameter"] == "init" and choice["value"] == "shake"
    assert choice["allowed"] == ["tilt", "spin-then-tilt"]


@pytest.mark.slow
def test_figure_1_honours_the_options_it_is_given(tmp_path):
    """figure 1 is a run of the whole surface: it takes theta_f, the grid and the rotations (it used to ignore them)."""
    args = ["--theta-f", "30", "--R-max", "1.5", "--dR", "0.1", "--rotations", "2", "--dphi-deg", "6"]
    out = sandspin("figure", "1", "--out", str(tmp_path), *args, "--json")
    assert out.returncode == 0, out.stderr
    numbers = json.loads(out.stdout)["numbers"]
    assert numbers["theta_f"] == 30.0 and numbers["total_rotations"] == 2 and numbers["model"] == "2d"
    attrs = xr.load_dataset(tmp_path / "figure1.nc").attrs
    assert (attrs["theta_f"], attrs["R_max"], attrs["dR"], attrs["max_rotations"]) == (30.0, 1.5, 0.1, 2)


def test_figure_3_takes_the_whole_surface_as_its_own_series(tmp_path, capsys):
    """``--surface-dR`` adds the 2D kink radius at 35…85° to Figure 3 (a coarse grid here, 2 rotations each),
    and belongs to figure 3 alone."""
    import json

    from sandspin.cli import main

    args = ["figure", "3", "--out", str(tmp_path), "--dR", "0.05", "--R-max", "2", "--dphi-deg", "6"]
    assert main([*args, "--surface-dR", "0.5", "--rotations", "2", "--json"]) == 0
    numbers = json.loads(capsys.readouterr().out)["numbers"]
    assert numbers["alpha_surface"] == list(range(35, 90, 5))
    assert len(numbers["R_k_surface"]) == 11
    assert main(["figure", "2", "--out", str(tmp_path), "--surface-dR", "0.1"]) == 2
    assert "--surface-dR is not allowed here: it belongs to figure 3" in capsys.readouterr().err


def test_bash_completes_commands_options_and_choices(tmp_path):
    """``--print-completion bash`` writes a script that bash sources and completes with: a command, an option of
    it, an option's choices (as bash calls it: COMP_WORDS, COMP_CWORD, the completion function)."""
    script = sandspin("--print-completion", "bash")
    assert script.returncode == 0, script.stderr
    (tmp_path / "sandspin.bash").write_text(script.stdout)
    harness = """
source "$1"
complete_line() {
  COMP_LINE="$1"; COMP_POINT=${#COMP_LINE}
  read -ra COMP_WORDS <<< "$COMP_LINE"
  [[ "$COMP_LINE" == *" " ]] && COMP_WORDS+=("")
  COMP_CWORD=$(( ${#COMP_WORDS[@]} - 1 ))
  COMPREPLY=()
  _shtab_sandspin sandspin "${COMP_WORDS[COMP_CWORD]}" "${COMP_WORDS[COMP_CWORD-1]}"
  echo "${COMPREPLY[*]}"
}
complete_line "sandspin fi"
complete_line "sandspin run --al"
complete_line "sandspin run --init "
complete_line "sandspin figure "
"""
    out = subprocess.run(
        ["bash", "-c", harness, "bash", str(tmp_path / "sandspin.bash")], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ["figure", "--alpha", "tilt spin-then-tilt", "1 2 3 5"]


def test_verbose_logs_each_segment_and_quiet_only_errors(capsys):
    import logging

    assert main(["run", "--alpha", "45", "--verbose"]) == 0
    err = capsys.readouterr().err
    assert "sandspin: segment 1 of 1: " in err and ", steady, kink at 1.045" in err
    assert main(["run", "--alpha", "45", "--quiet"]) == 0
    assert capsys.readouterr().err == "" and logging.getLogger("sandspin").level == logging.ERROR
    assert main(["run", "--alpha", "45", "-q", "-v"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err
    assert main(["run", "--alpha", "45"]) == 0 and capsys.readouterr().err == ""  # warnings only, and none came


def test_export_writes_the_whole_surface_as_vtu_that_meshio_reads(tmp_path):
    """The surface's points are the cells inside the container at their last heights; its quads every 2×2 block of
    such cells (counted here cell by cell); the kink a closed ring of points on the fitted circle."""
    import meshio

    run_nc, vtu = tmp_path / "run.nc", tmp_path / "surface.vtu"
    args = ["--model", "2d", "--rpm", "230", "--dr-mm", "3.5", "--dphi-deg", "12", "--out", str(run_nc)]
    assert main(["run", *args]) == 0
    assert main(["export", str(run_nc), "--vtk", str(vtu), "--json"]) == 0
    ds = xr.load_dataset(run_nc)
    mesh = meshio.read(vtu)
    inside = ds.mask.values.astype(bool)
    blocks = sum(
        inside[j : j + 2, i : i + 2].all() for j in range(inside.shape[0] - 1) for i in range(inside.shape[1] - 1)
    )
    quads, lines = (block.data for block in mesh.cells)
    assert len(quads) == blocks and len(lines) == 72 and len(mesh.points) == inside.sum() + 72
    surface, ring = mesh.points[: inside.sum()], mesh.points[inside.sum() :]
    np.testing.assert_array_equal(surface[:, 2], ds.h.values[-1][inside])
    centre = np.array([float(ds.kink_x0), float(ds.kink_y0)])
    np.testing.assert_allclose(np.hypot(*(ring[:, :2] - centre).T), float(ds.r_k), rtol=1e-12)
    assert mesh.cell_data["R_k"][1][0] == float(ds.R_k) and np.isnan(mesh.cell_data["R_k"][0]).all()
    assert set(mesh.point_data["kink"]) == {0.0, 1.0}
    np.testing.assert_array_equal(mesh.point_data["fluid"][: inside.sum()], ds.fluid.values[inside])


def test_export_refuses_a_run_without_a_surface(tmp_path, capsys):
    run_nc = tmp_path / "run.nc"
    assert main(["run", "--out", str(run_nc)]) == 0
    assert main(["export", str(run_nc), "--vtk", str(tmp_path / "s.vtu")]) == 2
    assert "it has no surface" in capsys.readouterr().err and not list(tmp_path.glob("s.vtu*"))
    assert main(["export", str(tmp_path / "none.nc"), "--vtk", str(tmp_path / "s.vtu")]) == 2
    assert "cannot be read" in capsys.readouterr().err and not list(tmp_path.glob("s.vtu*"))
