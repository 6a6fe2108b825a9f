"""One interface (``sandspin.models.base``), two models: the diameter and the whole surface, one driver, one schema."""

import json
import math

import numpy as np
import pytest

from sandspin import protocols
from sandspin.drive import drive
from sandspin.models import Model, model_for
from sandspin.models.diameter import DiameterModel
from sandspin.models.surface.model import RasterModel
from sandspin.models.surface.projection.options import ProjectionOptions
from sandspin.params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams
from sandspin.simulate import run, summary

QUICK_1D = RunParams(alpha=50, R_max=1.5, dR=0.05, dphi_deg=6.0)
QUICK_2D = SurfaceParams(alpha=50, R_max=2.5, dR=0.1, dphi_deg=6.0, max_rotations=4, kink_rotations=2)
BUCKET_1D = ExperimentParams(radius_cm=3.0, dr_mm=1.0, dphi_deg=6.0)
BUCKET_2D = SurfaceExperimentParams(radius_cm=5.25, dr_mm=2.0, dphi_deg=6.0, kink_rotations=2)
ALL = {"1d": QUICK_1D, "2d": QUICK_2D, "1d-cm": BUCKET_1D, "2d-cm": BUCKET_2D}


def _run(params, rotations=4):
    schedule = protocols.tilt_then_spin(50.0, 230.0, rotations) if isinstance(params, ExperimentParams) else None
    return run(params, schedule)


@pytest.mark.parametrize("params", [QUICK_1D, QUICK_2D], ids=["1d", "2d"])
def test_both_models_satisfy_the_one_interface(params):
    model = model_for(params)
    assert isinstance(model, Model)
    assert isinstance(model, DiameterModel if params.dimensions == 1 else RasterModel)
    h = model.initial("level", params.alpha, params.fill)
    mass = h.sum()
    phases = np.radians(90 + 6.0 * np.arange(1, 61))
    model.advance(h, phases, np.full(60, np.radians(params.alpha)), 1.0)
    assert abs(h.sum() - mass) <= 1e-12 * abs(mass)


@pytest.mark.parametrize("name", sorted(ALL))
def test_one_dataset_schema_for_every_model(name):
    """The same names, dims (but for the surface's own) and units in 1D and 2D, dimensionless and in metres."""
    ds = _run(ALL[name])
    space = ("x", "y") if "2d" in name else (("r",) if "cm" in name else ("R",))
    for var in ("R_k", "R_c", "R_c_phi"):
        assert ds[var].dims == () and ds[var].attrs["units"] == "1", var
    assert ds.R_k_history.dims == ("rotation",) and ds.R_k_history.attrs["units"] == "1"
    assert ds.kink_history.attrs["units"] == ("m" if "cm" in name else "1")  # "1": a length in g/ω²
    assert set(ds.h.dims) == {"step", *space} and ds.h.dims[0] == "step"
    for var in ("h_initial", "height_range", "fluid"):
        assert set(ds[var].dims) == set(space), var
    for var in ("phase", "alpha"):
        assert ds[var].dims == ("step",)
    for var in ("segment_rotations", "segment_steady", "segment_alpha"):
        assert ds[var].dims == ("segment",)
    for var in ("kink_segment", "kink_radius", "kink_R", "kink_side", "kink_kind"):
        assert ds[var].dims == ("kink",)
    assert ds.attrs["dimensions"] == (2 if "2d" in name else 1)
    assert ds.attrs["length_unit"] == ("m" if "cm" in name else "g/omega^2")
    assert ds.attrs["total_rotations"] == ds.sizes["rotation"] >= 1
    if "cm" in name:
        assert ds.r_k.attrs["units"] == "m" and "rpm" in ds and "segment_rpm" in ds
        out = summary(ds)
        assert not out["kink_outside_container"]
        assert out["r_k_cm"] == pytest.approx(100 * float(ds.r_k))
        # R_k is r_k in units of g/omega^2 at the final rate
        w2g = float(protocols.omega_squared_over_g(230.0, 9.81))
        assert float(ds.R_k) == pytest.approx(float(ds.r_k) * w2g, rel=1e-12)


def test_a_one_row_strip_without_sideways_motion_is_the_1d_model_through_the_same_driver():
    """The whole-surface model on a strip one cell wide, sideways motion off, the paper's rule along the line,
    gives the diameter's profile at every step of the last rotation, through the same driver."""
    n, dR = 40, 0.025
    line = RunParams(alpha=45, dR=dR, R_max=n * dR, fill=2.0, dphi_deg=3.0)
    strip = SurfaceParams(
        alpha=45,
        dR=dR,
        box=((2 * n + 1) * dR, dR),
        fill=2.0,
        dphi_deg=3.0,
        sideways=False,
        rule_options=ProjectionOptions("paper"),
    )
    schedule = protocols.Schedule([protocols.Segment(5)], alpha=45.0)
    one = drive(line, schedule)
    two = drive(strip, schedule, model=model_for(strip, frames=120))
    assert np.abs(two.h[1, 1:-1] - one.h).max() <= 1e-9
    assert np.abs(two.window.frames[:, 1, 1:-1] - one.window.h).max() <= 1e-9
    assert np.ptp(one.window.h, axis=0).max() > 0.05  # the strip really avalanched


@pytest.mark.parametrize("params", [QUICK_2D, BUCKET_2D], ids=["2d", "2d-cm"])
def test_a_2d_checkpoint_resumes_to_the_same_result(tmp_path, params):
    schedule = (
        protocols.tilt_then_spin(50.0, 230.0, 4)
        if isinstance(params, ExperimentParams)
        else protocols.Schedule([protocols.Segment(4)], alpha=50.0)
    )
    whole = drive(params, schedule)
    path = tmp_path / "run.npz"
    drive(params, schedule, checkpoint=path, every=1, stop_after=2)  # as if killed after two rotations
    assert path.exists()
    rest = drive(params, schedule, checkpoint=path, every=1)
    assert path.exists()  # the finished state: removed by whoever writes the result (sandspin.run)
    again = drive(params, schedule, checkpoint=path)  # nothing left to turn: the same state from the file
    assert np.array_equal(again.h, whole.h) and again.history == whole.history
    assert np.array_equal(rest.h, whole.h)
    assert json.dumps([rest.history, rest.history_extra]) == json.dumps([whole.history, whole.history_extra])
    assert np.isfinite(whole.history).all()  # a kink inside the container: the comparison means something
    for a, b in zip(rest.window.arrays().values(), whole.window.arrays().values(), strict=True):
        np.testing.assert_array_equal(a, b)  # NaN where NaN: the rates of a dimensionless run


def test_a_physical_2d_run_is_the_dimensionless_one_at_the_same_R():
    """In metres at 230 rpm the kink is the dimensionless one's, scaled by g/ω² (the kernel sees R = r ω²/g),
    within one grid spacing. The surfaces themselves part after the first relaxation: one-ulp differences of
    the scaled positions grow into other avalanches (a threshold automaton is chaotic at the grain scale;
    tests/test_surface2d.py checks the scaling of single steps to 1e-12)."""
    w2g = float(protocols.omega_squared_over_g(230.0, 9.81))
    cm = SurfaceExperimentParams(radius_cm=4.0, dr_mm=2.0, dphi_deg=6.0, fill_cm=3.0, kink_rotations=3)
    dimless = SurfaceParams(alpha=50, R_max=0.04 * w2g, dR=0.002 * w2g, dphi_deg=6.0, fill=0.03 * w2g, kink_rotations=3)

    def both(rotations):
        a = drive(cm, protocols.Schedule([protocols.Segment(rotations)], alpha=50.0, rpm=230.0))
        b = drive(dimless, protocols.Schedule([protocols.Segment(rotations)], alpha=50.0))
        return a, b

    a, b = both(8)
    assert np.asarray(a.history[-3:]) * w2g == pytest.approx(b.history[-3:], abs=dimless.dR)


def test_the_2d_kink_window_starts_again_with_each_segment():
    """After an ω change the 2D kink is that of the new rate's rotations only."""
    params = SurfaceExperimentParams(radius_cm=3.0, dr_mm=2.0, dphi_deg=6.0, kink_rotations=3)
    ds = run(params, protocols.omega_steps([200.0, 260.0], alpha=50.0, rotations=4))
    assert ds.sizes["segment"] == 2
    assert ds.attrs["kink_window"] == 3
    assert int(ds.fluid_rotations.max()) <= 3


def test_model_for_refuses_frames_for_the_diameter():
    with pytest.raises(ValueError, match="frames = 5 is not allowed for the 1D model"):
        model_for(QUICK_1D, frames=5)
    assert math.isclose(model_for(QUICK_2D).min_rotations, QUICK_2D.kink_rotations)
