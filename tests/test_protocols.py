"""Schedules as data: validation, the values each segment gives, TOML files and the ready-made protocols."""

import numpy as np
import pytest

from sandspin import protocols
from sandspin.protocols import Schedule, Segment


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"rotations": -1}, "rotations = -1 is out of range: allowed 0 < rotations"),
        ({"rotations": 0}, "rotations = 0 is out of range"),
        ({"rotations": float("inf")}, "rotations = inf is out of range"),
        ({"rotations": 2, "rpm": 0}, "rpm = 0 is out of range: allowed 0 < rpm (rev/min)"),
        ({"rotations": 2, "rpm": -100}, "rpm = -100 is out of range"),
        ({"rotations": 2, "alpha": 90}, "alpha = 90 is out of range: allowed 0 <= alpha < 90 (degrees)"),
        ({"rotations": 2, "change": "wobble", "rpm": 3}, "change = 'wobble' is not allowed: choose one of hold, ramp"),
        ({"rotations": 2, "change": "hold", "rpm": 3}, "change = 'hold' is not allowed with a target"),
        ({"rotations": 2, "change": "ramp"}, "change = 'ramp' needs a target"),
        ({"rotations": 2, "alpha": 50, "change": "ramp", "until_steady": True}, "not allowed for a ramp"),
        ({"rotations": 2, "until_steady": "yes"}, "until_steady = 'yes' is not allowed"),
    ],
)
def test_bad_segment(kwargs, message):
    with pytest.raises(ValueError) as err:
        Segment(**kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"segments": []}, "segments = [] is not allowed"),
        ({"segments": [{"rotations": 1, "rpm": 200}]}, "segment 1: rpm is not allowed in a dimensionless schedule"),
        ({"segments": [{"rotations": 1}, {"rotation": 1}], "rpm": 100}, "segment 2: unknown key 'rotation'"),
        ({"segments": [{"rpm": 100}], "rpm": 100}, "segment 1: rotations is missing"),
        ({"segments": [{"rotations": 1}], "rpm": 0}, "rpm = 0 is out of range"),
        ({"segments": [{"rotations": 1}], "surface": "wavy"}, "surface = 'wavy' is not allowed"),
    ],
)
def test_bad_schedule(kwargs, message):
    with pytest.raises(ValueError) as err:
        Schedule(**kwargs)
    assert message in str(err.value)


def test_ramp_reaches_its_target_on_the_last_step_and_jump_on_the_first():
    ramp = Segment(rotations=2, alpha=60.0, rpm=300.0, change="ramp")
    alpha, rpm = ramp.values(40.0, 100.0, ramp.steps(10))
    assert alpha.size == 20
    np.testing.assert_allclose(alpha, 40.0 + 20.0 * np.arange(1, 21) / 20)
    assert rpm[-1] == 300.0 and rpm[0] == pytest.approx(110.0)
    jump = Segment(rotations=0.5, rpm=250.0)
    alpha, rpm = jump.values(45.0, 150.0, jump.steps(10))
    assert jump.change == "jump" and alpha.tolist() == [45.0] * 5 and rpm.tolist() == [250.0] * 5
    hold = Segment(rotations=1.0)
    alpha, rpm = hold.values(45.0, None, 3)  # a dimensionless schedule has no rate
    assert alpha.tolist() == [45.0] * 3 and np.isnan(rpm).all()


def test_toml_file_gives_the_same_schedule(tmp_path):
    path = tmp_path / "up.toml"
    path.write_text(
        'name = "up"\nalpha = 45\nrpm = 150\n\n[[segment]]\nrotations = 30\nuntil_steady = true\n\n'
        "[[segment]]\nrotations = 30\nrpm = 250\nuntil_steady = true\n"
    )
    assert protocols.read_toml(path) == protocols.omega_steps([150, 250], alpha=45, rotations=30, name="up")
    assert protocols.from_dict(protocols.read_toml(path).as_dict()) == protocols.read_toml(path)


@pytest.mark.parametrize(
    "text,message",
    [
        ("rpm = 150\n[[segment]]\nrotations = -2\n", "segment 1: rotations = -2 is out of range"),
        ("rpm = 150\n[[segment\n", "is not valid TOML"),
        ("rpm = 150\nspeed = 3\n[[segment]]\nrotations = 1\n", "unknown key 'speed' in the protocol"),
        ("rpm = 150\n", "segment is missing"),
    ],
)
def test_bad_toml(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        protocols.read_toml(path)


def test_missing_toml_file(tmp_path):
    with pytest.raises(ValueError, match="cannot be read"):
        protocols.read_toml(tmp_path / "none.toml")


def test_ready_made_protocols_describe_the_paper():
    up = protocols.ready_made("omega-up")
    assert (up.rpm, up.segments[1].rpm, up.final_rpm()) == (150.0, 250.0, 250.0)
    down = protocols.ready_made("omega-down")
    assert (down.rpm, down.final_rpm()) == (250.0, 150.0)
    jump = protocols.ready_made("alpha-jump")
    assert (jump.alpha, jump.segments[1].alpha, jump.segments[1].change) == (40.0, 65.0, "jump")
    spin = protocols.spin_then_tilt(alpha=45, rpm=200, tilt_rotations=10)
    assert spin.surface == "cone" and spin.alpha == 0.0 and spin.segments[1].change == "ramp"
    assert all(s.until_steady for s in up.segments)


def test_random_omega_is_seeded_and_ends_at_the_final_rate():
    a = protocols.omega_random(np.random.default_rng(4), rpm_to=210.0, changes=5)
    b = protocols.omega_random(4, rpm_to=210.0, changes=5)
    assert a == b and a.final_rpm() == 210.0 and len(a.segments) == 6
    rates = [a.rpm] + [s.rpm for s in a.segments[1:-1]]
    assert all(150.0 <= x <= 300.0 for x in rates) and len(set(rates)) == 5
    assert protocols.omega_random(5, changes=5) != a


def test_ready_made_refuses_options_it_does_not_take():
    with pytest.raises(ValueError, match="rpm_from is not allowed for protocol 'alpha-jump'"):
        protocols.ready_made("alpha-jump", rpm_from=100)
    with pytest.raises(ValueError, match="protocol = 'spin' is not allowed"):
        protocols.ready_made("spin")


def test_omega_squared_over_g():
    assert protocols.omega_squared_over_g(60.0, 9.81) == pytest.approx((2 * np.pi) ** 2 / 9.81)
