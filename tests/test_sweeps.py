"""Sweeps on real Dask clusters, into Zarr stores that survive kill -9."""

import json
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import sandspin
from sandspin import sweeps as sw
from sandspin.params import ExperimentParams, RunParams

QUICK = RunParams(R_max=2.0, dR=0.02, dphi_deg=3.0)
#: The sweep the command-line tests run: 2 x 30 points of the paper's defaults.
CLI_GRID = ["--alpha", "30:90:2", "--init", "tilt,spin-then-tilt"]


def cli(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "sandspin", *args], capture_output=True, text=True, **kwargs)


def store_files(path):
    """Every file of a store with its bytes."""
    out = {}
    for folder, _, names in os.walk(path):
        for name in names:
            full = os.path.join(folder, name)
            with open(full, "rb") as f:
                out[os.path.relpath(full, path)] = f.read()
    return out


def test_parse_values():
    assert sw.parse_values("alpha", "0:90:1") == list(np.arange(90.0))
    assert sw.parse_values("theta_f", "30,34") == [30.0, 34.0]
    assert sw.parse_values("max_rotations", "10:31:10") == [10, 20, 30]
    assert sw.parse_values("init", "tilt") == ["tilt"]
    with pytest.raises(ValueError, match="alpha = 'x' is not a number"):
        sw.parse_values("alpha", "x")
    with pytest.raises(ValueError, match="is out of range: allowed start < stop and step > 0"):
        sw.parse_values("alpha", "10:0:1")
    with pytest.raises(ValueError, match="spin is not a run parameter"):
        sw.parse_values("spin", "1")


def test_local_cluster_sweep_matches_single_runs(tmp_path):
    """A real distributed.LocalCluster of worker processes; every point as sandspin.run gives it."""
    grid = {"alpha": [30.0, 45.0, 60.0], "init": ["tilt", "spin-then-tilt"]}
    report = {}
    ds = sw.sweep(tmp_path / "s.zarr", grid, QUICK, workers=2, report=report)
    assert report == {"points": 6, "already_done": 0, "computed": 6}
    assert ds.R_k.dims == ("alpha", "init") and ds.done.values.all()
    for alpha in grid["alpha"]:
        for init in grid["init"]:
            one = sandspin.run(QUICK.replace(alpha=alpha, init=init))
            got = ds.sel(alpha=alpha, init=init)
            for name in ("R_k", "R_k_left", "R_k_right", "R_c", "R_c_phi"):
                assert float(got[name]) == float(one[name])
            assert int(got.rotations) == one.attrs["rotations"] and int(got.steady) == one.attrs["steady"]
    again = {}
    xr.testing.assert_identical(sw.sweep(tmp_path / "s.zarr", grid, QUICK, workers=2, report=again), ds)
    assert again == {"points": 6, "already_done": 6, "computed": 0}


def test_physical_sweep_with_profiles(tmp_path):
    base = ExperimentParams(dr_mm=1.0, dphi_deg=6.0)
    ds = sw.sweep(tmp_path / "p.zarr", {"rpm": [150.0, 250.0]}, base, fixed={"alpha": 45.0}, workers=1, profiles=True)
    assert ds.h_final.dims == ("rpm", "r") and ds.r.attrs["units"] == "m"
    assert ds.r_k.sel(rpm=150.0) > ds.r_k.sel(rpm=250.0)
    assert abs(float(ds.R_k.sel(rpm=150.0)) - float(ds.R_k.sel(rpm=250.0))) < 0.1
    assert not ds.kink_outside_container.any()


def test_physical_sweep_over_materials_takes_each_materials_angle(tmp_path):
    base = ExperimentParams(dr_mm=1.0, dphi_deg=6.0)
    grid = {"material": ["sand", "silica-gel"]}
    ds = sw.sweep(tmp_path / "m.zarr", grid, base, fixed={"alpha": 45.0, "rpm": 230.0}, workers=1, processes=False)
    assert float(ds.R_c.sel(material="silica-gel")) == pytest.approx(0.7598, abs=1e-4)  # R_c(45°, 30°)
    assert float(ds.R_c.sel(material="sand")) == pytest.approx(0.6356, abs=1e-4)  # R_c(45°, 34°)
    with pytest.raises(ValueError, match="init = 'shake' is not allowed"):
        sw.sweep(tmp_path / "x.zarr", {"rpm": [150.0, 200.0]}, base, fixed={"init": "shake"}, workers=1)


def test_a_second_sweep_on_the_same_store_is_refused(tmp_path):
    grid = {"alpha": [40.0, 50.0]}
    path = tmp_path / "s.zarr"
    sw._empty_store(str(path), sw._spec(grid, QUICK, None, False))
    with sw._locked(str(path)):  # as if another sweep held it
        with pytest.raises(ValueError, match="is being written by another sweep"):
            sw.sweep(path, grid, QUICK, workers=1, processes=False)
    assert int(sw.open_store(path).done.sum()) == 0
    assert int(sw.sweep(path, grid, QUICK, workers=1, processes=False).done.sum()) == 2


def test_store_of_another_sweep_is_refused(tmp_path):
    path = tmp_path / "s.zarr"
    sw.sweep(path, {"alpha": [40.0, 50.0]}, QUICK, workers=1, processes=False)
    with pytest.raises(ValueError, match="holds a different sweep"):
        sw.sweep(path, {"alpha": [40.0, 55.0]}, QUICK, workers=1, processes=False)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("whole")
    out = cli("sweep", *CLI_GRID, "--store", "whole.zarr", "--json", cwd=folder)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["computed"] == 60
    return folder / "whole.zarr"


def test_killed_sweep_resumes_to_an_identical_store(tmp_path, uninterrupted):
    store = tmp_path / "s.zarr"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandspin", "sweep", *CLI_GRID, "--store", str(store)],
        start_new_session=True,  # its Dask workers too
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    done = 0
    while time.monotonic() < deadline:
        try:
            done = int(sw.open_store(store).done.sum())
        except Exception:  # not there yet
            done = 0
        if done >= 8:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = int(sw.open_store(store).done.sum())
    assert 8 <= before < 60, before  # killed in the middle
    out = cli("sweep", *CLI_GRID, "--store", str(store), "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["already_done"] == before and report["computed"] == 60 - before
    assert store_files(store) == store_files(uninterrupted)
    xr.testing.assert_identical(sw.open_store(store), sw.open_store(uninterrupted))


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_sweep_on_a_scheduler_and_two_workers_started_with_the_dask_command(tmp_path, uninterrupted):
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    scheduler = subprocess.Popen(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet
    )
    workers = subprocess.Popen(
        [dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"],
        **quiet,
    )
    try:
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        out = cli("sweep", *CLI_GRID, "--store", str(tmp_path / "d.zarr"), "--scheduler", address, "--json")
        assert out.returncode == 0, out.stderr
        assert json.loads(out.stdout)["computed"] == 60
    finally:
        for proc in (workers, scheduler):
            proc.terminate()
            proc.wait(timeout=30)
    assert store_files(tmp_path / "d.zarr") == store_files(uninterrupted)


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--alpha", "45"], "grid is empty"),
        (["--alpha", "80:100:5"], "alpha = 95.0 is out of range"),
        (["--alpha", "30,40", "--workers", "0"], "workers = 0 is out of range"),
        (["--alpha", "30,40", "--dR", "0.1,0.05", "--profiles"], "profiles = True is not allowed"),
        (["--alpha", "30,40", "--radius-cm", "4"], "radius_cm is not a parameter of this dimensionless sweep"),
        (["--rpm", "150,200", "--dR", "0.02"], "dR is not a parameter of this physical sweep"),
    ],
)
def test_bad_sweep_exit_2_no_store(tmp_path, args, needle):
    out = cli("sweep", *args, "--store", "s.zarr", cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert needle in out.stderr, out.stderr
    assert "Traceback" not in out.stderr and list(tmp_path.iterdir()) == []
