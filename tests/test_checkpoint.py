"""A long run checkpointed, killed and resumed gives the same result to the bit."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import sandspin
from sandspin.drive import checkpoint_history, drive
from sandspin.params import ExperimentParams, RunParams
from sandspin.protocols import Schedule, Segment, for_params, omega_up

LONG = "rpm = 230\nalpha = 45\n[[segment]]\nrotations = 900\n"


def sandspin_cli(*args):
    return [sys.executable, "-m", "sandspin", *args]


def test_resumed_drive_equals_uninterrupted_across_segments(tmp_path):
    """Stopped inside the second segment of ω raised, resumed from the file: every array the same."""
    e = ExperimentParams(dr_mm=0.6)
    whole = sandspin.run(e, omega_up())
    path = tmp_path / "up.npz"
    first = whole.attrs["total_rotations"] - 2  # inside the last segment
    drive(e, omega_up(), checkpoint=path, every=1, stop_after=first)
    assert path.exists()
    resumed = sandspin.run(e, omega_up(), checkpoint=path, checkpoint_every=1)
    xr.testing.assert_identical(resumed, whole)
    assert path.exists()  # without out, the finished state stays: the result is only in memory
    again = sandspin.run(e, omega_up(), checkpoint=path, out=tmp_path / "up.nc")
    xr.testing.assert_identical(again, whole)
    assert not path.exists() and (tmp_path / "up.nc").exists()  # removed once the result was on disk


def test_a_checkpoint_tells_the_kink_of_every_rotation_so_far(tmp_path):
    """Read from the file alone, in physical units: the first rotations of the whole run's R_k_history (ω²/g
    from each rotation's rate, across a change of rate)."""
    e = ExperimentParams(dr_mm=0.6)
    whole = sandspin.run(e, omega_up())
    path = tmp_path / "up.npz"
    first = whole.attrs["total_rotations"] - 2  # into the second segment: two rates
    drive(e, omega_up(), checkpoint=path, every=1, stop_after=first)
    so_far = checkpoint_history(path, e, omega_up())
    np.testing.assert_array_equal(so_far, whole.R_k_history.values[:first])
    with pytest.raises(ValueError, match="belongs to another run"):
        checkpoint_history(path, e, omega_up(rpm_to=260))


def test_checkpoint_of_another_run_is_refused(tmp_path):
    p = RunParams(alpha=50, R_max=2.0, dR=0.05, dphi_deg=6.0)
    path = tmp_path / "a.npz"
    drive(p, for_params(p), checkpoint=path, every=1, stop_after=1)
    with pytest.raises(ValueError, match="belongs to another run"):
        sandspin.run(p.replace(alpha=60), checkpoint=path)
    other = Schedule([Segment(3)], alpha=50)
    with pytest.raises(ValueError, match="belongs to another run"):
        sandspin.run(p, other, checkpoint=path)


def test_unreadable_checkpoint_is_refused(tmp_path):
    path = tmp_path / "bad.npz"
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="is not a whole checkpoint"):
        sandspin.run(RunParams(alpha=50, R_max=2.0, dR=0.05, dphi_deg=6.0), checkpoint=path)


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_file(tmp_path):
    """kill -9 in the middle of a 900-rotation run; the same command again finishes it."""
    (tmp_path / "long.toml").write_text(LONG)
    args = ["run", "--protocol", "long.toml", "--checkpoint", "c.npz", "--checkpoint-every", "25"]
    subprocess.run(sandspin_cli(*args[:3], "--out", "whole.nc"), cwd=tmp_path, check=True)
    proc = subprocess.Popen(sandspin_cli(*args, "--out", "resumed.nc"), cwd=tmp_path)
    deadline = time.monotonic() + 60
    while not (tmp_path / "c.npz").exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL and (tmp_path / "c.npz").exists()
    assert not (tmp_path / "resumed.nc").exists()
    with np.load(tmp_path / "c.npz") as saved:
        assert 0 < int(saved["h"].size)
    out = subprocess.run(sandspin_cli(*args, "--out", "resumed.nc"), cwd=tmp_path, capture_output=True)
    assert out.returncode == 0, out.stderr
    xr.testing.assert_identical(xr.load_dataset(tmp_path / "resumed.nc"), xr.load_dataset(tmp_path / "whole.nc"))
    assert not (tmp_path / "c.npz").exists()
