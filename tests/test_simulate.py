"""``sandspin.run``, ``summary`` and ``save``: the dataset of a run, its steady state and its keywords."""

import numpy as np
import pytest
import xarray as xr

import sandspin
from sandspin import RunParams, run


@pytest.fixture(scope="module")
def runs_at_45():
    return {init: run(alpha=45.0, init=init) for init in ("tilt", "spin-then-tilt")}


def test_dataset_contents_and_netcdf_round_trip(tmp_path, runs_at_45):
    ds = runs_at_45["tilt"]
    assert ds.h.dims == ("step", "R") and ds.h.sizes["step"] == 600 and ds.h.sizes["R"] == 801
    for name in ("phase", "alpha", "fluid", "R_k", "R_c", "h_end", "kink_radius", "kink_kind"):
        assert name in ds
    for key in ("alpha", "theta_f", "dR", "R_max", "dphi_deg", "beta", "backward", "init", "sandspin_version"):
        assert key in ds.attrs
    assert ds.attrs["sandspin_version"] == sandspin.__version__
    path = tmp_path / "run.nc"
    sandspin.save(ds, path)
    back = xr.load_dataset(path)
    xr.testing.assert_identical(back, ds)
    assert RunParams.from_attrs(back.attrs) == RunParams(alpha=45.0)
    assert list(tmp_path.iterdir()) == [path]


def test_steady_state_reports_rotations():
    ds = run(alpha=45.0)
    assert ds.attrs["rotations"] == ds.R_k_history.size
    assert ds.attrs["rotations"] < RunParams().max_rotations
    history = ds.R_k_history.values
    assert np.ptp(history[-3:]) <= ds.attrs["dR"]


def test_fill_level_does_not_change_the_kink():
    assert float(run(alpha=50.0, fill=4.0).R_k) == float(run(alpha=50.0, fill=-3.0).R_k)


def test_run_accepts_keyword_changes():
    ds = run(RunParams(alpha=40.0), theta_f=30.0, R_max=2.0)
    assert ds.attrs["theta_f"] == 30.0 and ds.attrs["alpha"] == 40.0 and float(ds.R.max()) == 2.0
