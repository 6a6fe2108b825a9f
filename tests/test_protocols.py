"""Schedules as data: validation, the values each segment gives, TOML files and the ready-made protocols."""

import json

import numpy as np
import pytest

from sandspin import protocols
from sandspin._validate import ParameterError
from sandspin.protocols import Schedule, Segment


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"rotations": -1}, "rotations = -1 is out of range: allowed 0 < rotations"),
        ({"rotations": 0}, "rotations = 0 is out of range"),
        ({"rotations": float("inf")}, "rotations = inf is out of range"),
        ({"rotations": 2, "rpm": 0}, "rpm = 0 is out of range: allowed 0 < rpm <= 1e+06 (rev/min)"),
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


@pytest.mark.parametrize(
    "text,message,parameter",
    [
        (
            'rpm = "fast"\n[[segment]]\nrotations = 1\n',
            "rpm = 'fast' is not a number: allowed 0 < rpm <= 1e+06 (rev/min)",
            "rpm",
        ),
        ("rpm = 150\nsegment = 5\n", "segment = 5 is not allowed: give one or more [[segment]] tables", "segment"),
        (
            "rpm = 150\n[segment]\nrotations = 1\n",
            "segment = {'rotations': 1} is not allowed: give one or more [[segment]] tables",
            "segment",
        ),
        ("rpm = 150\nsegment = []\n", "segment = [] is not allowed", "segment"),
        (
            "rpm = 150\nsegment = [1]\n",
            "segment 1 = 1 is not allowed: give a table of segment keys (rotations, alpha, rpm, change, until_steady)",
            "segment[1]",
        ),
        (
            "rpm = 150\n[[segment]]\nrotations = [1]\n",
            "segment 1: rotations = [1] is not a number: allowed 0 < rotations (rotations)",
            "segment[1].rotations",
        ),
        (
            'rpm = 150\n[[segment]]\nrotations = "3"\n',
            "segment 1: rotations = '3' is not a number",
            "segment[1].rotations",
        ),
        (
            'rpm = 150\n[[segment]]\nrotations = 1\n[[segment]]\nrotations = 1\nrpm = "up"\n',
            "segment 2: rpm = 'up' is not a number: allowed 0 < rpm <= 1e+06 (rev/min)",
            "segment[2].rpm",
        ),
        (
            'rpm = 150\n[[segment]]\nrotations = 1\nuntil_steady = "yes"\n',
            "segment 1: until_steady = 'yes' is not allowed: choose true or false",
            "segment[1].until_steady",
        ),
        (
            "rpm = 150\n[[segment]]\nrotations = 1\nrpm = 200\nchange = 3\n",
            "segment 1: change = 3 is not allowed: choose one of hold, ramp, jump",
            "segment[1].change",
        ),
        (
            "alpha = true\nrpm = 150\n[[segment]]\nrotations = 1\n",
            "alpha = True is not a number: allowed 0 <= alpha < 90 (degrees)",
            "alpha",
        ),
        ("name = 3\nrpm = 150\n[[segment]]\nrotations = 1\n", "name = 3 is not allowed: give a string", "name"),
        (
            "surface = 2\nrpm = 150\n[[segment]]\nrotations = 1\n",
            "surface = 2 is not allowed: choose one of level, cone",
            "surface",
        ),
        (
            "rpm = 1979-05-27\n[[segment]]\nrotations = 1\n",
            "rpm = datetime.date(1979, 5, 27) is not a number",
            "rpm",
        ),
    ],
)
def test_toml_of_the_wrong_type_gives_one_line_naming_the_parameter(tmp_path, text, message, parameter):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        protocols.read_toml(path)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)
    assert err.value.parameter == parameter
    json.dumps(err.value.as_dict())


def test_invalid_toml_is_one_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("rpm = 150\n[[segment\n")
    with pytest.raises(ValueError) as err:
        protocols.read_toml(path)
    assert "is not valid TOML" in str(err.value) and "\n" not in str(err.value)


def test_schedule_in_python_refuses_wrong_types():
    with pytest.raises(ValueError, match="segments = 5 is not allowed: give a non-empty list of segments"):
        Schedule(5)
    with pytest.raises(ValueError, match="segments = 'abc' is not allowed"):
        Schedule("abc")
    with pytest.raises(ValueError, match=r"alpha = None is not allowed: give the tilt at the start"):
        Schedule([Segment(1)], alpha=None)
    assert Schedule((Segment(1), {"rotations": 2})).segments[1] == Segment(2)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"changes": -1}, "changes = -1 is out of range: allowed integer changes >= 0"),
        ({"changes": 2.5}, "changes = 2.5 is not an integer: allowed integer changes >= 0"),
        ({"low": 300, "high": 150}, "high = 150 is out of range: allowed high >= low = 300 (rev/min)"),
        ({"low": "slow"}, "low = 'slow' is not a number: allowed 0 < low <= 1e+06 (rev/min)"),
        ({"high": 0}, "high = 0 is out of range: allowed 0 < high <= 1e+06 (rev/min)"),
        ({"rng": 2.5}, "rng = 2.5 is not an integer: allowed a numpy.random.Generator or an integer seed rng >= 0"),
        ({"rng": "7"}, "rng = '7' is not an integer"),
        ({"rng": -1}, "rng = -1 is out of range: allowed a numpy.random.Generator or an integer seed rng >= 0"),
        ({"rng": None}, "rng = None is not an integer"),
        ({"rpm_to": "x"}, "rpm_to = 'x' is not a number: allowed 0 < rpm_to <= 1e+06 (rev/min)"),
        ({"rotations": 0}, "rotations = 0 is out of range: allowed 0 < rotations (rotations)"),
        ({"alpha": 95}, "alpha = 95 is out of range: allowed 0 <= alpha < 90 (degrees)"),
    ],
)
def test_random_omega_refuses_bad_options(kwargs, message):
    with pytest.raises(ParameterError) as err:
        protocols.omega_random(**kwargs)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_random_omega_takes_numpy_integers_and_no_changes():
    assert protocols.omega_random(np.int64(4), changes=np.int64(5)) == protocols.omega_random(4, changes=5)
    assert len(protocols.omega_random(changes=0).segments) == 1


@pytest.mark.parametrize(
    "name,options,message",
    [
        ("omega-up", {"rpm_from": "x"}, "rpm_from = 'x' is not a number: allowed 0 < rpm_from <= 1e+06 (rev/min)"),
        ("omega-down", {"rpm_to": -5}, "rpm_to = -5 is out of range"),
        ("alpha-jump", {"alpha_to": 90}, "alpha_to = 90 is out of range: allowed 0 <= alpha_to < 90 (degrees)"),
        ("alpha-jump", {"rotations": "many"}, "rotations = 'many' is not a number"),
        ("spin-then-tilt", {"tilt_rotations": -1}, "tilt_rotations = -1 is out of range: allowed 0 <= tilt_rotations"),
        ("omega-random", {"changes": -1}, "changes = -1 is out of range"),
        ("omega-random", {"seed": 1}, "seed is not allowed for protocol 'omega-random': allowed rng, rpm_to"),
        ("tilt-then-spin", {"alpha_to": 50}, "alpha_to is not allowed for protocol 'tilt-then-spin'"),
        (3, {}, "protocol = 3 is not allowed: choose one of tilt-then-spin"),
    ],
)
def test_ready_made_names_the_bad_option(name, options, message):
    with pytest.raises(ParameterError) as err:
        protocols.ready_made(name, **options)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_omega_steps_refuses_bad_rates():
    with pytest.raises(ValueError, match=r"rpms\[1\] = 'x' is not a number"):
        protocols.omega_steps([150, "x"])
    with pytest.raises(ValueError, match="rpms = 150 is not allowed: give a list of rates"):
        protocols.omega_steps(150)
    with pytest.raises(ValueError, match=r"rpms = \[\] is not allowed"):
        protocols.omega_steps([])


def test_a_schedule_shows_itself_in_a_notebook_as_an_escaped_table():
    from html.parser import HTMLParser

    class Cells(HTMLParser):
        def __init__(self):
            super().__init__()
            self.cells, self.tags = [], []

        def handle_starttag(self, tag, attrs):
            self.tags.append(tag)

        def handle_data(self, data):
            self.cells.append(data)

    schedule = protocols.omega_steps([150.0, 250.0, 200.0], 45.0, name="<b>steps</b>")
    parser = Cells()
    parser.feed(schedule._repr_html_())
    assert "b" not in parser.tags and parser.tags.count("tr") == 1 + len(schedule.segments)
    assert "schedule '<b>steps</b>': from alpha = 45 deg, 150 rpm, a level surface" in parser.cells
    assert parser.cells[parser.cells.index("3") + 1 : parser.cells.index("3") + 6] == [
        "60.0",
        "—",
        "200.0",
        "jump",
        "yes",
    ]
