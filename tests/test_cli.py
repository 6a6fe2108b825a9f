"""The command line as a user meets it: real subprocesses."""

import json
import subprocess
import sys

import pytest


def sandspin(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "sandspin", *args], capture_output=True, text=True, cwd=cwd)


def test_critical_radius_json():
    out = sandspin("critical-radius", "--alpha", "45", "--theta-f", "34", "--json")
    assert out.returncode == 0
    data = json.loads(out.stdout)
    assert round(data["R_c"], 4) == 0.6356 and data["R_c_phi"] > data["R_c"]


def test_critical_radius_text():
    out = sandspin("critical-radius", "--alpha", "45")
    assert out.returncode == 0 and "R_c = 0.6356" in out.stdout


def test_run_json_and_netcdf(tmp_path):
    path = tmp_path / "run.nc"
    out = sandspin("run", "--alpha", "45", "--theta-f", "34", "--init", "spin-then-tilt", "--out", str(path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    for key in ("R_k", "R_k_left", "R_k_right", "R_c", "rotations"):
        assert key in data
    assert 1.0 <= data["R_k"] <= 1.4 and path.exists()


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
        (["run", "--rpm", "0"], "rpm = 0.0 is out of range: allowed 0 < rpm (rev/min)"),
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
        (["hysteresis", "--protocol", "omega-up", "--rpm-to", "-1", "--out", "figs"], "rpm = -1.0 is out of range"),
        (["figure", "2", "--out", "figs", "--dR", "0.1"], "--dR is not allowed here"),
    ],
)
def test_bad_input_exit_2_no_traceback_no_file(tmp_path, args, needle):
    out = sandspin(*args, "--out", "run.nc", cwd=tmp_path) if args[0] == "run" else sandspin(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert needle in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) <= 2
    assert list(tmp_path.iterdir()) == []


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
    out = sandspin("run", "--protocol", "p.toml", "--out", "run.nc", cwd=tmp_path)
    assert out.returncode == 2 and needle in out.stderr, out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]


def test_physical_run_json_has_kinks_in_cm(tmp_path):
    out = sandspin("run", "--rpm", "230", "--alpha", "45", "--radius-cm", "5.25", "--material", "sand", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert 1.6 < data["r_k_cm"] < 1.9 and data["rpm"] == 230.0 and not data["kink_outside_container"]
    assert data["kinks"][-1]["kind"] == "border"
    for kink in data["kinks"]:
        assert set(kink) >= {"r_cm", "R", "kind", "sides"} and kink["kind"] in ("border", "frozen")
    assert [k["r_cm"] for k in data["kinks"]] == sorted((k["r_cm"] for k in data["kinks"]), reverse=True)


def test_physical_run_in_a_container_smaller_than_the_kink_says_so():
    out = sandspin("run", "--rpm", "120", "--alpha", "45")
    assert out.returncode == 0 and out.stdout.startswith("outside the container")
    data = json.loads(sandspin("run", "--rpm", "120", "--alpha", "45", "--json").stdout)
    assert data["kink_outside_container"] and data["r_k_cm"] is None and data["kinks"] == []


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


@pytest.mark.parametrize("protocol", ["alpha-jump", "omega-up", "omega-down", "omega-random"])
def test_hysteresis_writes_figure_and_reports_kinks_per_segment(tmp_path, protocol):
    out = sandspin("hysteresis", "--protocol", protocol, "--out", str(tmp_path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["segments"][-1]["kinks"] and all(s["steady"] for s in data["segments"])
    for ext in ("png", "pdf", "nc", "csv"):
        assert (tmp_path / f"hysteresis_{protocol}.{ext}").stat().st_size > 0


def test_figure2_writes_png_pdf_csv_netcdf(tmp_path):
    out = sandspin("figure", "2", "--out", str(tmp_path), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert -0.2 <= data["numbers"]["45"]["x"] <= 0.1 and -0.2 <= data["numbers"]["60"]["x"] <= 0.1
    assert (tmp_path / "figure2.png").stat().st_size > 0
