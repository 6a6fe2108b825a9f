"""Each model declares its outputs once (``sandspin.models.outputs``), and every reader follows the declaration."""

import numpy as np
import pytest

from sandspin import protocols
from sandspin.models.base import model_class
from sandspin.models.outputs import LENGTH, SPACE, Output, variables
from sandspin.params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams
from sandspin.simulate import kink_outside_container, run, summary

QUICK = {
    "1d": RunParams(alpha=50, R_max=1.5, dR=0.05, dphi_deg=6.0),
    "2d": SurfaceParams(alpha=50, R_max=2.5, dR=0.1, dphi_deg=6.0, max_rotations=3, kink_rotations=2),
    "1d-cm": ExperimentParams(radius_cm=3.0, dr_mm=1.0, dphi_deg=6.0),
    "2d-cm": SurfaceExperimentParams(radius_cm=5.25, dr_mm=2.0, dphi_deg=6.0, kink_rotations=2),
}


@pytest.fixture(scope="module", params=sorted(QUICK))
def dataset(request):
    params = QUICK[request.param]
    physical = isinstance(params, ExperimentParams)
    return params, physical, run(params, protocols.tilt_then_spin(50.0, 230.0, 3) if physical else None)


def test_every_declared_output_is_in_the_dataset_with_its_dims_and_attributes(dataset):
    params, physical, ds = dataset
    model = model_class(params)
    space = ("r",) if physical else ("R",)
    for o in model.OUTPUTS:
        if not o.in_run(physical):
            assert o.name not in ds, o.name
            continue
        dims = tuple(d for dim in o.dims for d in (space if dim == SPACE else (dim,)))
        assert ds[o.name].dims == dims, o.name
        assert ds[o.name].attrs["long_name"].split(" of the last")[0] in o.long_name, o.name
        assert ds[o.name].attrs.get("units") == o.attrs(physical).get("units"), o.name


def test_the_summary_carries_what_the_model_marks_and_the_outside_test_reads_its_kink_radii(dataset):
    params, physical, ds = dataset
    model = model_class(params)
    out = summary(ds)
    assert out["model"] == model.key
    for o in model.OUTPUTS:
        if o.summary and o.in_run(physical):
            key = f"{o.name}_cm" if o.units == "m" else o.name
            expected = float(ds[o.name]) * (100.0 if o.units == "m" else 1.0)
            assert out[key] == (None if np.isnan(expected) else pytest.approx(expected, rel=1e-15)), key
    radii = [float(ds[o.name]) for o in model.OUTPUTS if o.kink]
    assert radii and kink_outside_container(ds) == any(np.isnan(radii))


def test_values_and_declaration_must_agree():
    outputs = (Output("a", (SPACE,), "a length", LENGTH), Output("b", (), "only in metres", "m", physical=True))
    data = variables(outputs, {"a": np.zeros(3)}, physical=False, space=("R",))
    assert data["a"][0] == ("R",) and data["a"][2] == {"long_name": "a length", "units": "1"}
    with pytest.raises(AssertionError, match=r"not given \['b'\]"):
        variables(outputs, {"a": np.zeros(3)}, physical=True, space=("r",))
    with pytest.raises(AssertionError, match=r"given but not declared \['c'\]"):
        variables(outputs, {"a": np.zeros(3), "c": 1.0}, physical=False)
