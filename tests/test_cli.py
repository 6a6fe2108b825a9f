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
