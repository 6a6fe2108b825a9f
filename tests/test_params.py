"""Bad input gets one clear message naming the parameter, its value and the allowed range."""

import math

import pytest

from sandspin import RunParams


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
