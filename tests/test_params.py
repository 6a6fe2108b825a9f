"""Bad input gets one clear message naming the parameter, its value and the allowed range."""

import json
import math

import numpy as np
import pytest

from sandspin import RunParams
from sandspin.dem.params import DEMRun
from sandspin.params import ExperimentParams, SurfaceExperimentParams, SurfaceParams


@pytest.mark.parametrize(
    "changes,message",
    [
        ({"alpha": 90.0}, "alpha = 90.0 is out of range: allowed 0 <= alpha < 90 (degrees)"),
        ({"alpha": -1.0}, "alpha = -1.0 is out of range"),
        ({"theta_f": 0.0}, "theta_f = 0.0 is out of range: allowed 0 < theta_f < 90 (degrees)"),
        ({"theta_f": 90.0}, "theta_f = 90.0 is out of range"),
        ({"dR": 0.0}, "dR = 0.0 is out of range: allowed 0 < dR"),
        ({"dR": math.nan}, "dR = nan is out of range"),
        ({"dR": math.inf}, "dR = inf is out of range"),
        ({"dphi_deg": 0.0}, "dphi_deg = 0.0 is out of range"),
        ({"dphi_deg": -0.6}, "dphi_deg = -0.6 is out of range"),
        ({"R_max": 0.005}, "R_max = 0.005 is out of range: allowed 0.01 <= R_max"),
        ({"init": "shake"}, "init = 'shake' is not allowed: choose one of tilt, spin-then-tilt"),
        ({"beta": "full"}, "beta = 'full' is not allowed: choose one of radial, eq6"),
        ({"backward": "x"}, "backward = 'x' is not allowed"),
        ({"max_rotations": 0}, "max_rotations = 0 is out of range"),
        ({"alpha": "steep"}, "alpha = 'steep' is not a number"),
    ],
)
def test_bad_input_message(changes, message):
    with pytest.raises(ValueError) as err:
        RunParams(**changes)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_grid_and_steps():
    p = RunParams()
    assert p.n == 400 and p.n_sites == 801 and p.steps_per_rotation == 600
    assert RunParams(R_max=0.01).n_sites == 3  # the smallest container: two bonds
    assert p.replace(alpha=60).alpha == 60 and p.alpha == 45


def test_numpy_integers_are_integers():
    p = RunParams(max_rotations=np.int64(10), min_rotations=np.int32(3), tilt_rotations=np.uint8(5))
    assert (p.max_rotations, p.min_rotations, p.tilt_rotations) == (10, 3, 5)
    assert all(type(x) is int for x in (p.max_rotations, p.min_rotations, p.tilt_rotations, p.max_sweeps))
    json.dumps(p.as_attrs())  # a sweep stores them as JSON


@pytest.mark.parametrize(
    "changes,message",
    [
        ({"max_rotations": 2.5}, "max_rotations = 2.5 is not an integer: allowed integer max_rotations >= 1"),
        ({"max_rotations": "10"}, "max_rotations = '10' is not an integer"),
        ({"max_sweeps": True}, "max_sweeps = True is not an integer: allowed integer max_sweeps >= 1"),
        ({"alpha": "45"}, "alpha = '45' is not a number: allowed 0 <= alpha < 90 (degrees)"),
        ({"theta_f": None}, "theta_f = None is not a number: allowed 0 < theta_f < 90 (degrees)"),
    ],
)
def test_wrong_types_say_what_is_allowed(changes, message):
    with pytest.raises(ValueError) as err:
        RunParams(**changes)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_dem_run_integers():
    run = DEMRun(grains=np.int64(500), rotations=np.int64(2), seed=np.int32(7))
    assert all(type(x) is int for x in (run.grains, run.rotations, run.seed, run.snapshots_per_rotation))
    with pytest.raises(ValueError, match="grains = 500.0 is not an integer: allowed integer grains >= 50"):
        DEMRun(grains=500.0)
    # LAMMPS's Marsaglia generator refuses seeds past 9e8 (the diameters use seed + 1): refused here, not there
    with pytest.raises(ValueError, match="seed = 900000000 is out of range: allowed integer 1 <= seed <= 899999999"):
        DEMRun(seed=900_000_000)
    with pytest.raises(ValueError, match="material = 'sand' is not allowed: give a DEMMaterial"):
        DEMRun(material="sand")


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"theta_f": 95.0}, "theta_f = 95.0 is out of range: allowed 0 < theta_f < 90 (degrees)"),
        ({"theta_f": 0}, "theta_f = 0 is out of range"),
        ({"theta_f": "steep"}, "theta_f = 'steep' is not a number"),
        ({"also": [30.0, 95.0]}, "also_theta_f = 95.0 is out of range: allowed 0 < also_theta_f < 90 (degrees)"),
        ({"also": 30.0}, "also_theta_f = 30.0 is not allowed: give a list of angles"),
        ({"theta_f_err": -1.0}, "theta_f_err = -1.0 is out of range"),
        ({"theta_f": 30.0, "theta_f_err": 30.0}, "theta_f_err = 30.0 is out of range: allowed 0 <= theta_f_err < 30"),
        ({"ranks": 0}, "ranks = 0 is out of range: allowed integer ranks >= 1"),
        ({"checkpoint_every": 1.5}, "checkpoint_every = 1.5 is not an integer"),
        ({"run": "big"}, "run = 'big' is not allowed: give a DEMRun"),
    ],
)
def test_dem_experiment_is_checked_before_lammps_starts(tmp_path, monkeypatch, kwargs, message):
    from sandspin.dem import compare

    def no_lammps(*args, **kwargs):
        raise AssertionError("LAMMPS was started")

    monkeypatch.setattr(compare, "run_bucket", no_lammps)
    kwargs = {"run": DEMRun(), "folder": tmp_path / "out", "theta_f": 30.0, **kwargs}
    with pytest.raises(ValueError) as err:
        compare.dem_experiment(**kwargs)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)
    assert list(tmp_path.iterdir()) == []


def test_dem_experiment_refuses_a_file_as_its_folder(tmp_path):
    from sandspin.dem import compare

    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="folder = '.*f' is not a folder"):
        compare.dem_experiment(DEMRun(), tmp_path / "f", 30.0)


@pytest.mark.parametrize("cls", [RunParams, ExperimentParams, SurfaceParams, SurfaceExperimentParams])
def test_parameters_show_themselves_in_a_notebook_with_units(cls):
    """One row per parameter, each with its value, unit and help from the field's own metadata."""
    from dataclasses import fields

    page = cls()._repr_html_()
    rows = page.split("<tr>")[2:]  # after the header's
    names = [f.name for f in fields(cls) if f.init]
    assert [r.split("</td>")[0].removeprefix("<td>") for r in rows] == names
    row = rows[names.index("dphi_deg")]
    assert f"<td>{cls().dphi_deg}</td><td>degrees</td><td>rotation per step</td>" in row
