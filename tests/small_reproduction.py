"""The small reproduction the report tests and the fault tests share: every figure and claim of
``sandspin reproduce`` on coarse grids (a minute or two on two cores)."""

from sandspin.params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams
from sandspin.reproduce import reproduce


def reproduce_small(folder):
    """Write the small reproduction into ``folder`` (:func:`sandspin.reproduce.reproduce`'s result)."""
    surface = SurfaceParams(dR=0.25, R_max=2.0, max_rotations=2, dphi_deg=6.0)
    return reproduce(
        folder,
        RunParams(R_max=1.5, dR=0.05, dphi_deg=6.0),
        ExperimentParams(dr_mm=1.5, dphi_deg=6.0),
        alphas=[0, 30, 35, 45, 60],
        rpms=[200, 250, 300],
        surface=surface,
        shapes=surface.replace(dR=0.35),
        surface_experiment=SurfaceExperimentParams(dr_mm=3.5, dphi_deg=12.0, steady_rotations=2),
        surface_rpms=[200, 225, 250],  # 3.5 mm is too coarse for 275 rpm; the fit needs 3 kinks inside
    )
