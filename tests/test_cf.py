"""Saved runs that other tools read as they are: CF-1.11 metadata, units that UDUNITS (cf-units) and pint
(pint-xarray) both parse, and axes that cf-xarray finds."""

import math

import cf_units
import cf_xarray  # noqa: F401  (registers the .cf accessor)
import numpy as np
import pint_xarray  # noqa: F401  (registers the .pint accessor)
import pytest
import xarray as xr

import sandspin
from sandspin import protocols
from sandspin.params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams

RUNS = {
    "diameter in cm": lambda: sandspin.run(ExperimentParams(dr_mm=1.5, dphi_deg=6), protocols.tilt_then_spin(45, 230)),
    "diameter": lambda: sandspin.run(RunParams(dR=0.05, R_max=1.5, dphi_deg=6)),
    "surface in cm": lambda: sandspin.run(
        SurfaceExperimentParams(dr_mm=3.5, dphi_deg=12, steady_rotations=2), protocols.tilt_then_spin(45, 230)
    ),
    "surface": lambda: sandspin.run(SurfaceParams(dR=0.25, R_max=2, max_rotations=2, dphi_deg=6)),
}


@pytest.fixture(scope="module", params=sorted(RUNS))
def saved(request, tmp_path_factory):
    """A run written to NetCDF and read back, as another program would find it."""
    path = tmp_path_factory.mktemp("cf") / "run.nc"
    RUNS[request.param]().to_netcdf(path)
    with xr.open_dataset(path) as ds:
        yield request.param, ds.load()


def test_conventions_and_every_coordinate_described(saved):
    name, ds = saved
    assert ds.attrs["Conventions"] == "CF-1.11" and "conventions" not in ds.attrs
    assert "frame_convention" in ds.attrs
    for coord in ds.coords:
        assert {"long_name", "units"} <= set(ds[coord].attrs), (name, coord, ds[coord].attrs)


def test_every_unit_parses_in_udunits_and_pint(saved):
    name, ds = saved
    units = {k: v.attrs["units"] for k, v in {**ds.data_vars, **ds.coords}.items() if "units" in v.attrs}
    assert units
    for text in units.values():
        cf_units.Unit(text)  # raises ValueError on a unit UDUNITS does not know
    quantified = ds.pint.quantify()  # raises on a unit pint does not know
    for var in units:
        assert hasattr(quantified[var].data, "units"), (name, var)


def test_a_rate_converts_to_radians_per_second_in_both(saved):
    """rpm is a revolution per minute in both libraries: 230 rpm = 230·2π/60 rad/s."""
    name, ds = saved
    if "rpm" not in ds:
        pytest.skip("a dimensionless run has no rate")
    rpm = ds.rpm.values
    assert cf_units.Unit(ds.rpm.attrs["units"]).convert(rpm, cf_units.Unit("rad/s")) == pytest.approx(
        rpm * 2 * math.pi / 60
    )
    omega = ds.rpm.pint.quantify().pint.to("rad/s").pint.magnitude
    np.testing.assert_allclose(omega, rpm * 2 * math.pi / 60, rtol=1e-12)


def test_cf_xarray_finds_the_surfaces_axes(saved):
    name, ds = saved
    if "x" not in ds.coords:
        pytest.skip("the diameter has one radius, no x and y")
    assert ds.cf["X"].name == "x" and ds.cf["Y"].name == "y"
    assert ds.cf.axes == {"X": ["x"], "Y": ["y"]}


def test_a_sweep_store_describes_its_axes_in_units_both_read(tmp_path):
    from sandspin import sweeps

    grid = {"alpha": [40.0, 50.0], "rpm": [200.0, 250.0]}
    sweeps.sweep(tmp_path / "s.zarr", grid, ExperimentParams(dr_mm=1.5, dphi_deg=6.0), workers=1, processes=False)
    ds = xr.open_zarr(tmp_path / "s.zarr")
    assert ds.alpha.attrs == {"long_name": "tilt", "units": "degree"}
    assert ds.rpm.attrs == {"long_name": "rotation rate", "units": "rpm"}
    for var in ds.variables.values():
        if "units" in var.attrs:
            cf_units.Unit(var.attrs["units"])
    assert ds.pint.quantify().rpm.pint.to("rad/s").pint.magnitude[0] == pytest.approx(200 * math.pi / 30)
