"""Faults of a sweep: Ctrl-C, SIGTERM and kill -9 at random moments. Nothing finished is lost, the command
says one line, no lock or temporary file stands in the way, and the rerun ends with the store an
uninterrupted sweep makes.

The sweep's damaged stores are in test_sweeps.py; the faults of a single run in test_faults.py.
"""

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from sandspin import sweeps as sw

#: 60 points of the paper's defaults on two workers: a few seconds, long enough to stop it in the middle.
GRID = ["--alpha", "30:90:2", "--init", "tilt,spin-then-tilt", "--workers", "2"]
POINTS = 60
INTERRUPTED = "sandspin sweep: interrupted; resume with the same command\n"


def sandspin(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "sandspin", *args], cwd=cwd, capture_output=True, text=True, timeout=600
    )


def store_files(path):
    """Every file of a store with its bytes."""
    out = {}
    for folder, _, names in os.walk(path):
        for name in names:
            with open(os.path.join(folder, name), "rb") as f:
                out[os.path.relpath(os.path.join(folder, name), path)] = f.read()
    return out


def finished(store):
    """The finished points of ``store`` and their results (``None``: no store yet)."""
    try:
        ds = sw.open_store(store)
    except Exception:  # not made yet
        return None
    done = ds.status.values == sw.FINISHED
    return done, {name: ds[name].values[done] for name in ("R_k", "R_k_left", "R_k_right", "rotations", "steady")}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The store of GRID run to its end in one go, and how long the command took."""
    folder = tmp_path_factory.mktemp("whole")
    begun = time.monotonic()
    out = sandspin("sweep", *GRID, "--store", "whole.zarr", "--json", cwd=folder)
    assert out.returncode == 0, out.stderr
    assert out.stderr == "" and json.loads(out.stdout)["computed"] == POINTS
    return folder / "whole.zarr", time.monotonic() - begun


def start(store):
    # A session of its own, as a shell gives a command: a signal to the group reaches the workers too.
    return subprocess.Popen(
        [sys.executable, "-m", "sandspin", "sweep", *GRID, "--store", str(store)],
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def running(group):
    """The pids of the live (not zombie) processes of process group ``group``."""
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        with contextlib.suppress(OSError):
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()  # after "pid (name)": state, ppid, pgrp, …
            if int(fields[2]) == group and fields[0] != "Z":
                out.append(int(pid))
    return out


def wait_for_points(proc, store, at_least):
    """Poll the store until ``at_least`` points are finished (or the sweep has ended)."""
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        got = finished(store)
        if got is not None and got[0].sum() >= at_least:
            return
        time.sleep(0.02)


def rerun_and_compare(store, before, uninterrupted):
    """Run the same sweep again: the points finished ``before`` are kept as they were, the rest computed, and
    the store is the uninterrupted one, file for file."""
    whole, _ = uninterrupted
    out = sandspin("sweep", *GRID, "--store", str(store), "--json", cwd=store.parent)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""
    report = json.loads(out.stdout)
    done_before = 0 if before is None else int(before[0].sum())
    assert report["already_done"] == done_before and report["repaired"] == 0
    assert report["computed"] + report["already_done"] == POINTS == report["points"]
    if before is not None:
        after = finished(store)
        assert after[0][before[0]].all()  # every point finished before is still finished…
        for name, values in before[1].items():  # …with the same values
            np.testing.assert_array_equal(sw.open_store(store)[name].values[before[0]], values)
    xr.testing.assert_identical(sw.open_store(store), sw.open_store(whole))
    assert store_files(store) == store_files(whole)
    assert not os.path.exists(f"{store}.lock")
    return report


@pytest.mark.slow
@pytest.mark.parametrize(
    "signum,code,group",
    [(signal.SIGINT, 130, True), (signal.SIGTERM, 143, False), (signal.SIGTERM, 143, True)],
    ids=["SIGINT-to-the-group", "SIGTERM", "SIGTERM-to-the-group"],
)
def test_a_signal_mid_sweep_says_one_line_and_the_rerun_completes_it(tmp_path, uninterrupted, signum, code, group):
    """Ctrl-C in a terminal reaches the sweep and its workers (the whole group); ``kill`` the sweep alone.
    Either way: one line on standard error, no traceback of Dask's shutdown, no lock left."""
    store = tmp_path / "s.zarr"
    proc = start(store)
    wait_for_points(proc, store, at_least=1)
    assert proc.poll() is None, "the sweep ended before the signal"
    if group:
        os.killpg(proc.pid, signum)
    else:
        proc.send_signal(signum)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert err == INTERRUPTED, err
    assert out == ""
    assert not running(proc.pid)  # its workers are gone with it
    before = finished(store)
    assert 1 <= before[0].sum() < POINTS
    assert not [name for name in store_files(store) if name.endswith(".partial")]
    rerun_and_compare(store, before, uninterrupted)


#: Moments of kill -9 per test, drawn (seeded): by the clock over the first half of a whole sweep's time
#: (starting the cluster, making the store, the first batches), and after a drawn number of finished points.
KILLS = 5


@pytest.mark.slow
@pytest.mark.parametrize("group", [True, False], ids=["with-its-workers", "alone"])
def test_kill_9_at_random_moments_loses_nothing_finished(tmp_path, uninterrupted, group):
    """kill -9 the sweep (with its workers, or alone as the OOM killer might) at KILLS moments. Each time
    every point finished before the kill is still there with the same values after the rerun, and the store
    is the uninterrupted one. Killed alone, the sweep takes its workers with it: a kill while they started
    left some alive for good, idle, holding the pipes of whatever ran the sweep."""
    _, duration = uninterrupted
    rng = random.Random(27 + group)
    reports = []
    for i in range(KILLS):
        store = tmp_path / f"kill{i}" / "s.zarr"
        store.parent.mkdir()
        proc = start(store)
        begun = time.monotonic()
        if i % 2 == 0:
            delay = rng.uniform(0.0, 0.5 * duration)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=delay)
            moment = f"{delay:.2f} s"
        else:
            points, extra = rng.randrange(1, POINTS), rng.uniform(0.0, 0.2)
            wait_for_points(proc, store, points)
            time.sleep(extra)
            moment = f"{points} points + {extra:.2f} s ({time.monotonic() - begun:.2f} s)"
        with contextlib.suppress(ProcessLookupError):
            if group:
                os.killpg(proc.pid, signal.SIGKILL)
            else:
                proc.kill()
        proc.communicate(timeout=120)  # its workers hold its pipes: this returns once they are gone too
        deadline = time.monotonic() + 30
        while running(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not running(proc.pid), f"workers outlived the sweep killed at {moment}"
        before = finished(store)
        reports.append((moment, proc.returncode, None if before is None else int(before[0].sum())))
        rerun_and_compare(store, before, uninterrupted)
    print("kill -9 (moment, exit code, points finished before):", reports)
    assert any(code == -signal.SIGKILL and done and done < POINTS for _, code, done in reports), reports
