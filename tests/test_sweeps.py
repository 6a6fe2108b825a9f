"""Sweeps on real Dask clusters, into Zarr stores that survive kill -9."""

import json
import os
import shutil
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
    for text in ("2.5", "10:31:2.5", "10,x"):
        with pytest.raises(ValueError, match="max_rotations = '(2.5|x)' is not an integer: allowed integers"):
            sw.parse_values("max_rotations", text)
    with pytest.raises(ValueError, match="is out of range: allowed start < stop and step > 0"):
        sw.parse_values("alpha", "10:0:1")
    with pytest.raises(ValueError, match="spin is not a run parameter"):
        sw.parse_values("spin", "1")


def test_parse_values_counts_before_it_makes_and_refuses_what_is_no_number():
    """40:60:1e-9 made 2e10 values (minutes, +60 MB/s) before anything said no."""
    with pytest.raises(ValueError) as err:
        sw.parse_values("alpha", "40:60:1e-9")
    assert str(err.value) == (
        "alpha = '40:60:1e-9' asks for 20000000000 values, more than max_points = 1000000: give a coarser step "
        "or a smaller range, or raise the limit with sweep(..., max_points=N)"
    )
    assert (err.value.parameter, err.value.value) == ("alpha", "40:60:1e-9")
    with pytest.raises(ValueError, match=r"^alpha = '0:1e308:1e-308' asks for more than 1.8e\+308 values"):
        sw.parse_values("alpha", "0:1e308:1e-308")  # the count itself overflows
    with pytest.raises(ValueError, match=r"^max_rotations = '1:10{19}1:1' asks for 10{20} values"):
        sw.parse_values("max_rotations", f"1:{10**20 + 1}:1")
    assert len(sw.parse_values("alpha", "0:90:0.001", max_points=90_000)) == 90_000
    with pytest.raises(ValueError, match="asks for 90000 values, more than max_points = 89999"):
        sw.parse_values("alpha", "0:90:0.001", max_points=89_999)
    with pytest.raises(ValueError, match="asks for 3 values, more than max_points = 2"):
        sw.parse_values("alpha", "1,2,3", max_points=2)
    for text, bad in (("nan", "nan"), ("30,nan", "nan"), ("inf", "inf"), ("0:-inf:1", "-inf"), ("0:90:nan", "nan")):
        with pytest.raises(ValueError) as err:
            sw.parse_values("alpha", text)
        assert str(err.value) == (
            f"alpha = '{bad}' is not a finite number: allowed finite numbers, as start:stop:step, a,b,c or one value"
        )
        assert err.value.parameter == "alpha"


def test_a_grid_beyond_max_points_is_refused_before_anything_is_made(tmp_path):
    grid = {"alpha": list(np.arange(1000.0) / 20), "theta_f": list(np.arange(1001.0) / 40 + 20)}
    with pytest.raises(ValueError) as err:
        sw.sweep(tmp_path / "s.zarr", grid, QUICK, workers=1, processes=False)
    assert str(err.value) == (
        "grid = alpha (1000) x theta_f (1001) has 1001000 points, more than max_points = 1000000: give fewer "
        "values, or raise the limit with sweep(..., max_points=N)"
    )
    assert err.value.parameter == "grid" and err.value.value == "alpha (1000) x theta_f (1001)"
    with pytest.raises(ValueError, match=r"^grid = alpha \(3\) has 3 points, more than max_points = 2"):
        sw.sweep(tmp_path / "s.zarr", {"alpha": [30.0, 40.0, 50.0]}, QUICK, workers=1, processes=False, max_points=2)
    with pytest.raises(ValueError, match="max_points = 0 is out of range"):
        sw.sweep(tmp_path / "s.zarr", {"alpha": [30.0, 40.0]}, QUICK, processes=False, max_points=0)
    assert list(tmp_path.iterdir()) == []
    ds = sw.sweep(tmp_path / "s.zarr", {"alpha": [30.0, 40.0]}, QUICK, workers=1, processes=False, max_points=2)
    assert ds.status.values.tolist() == [1, 1]


@pytest.mark.cluster
def test_local_cluster_sweep_matches_single_runs(tmp_path):
    """A real distributed.LocalCluster of worker processes; every point as sandspin.run gives it."""
    grid = {"alpha": [30.0, 45.0, 60.0], "init": ["tilt", "spin-then-tilt"]}
    report = {}
    ds = sw.sweep(tmp_path / "s.zarr", grid, QUICK, workers=2, report=report)
    assert report == {"points": 6, "already_done": 0, "computed": 6, "failed": 0, "repaired": 0}
    assert ds.R_k.dims == ("alpha", "init") and ds.done.values.all() and (ds.status == sw.FINISHED).all()
    assert (ds.message == "").all()
    for alpha in grid["alpha"]:
        for init in grid["init"]:
            one = sandspin.run(QUICK.replace(alpha=alpha, init=init))
            got = ds.sel(alpha=alpha, init=init)
            for name in ("R_k", "R_k_left", "R_k_right", "R_c", "R_c_phi"):
                assert float(got[name]) == float(one[name])
            assert int(got.rotations) == one.attrs["rotations"] and int(got.steady) == one.attrs["steady"]
    again = {}
    xr.testing.assert_identical(sw.sweep(tmp_path / "s.zarr", grid, QUICK, workers=2, report=again), ds)
    assert again == {"points": 6, "already_done": 6, "computed": 0, "failed": 0, "repaired": 0}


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


def _uninterrupted(folder, grid, points):
    """The store of ``grid`` run to its end in one go."""
    out = cli("sweep", *grid, "--store", "whole.zarr", "--json", cwd=folder)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["computed"] == points
    return folder / "whole.zarr"


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    return _uninterrupted(tmp_path_factory.mktemp("whole"), CLI_GRID, 60)


#: A 2D sweep of 12 small surfaces: a disk of radius 1, 21 cells across.
CLI_GRID_2D = [
    "--model", "2d", "--alpha", "36:84:4", "--R-max", "1.0", "--dR", "0.1", "--dphi-deg", "6",
    "--max-rotations", "4", "--kink-rotations", "2", "--workers", "2",
]  # fmt: skip


@pytest.fixture(scope="module")
def uninterrupted_2d(tmp_path_factory):
    return _uninterrupted(tmp_path_factory.mktemp("whole2d"), CLI_GRID_2D, 12)


def _kill_midway(grid, store, at_least):
    """Start ``sandspin sweep`` on ``store`` and kill -9 it (workers too) once ``at_least`` points are finished."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandspin", "sweep", *grid, "--store", str(store)],
        start_new_session=True,  # its Dask workers too
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    done = 0
    while time.monotonic() < deadline:
        try:
            done = int((sw.open_store(store).status == sw.FINISHED).sum())
        except Exception:  # not there yet
            done = 0
        if done >= at_least:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return int((sw.open_store(store).status == sw.FINISHED).sum())  # the status is written last


@pytest.mark.slow
@pytest.mark.parametrize(
    "grid, points, whole",
    [(CLI_GRID, 60, "uninterrupted"), (CLI_GRID_2D, 12, "uninterrupted_2d")],
    ids=["1d", "2d"],
)
def test_killed_sweep_resumes_to_an_identical_store(tmp_path, request, grid, points, whole):
    store = tmp_path / "s.zarr"
    before = _kill_midway(grid, store, at_least=min(8, points // 4))
    assert 1 <= before < points, before  # killed in the middle
    out = cli("sweep", *grid, "--store", str(store), "--json")
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""  # no log of distributed's shutdown
    report = json.loads(out.stdout)
    assert report["already_done"] == before and report["computed"] == points - before
    uninterrupted = request.getfixturevalue(whole)
    assert store_files(store) == store_files(uninterrupted)
    xr.testing.assert_identical(sw.open_store(store), sw.open_store(uninterrupted))


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.cluster
@pytest.mark.slow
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
        (["--alpha", "nan"], "alpha = 'nan' is not a finite number"),
        (["--alpha", "40:60:1e-9"], "alpha = '40:60:1e-9' asks for 20000000000 values, more than max_points"),
        (["--alpha", "0:90:0.1", "--theta-f", "20:45:0.02"], "grid = alpha (900) x theta_f (1250) has 1125000"),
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


def _fails_to_converge(tmp_path, name="f.zarr", **kwargs):
    """A sweep whose middle point cannot relax in one sweep (max_sweeps = 1 at alpha 45)."""
    grid = {"max_sweeps": [2, 1, 100_000]}
    return sw.sweep(tmp_path / name, grid, QUICK.replace(alpha=45.0), workers=1, processes=False, **kwargs)


def test_a_failing_point_is_recorded_and_the_sweep_finishes(tmp_path, monkeypatch):
    report = {}
    ds = _fails_to_converge(tmp_path, report=report)
    assert report == {"points": 3, "already_done": 0, "computed": 2, "failed": 1, "repaired": 0}
    assert ds.status.values.tolist() == [sw.FINISHED, sw.FAILED, sw.FINISHED]
    assert ds.done.values.tolist() == [1, 0, 1]
    assert ds.message.values.tolist() == ["", "relaxation did not converge within max_sweeps = 1", ""]
    assert np.isnan(ds.R_k.values[1]) and int(ds.rotations[1]) == -1
    assert ds.R_k.values[0] == ds.R_k.values[2] == float(sandspin.run(QUICK.replace(max_sweeps=2)).R_k)

    ran = []
    run_point = sw.run_point
    monkeypatch.setattr(sw, "run_point", lambda spec, point: ran.append(point[1]) or run_point(spec, point))
    again = {}
    xr.testing.assert_identical(_fails_to_converge(tmp_path, report=again), ds)
    assert again == {"points": 3, "already_done": 2, "computed": 0, "failed": 1, "repaired": 0} and ran == []
    retried = {}
    xr.testing.assert_identical(_fails_to_converge(tmp_path, report=retried, retry_failed=True), ds)
    assert retried == {"points": 3, "already_done": 2, "computed": 0, "failed": 1, "repaired": 0}
    assert ran == [{"max_sweeps": 1}]  # the failed point only


def test_a_retried_point_that_now_finishes_loses_its_message(tmp_path, monkeypatch):
    run_point = sw.run_point

    def flaky(spec, point):
        if point[1]["alpha"] == 45.0:
            raise RuntimeError("the node went away")
        return run_point(spec, point)

    grid = {"alpha": [30.0, 45.0, 60.0]}
    monkeypatch.setattr(sw, "run_point", flaky)
    ds = sw.sweep(tmp_path / "r.zarr", grid, QUICK, workers=1, processes=False)
    assert ds.status.values.tolist() == [1, 2, 1] and ds.message.values[1] == "the node went away"
    monkeypatch.setattr(sw, "run_point", run_point)
    report = {}
    ds = sw.sweep(tmp_path / "r.zarr", grid, QUICK, workers=1, processes=False, retry_failed=True, report=report)
    assert report == {"points": 3, "already_done": 2, "computed": 1, "failed": 0, "repaired": 0}
    assert ds.status.values.tolist() == [1, 1, 1] and (ds.message == "").all()
    sw.sweep(tmp_path / "w.zarr", grid, QUICK, workers=1, processes=False)
    assert store_files(tmp_path / "r.zarr") == store_files(tmp_path / "w.zarr")


def test_a_point_with_parameters_that_do_not_fit_is_recorded(tmp_path):
    """R_max < dR only where the grid's values meet: the sweep runs, that point fails with the message."""
    grid = {"dR": [0.05, 0.5], "R_max": [0.3, 2.0]}
    ds = sw.sweep(tmp_path / "g.zarr", grid, QUICK, workers=1, processes=False)
    assert ds.status.values.tolist() == [[1, 1], [2, 1]]
    assert ds.message.values[1, 0] == "R_max = 0.3 is out of range: allowed 0.5 <= R_max"


def test_store_in_a_missing_folder_is_refused(tmp_path):
    with pytest.raises(ValueError) as err:
        sw.sweep(tmp_path / "no" / "such" / "s.zarr", {"alpha": [30.0, 40.0]}, QUICK, workers=1, processes=False)
    assert str(err.value) == (
        f"store = '{tmp_path / 'no' / 'such' / 's.zarr'}' is not allowed (its folder '{tmp_path / 'no' / 'such'}' "
        "does not exist): allowed a sweep store, or a new path in an existing, writable folder"
    )
    assert err.value.parameter == "store" and list(tmp_path.iterdir()) == []
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match=r"is not allowed \(it is a file, not a folder\)"):
        sw.sweep(tmp_path / "file", {"alpha": [30.0, 40.0]}, QUICK, workers=1, processes=False)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x").write_text("")
    with pytest.raises(ValueError, match="is not a sweep store"):
        sw.sweep(tmp_path / "other", {"alpha": [30.0, 40.0]}, QUICK, workers=1, processes=False)


def test_an_empty_folder_becomes_the_store(tmp_path):
    (tmp_path / "s.zarr").mkdir()
    ds = sw.sweep(tmp_path / "s.zarr", {"alpha": [30.0, 40.0]}, QUICK, workers=1, processes=False)
    assert ds.status.values.tolist() == [1, 1]


@pytest.mark.slow
def test_unreachable_scheduler_is_refused_quickly_and_no_store_is_made(tmp_path):
    start = time.monotonic()
    with pytest.raises(ValueError) as err:
        sw.sweep(tmp_path / "s.zarr", {"alpha": [30.0, 40.0]}, QUICK, scheduler=f"tcp://127.0.0.1:{_free_port()}")
    assert time.monotonic() - start < 10
    assert str(err.value).startswith("scheduler = 'tcp://127.0.0.1:")
    assert str(err.value).endswith(
        "cannot be reached (no answer within 5 s): allowed the address of a running Dask scheduler, "
        "e.g. tcp://127.0.0.1:8786"
    )
    assert err.value.parameter == "scheduler" and list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="scheduler = 'udp://x:1' is not allowed: unknown scheme 'udp'"):
        sw.sweep(tmp_path / "s.zarr", {"alpha": [30.0, 40.0]}, QUICK, scheduler="udp://x:1")
    assert list(tmp_path.iterdir()) == []


#: The three-point sweep the damaged-store tests break.
GRID3 = {"alpha": [30.0, 45.0, 60.0]}


@pytest.fixture(scope="module")
def intact(tmp_path_factory):
    path = tmp_path_factory.mktemp("intact") / "s.zarr"
    return path, sw.sweep(path, GRID3, QUICK, workers=1, processes=False)


def _damage(path, how):
    """Damage the file at ``path`` as a disk or a person does."""
    data = path.read_bytes()
    if how == "deleted":
        path.unlink()
    elif how == "cut short":
        path.write_bytes(data[: len(data) // 2])
    elif how == "bit flipped":
        path.write_bytes(data[:-3] + bytes([data[-3] ^ 0x10]) + data[-2:])
    else:  # garbled: other bytes of the same length
        path.write_bytes(bytes(np.random.default_rng(27).integers(0, 256, len(data), dtype=np.uint8)))


@pytest.mark.parametrize("how", ["deleted", "cut short", "bit flipped", "garbled"])
@pytest.mark.parametrize("name", ["R_k", "R_k_right", "rotations", "steady", "done", "status", "alpha"])
def test_a_damaged_chunk_is_never_reported_done_its_points_run_again(tmp_path, intact, name, how):
    """A deleted R_k chunk read back as NaN, a cut-short one as whatever memory held: the rerun said
    already_done = 3. Each chunk is now checked (there, CRC-32), and the points that need it are run again."""
    whole, ds = intact
    path = tmp_path / "s.zarr"
    shutil.copytree(whole, path)
    _damage(path / name / "0", how)
    if how != "deleted":  # a missing chunk reads as its fill value; only the sweep, knowing the points, can tell
        with pytest.raises(ValueError) as err:
            sw.open_store(path)
        assert str(err.value).startswith(f"store = '{path}' is damaged: {name} cannot be read (")
        assert str(err.value).endswith("); run the same sweep again to repair it") and err.value.parameter == "store"
    report = {}
    again = sw.sweep(path, GRID3, QUICK, workers=1, processes=False, report=report)
    if name == "alpha":  # a coordinate: known from the sweep, written again, no point touched
        assert report == {"points": 3, "already_done": 3, "computed": 0, "failed": 0, "repaired": 0}
    else:
        assert report == {"points": 3, "already_done": 0, "computed": 3, "failed": 0, "repaired": 3}
    xr.testing.assert_identical(again, ds)
    assert store_files(path) == store_files(whole)


def test_a_damaged_message_runs_the_failed_points_again(tmp_path):
    ds = _fails_to_converge(tmp_path, "f.zarr")
    for how in ("deleted", "bit flipped"):
        path = tmp_path / f"{how}.zarr"
        shutil.copytree(tmp_path / "f.zarr", path)
        _damage(path / "message" / "0", how)
        report = {}
        xr.testing.assert_identical(_fails_to_converge(tmp_path, path.name, report=report), ds)
        assert report == {"points": 3, "already_done": 2, "computed": 0, "failed": 1, "repaired": 1}
        assert store_files(path) == store_files(tmp_path / "f.zarr")


def test_a_damaged_final_surface_runs_its_point_again(tmp_path):
    base = ExperimentParams(dr_mm=1.0, dphi_deg=6.0)
    kwargs = {"fixed": {"alpha": 45.0}, "workers": 1, "processes": False, "profiles": True}
    ds = sw.sweep(tmp_path / "p.zarr", {"rpm": [150.0, 250.0]}, base, **kwargs)
    for chunk, how in (("h_final/1.0", "deleted"), ("h_final/1.0", "cut short"), ("r/0", "bit flipped")):
        path = tmp_path / f"{how}.zarr"
        shutil.copytree(tmp_path / "p.zarr", path)
        _damage(path / chunk, how)
        report = {}
        xr.testing.assert_identical(sw.sweep(path, {"rpm": [150.0, 250.0]}, base, report=report, **kwargs), ds)
        repaired = int(chunk.startswith("h_final"))  # the sites are known from the sweep: no point runs again
        assert report == {"points": 2, "already_done": 2 - repaired, "computed": repaired, "failed": 0,
                          "repaired": repaired}  # fmt: skip
        assert store_files(path) == store_files(tmp_path / "p.zarr")


def test_a_chunk_cut_short_in_a_store_without_checksums_is_found(tmp_path):
    """Stores made before the CRC-32 filter: Blosc's header gives the length a chunk must have."""
    import zarr

    path = tmp_path / "old.zarr"
    ds = sw.sweep(path, GRID3, QUICK, workers=1, processes=False)
    root = zarr.open_group(str(path), mode="r+", zarr_format=2)
    old = root["R_k"]
    values, attrs, compressor = old[...], dict(old.attrs), old.metadata.compressor
    new = root.create_array(
        "R_k", shape=old.shape, chunks=old.chunks, dtype=old.dtype, fill_value=np.nan, filters=None,
        compressors=compressor, overwrite=True,
    )  # fmt: skip
    new[...] = values
    new.attrs.update(attrs)
    zarr.consolidate_metadata(str(path), zarr_format=2)
    report = {}
    xr.testing.assert_identical(sw.sweep(path, GRID3, QUICK, workers=1, processes=False, report=report), ds)
    assert report["already_done"] == 3  # as it was: nothing damaged
    _damage(path / "R_k" / "0", "cut short")
    assert not np.array_equal(sw.open_store(path).R_k.values, ds.R_k.values)  # Blosc says nothing
    xr.testing.assert_identical(sw.sweep(path, GRID3, QUICK, workers=1, processes=False, report=report), ds)
    assert report == {"points": 3, "already_done": 0, "computed": 3, "failed": 0, "repaired": 3}


def test_a_stale_partial_file_of_a_killed_write_is_removed(tmp_path, intact):
    """Zarr writes a chunk to <chunk>.<uuid>.partial and renames it; kill -9 in between leaves the file."""
    whole, ds = intact
    path = tmp_path / "s.zarr"
    shutil.copytree(whole, path)
    (path / "status" / "0.0123abcd.partial").write_bytes(b"half")
    (path / "status" / "0").unlink()  # as if killed before the status of the last batch was in place
    xr.testing.assert_identical(sw.sweep(path, GRID3, QUICK, workers=1, processes=False), ds)
    assert store_files(path) == store_files(whole)


def test_a_signal_that_python_drops_still_stops_the_sweep(capfd, sigint_raises):
    """A handler's exception raised in a garbage-collection callback or a __del__ (distributed has both) is
    printed as 'Exception ignored' and lost: the sweep went on to the end and exited 0 after a Ctrl-C."""

    class Dropper:
        def __del__(self):
            signal.raise_signal(signal.SIGINT)  # handled here, inside __del__: Python drops the exception
            sum(range(10))

    with pytest.raises(KeyboardInterrupt):
        with sw._interruptible() as interrupted:
            Dropper()
            interrupted()  # where the sweep may stop: the signal is handled again
            pytest.fail("the interrupt was lost")
    assert "Exception ignored" not in capfd.readouterr().err
    with sw._interruptible() as interrupted:
        interrupted()  # no signal: nothing happens


LOUD_PLUGIN = """
import logging
from distributed import WorkerPlugin
from sandspin import sweeps as sw

class Loud(WorkerPlugin):
    def setup(self, worker):
        logging.getLogger("distributed.worker").warning("the worker started")

    def teardown(self, worker):  # while it closes, as the heartbeat race does
        logging.getLogger("distributed.worker").error("Failed to communicate with scheduler during heartbeat.")

def setup():
    import ctypes, signal

    death = ctypes.c_int()
    ctypes.CDLL(None).prctl(2, ctypes.byref(death))  # PR_GET_PDEATHSIG
    ignored = [signal.getsignal(sig) is signal.SIG_IGN for sig in (signal.SIGINT, signal.SIGTERM)]
    return (*ignored, death.value)

with sw._client(workers=1) as client:
    client.register_plugin(Loud())
    print(list(client.run(setup).values()))
print("closed")
"""


@pytest.mark.cluster
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers are forked on Linux only")
def test_a_forked_worker_leaves_signals_to_the_sweep_dies_with_it_and_says_nothing_once_closing(tmp_path):
    """A heartbeat in flight when a worker's connections close was logged as a 30-line ERROR after a sweep
    that had finished (at random, more often on a loaded machine): a forked worker keeps what it logs while
    it runs and drops what it logs once it is closing. It ignores SIGINT and SIGTERM (a Ctrl-C reaches the
    whole group: each worker printed its own traceback) and is killed by the system when the sweep dies."""
    out = subprocess.run([sys.executable, "-c", LOUD_PLUGIN], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0 and out.stdout == f"[(True, True, {int(signal.SIGKILL)})]\nclosed\n", out.stderr
    assert "the worker started" in out.stderr
    assert "heartbeat" not in out.stderr and "ERROR" not in out.stderr, out.stderr


def test_a_store_without_status_is_refused(tmp_path):
    import zarr

    path = tmp_path / "old.zarr"
    grid = {"alpha": [40.0, 50.0]}
    sw._empty_store(str(path), sw._spec(grid, QUICK, None, False))
    root = zarr.open_group(str(path), mode="r+", zarr_format=2)
    del root["status"]
    with pytest.raises(ValueError, match="was made by an older sandspin"):
        sw.sweep(path, grid, QUICK, workers=1, processes=False)


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"grid": {"init": "tilt"}}, "init = 'tilt' is not allowed: give a list of distinct values"),
        ({"grid": [("alpha", [1.0])]}, "grid = [('alpha', [1.0])] is not allowed"),
        ({"fixed": [1]}, "fixed = [1] is not allowed"),
        ({"workers": 0}, "workers = 0 is out of range: allowed integer workers >= 1"),
        ({"workers": 1.5}, "workers = 1.5 is not an integer"),
        ({"retry_failed": "yes"}, "retry_failed = 'yes' is not allowed: choose true or false"),
        ({"base": "fast"}, "base = 'fast' is not allowed: give a RunParams or an ExperimentParams"),
    ],
)
def test_bad_arguments_are_refused_before_anything_is_written(tmp_path, kwargs, needle):
    kwargs = {"grid": {"alpha": [30.0, 40.0]}, "base": QUICK, **kwargs}
    with pytest.raises(ValueError) as err:
        sw.sweep(tmp_path / "s.zarr", processes=False, **kwargs)
    assert needle in str(err.value) and "\n" not in str(err.value)
    assert list(tmp_path.iterdir()) == []


def test_a_rules_own_option_is_swept_and_one_of_another_rule_is_refused(tmp_path):
    """``line_map`` lives in the projection's options (issue 28), and a 2D sweep still varies it; the bond-clip
    rule's ``stop_margin_deg`` under the projection rule would be ignored, so it is refused, naming both."""
    from sandspin._validate import ParameterError
    from sandspin.models.surface.projection.options import ProjectionOptions
    from sandspin.params import SurfaceParams

    base = SurfaceParams(dR=0.5, max_rotations=1, kink_rotations=1, dphi_deg=6.0)
    sweep, run = sandspin.sweep, sandspin.run
    ds = sweep(tmp_path / "maps.zarr", {"line_map": ["exact", "paper"]}, base, workers=1, processes=False)
    assert ds.status.values.tolist() == [1, 1] and ds.line_map.values.tolist() == ["exact", "paper"]
    one = {m: run(base.replace(rule_options=ProjectionOptions(m))) for m in ("exact", "paper")}
    assert ds.R_k.values.tolist() == [float(one["exact"].R_k), float(one["paper"].R_k)]
    with pytest.raises(ParameterError, match="stop_margin_deg = 1.0 is not allowed with rule = 'projection'"):
        sweep(tmp_path / "margin.zarr", {"stop_margin_deg": [1.0, 2.0]}, base, workers=1, processes=False)
    with pytest.raises(ParameterError, match="it belongs to the whole surface"):
        sweep(tmp_path / "line.zarr", {"line_map": ["exact", "paper"]}, RunParams(), workers=1, processes=False)
