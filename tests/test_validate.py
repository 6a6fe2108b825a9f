"""The checks behind every message about bad input: ParameterError, its attributes, numbers, integers, choices."""

import json
import math
import pickle

import numpy as np
import pytest

from sandspin._validate import (
    ParameterError,
    check_bool,
    check_choice,
    check_int,
    check_number,
    check_optional_number,
    check_string,
)


def raised(call, *args, **kwargs):
    with pytest.raises(ParameterError) as err:
        call(*args, **kwargs)
    assert isinstance(err.value, ValueError) and "\n" not in str(err.value)
    return err.value


@pytest.mark.parametrize(
    "value,message",
    [
        ("fast", "rpm = 'fast' is not a number: allowed 0 < rpm (rev/min)"),
        ("150", "rpm = '150' is not a number: allowed 0 < rpm (rev/min)"),
        (True, "rpm = True is not a number: allowed 0 < rpm (rev/min)"),
        ([1], "rpm = [1] is not a number: allowed 0 < rpm (rev/min)"),
        (None, "rpm = None is not a number: allowed 0 < rpm (rev/min)"),
        (0, "rpm = 0 is out of range: allowed 0 < rpm (rev/min)"),
        (math.nan, "rpm = nan is out of range: allowed 0 < rpm (rev/min)"),
        (math.inf, "rpm = inf is out of range: allowed 0 < rpm (rev/min)"),
    ],
)
def test_check_number_says_what_is_allowed(value, message):
    err = raised(check_number, "rpm", value, 0.0, math.inf, low_open=True, unit="rev/min")
    assert str(err) == message
    assert (err.parameter, err.allowed) == ("rpm", "0 < rpm (rev/min)")
    json.dumps(err.as_dict())  # NaN, lists and None are plain JSON


def test_check_number_accepts_numbers_of_any_kind():
    assert check_number("x", np.float32(0.5), 0.0, 1.0) == 0.5
    assert type(check_number("x", np.int64(1), 0.0, 1.0)) is float
    assert check_optional_number("x", None, 0.0, 1.0) is None
    assert str(raised(check_number, "phase", "x", -math.inf, math.inf)) == (
        "phase = 'x' is not a number: allowed finite phase"
    )
    assert str(raised(check_number, "alpha", 90, 0.0, 90.0, high_open=True, unit="degrees")) == (
        "alpha = 90 is out of range: allowed 0 <= alpha < 90 (degrees)"
    )


def test_check_int_takes_numpy_integers_and_returns_plain_ints():
    for value in (10, np.int64(10), np.uint8(10), np.int32(10)):
        out = check_int("max_rotations", value, 3)
        assert out == 10 and type(out) is int
    assert check_int("seed", 5, 1, 10) == 5


@pytest.mark.parametrize(
    "value,message",
    [
        (2.5, "max_rotations = 2.5 is not an integer: allowed integer max_rotations >= 3"),
        (10.0, "max_rotations = 10.0 is not an integer: allowed integer max_rotations >= 3"),
        ("10", "max_rotations = '10' is not an integer: allowed integer max_rotations >= 3"),
        (True, "max_rotations = True is not an integer: allowed integer max_rotations >= 3"),
        (np.float64(4), "max_rotations = np.float64(4.0) is not an integer: allowed integer max_rotations >= 3"),
        (2, "max_rotations = 2 is out of range: allowed integer max_rotations >= 3"),
        (np.int64(2), "max_rotations = np.int64(2) is out of range: allowed integer max_rotations >= 3"),
    ],
)
def test_check_int_refuses_what_is_not_an_integer(value, message):
    err = raised(check_int, "max_rotations", value, 3)
    assert str(err) == message
    assert err.as_dict()["allowed"] == "integer max_rotations >= 3"
    json.dumps(err.as_dict())


def test_check_int_with_an_upper_bound():
    assert str(raised(check_int, "seed", 11, 1, 10)) == "seed = 11 is out of range: allowed integer 1 <= seed <= 10"


def test_check_choice_lists_the_choices():
    assert check_choice("init", "tilt", ("tilt", "spin-then-tilt")) == "tilt"
    err = raised(check_choice, "init", "shake", ("tilt", "spin-then-tilt"))
    assert str(err) == "init = 'shake' is not allowed: choose one of tilt, spin-then-tilt"
    assert err.allowed == ["tilt", "spin-then-tilt"] and err.value == "shake"
    assert str(raised(check_choice, "surface", 2, ("level", "cone"))) == (
        "surface = 2 is not allowed: choose one of level, cone"
    )
    raised(check_choice, "surface", np.array(["level", "cone"]), ("level", "cone"))  # no ambiguous truth value
    raised(check_choice, "neighbours", True, (1, 4))  # True is not 1 here


def test_check_bool_and_check_string():
    assert check_bool("until_steady", False) is False
    assert str(raised(check_bool, "until_steady", "yes")) == "until_steady = 'yes' is not allowed: choose true or false"
    assert check_string("name", "up") == "up"
    assert str(raised(check_string, "name", 3)) == "name = 3 is not allowed: give a string"


def test_parameter_error_as_json_and_through_pickle():
    err = ParameterError("x = nan is out of range: allowed 0 <= x", "x", np.float64(math.nan), "0 <= x")
    assert err.as_dict() == {
        "error": "x = nan is out of range: allowed 0 <= x",
        "parameter": "x",
        "value": "nan",  # not a JSON number: its repr
        "allowed": "0 <= x",
    }
    assert ParameterError("m", "x", np.int64(3), "a").value == 3
    assert ParameterError("m", "x", object, "a").value == "<class 'object'>"
    assert ParameterError("m", "x", (1.5, np.int64(2), math.inf, {"a": 1}), "a").value == [1.5, 2, "inf", "{'a': 1}"]
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is ParameterError and back.as_dict() == err.as_dict()
    inner = err.within("segment 2", "segment[2].x")
    assert str(inner) == "segment 2: x = nan is out of range: allowed 0 <= x" and inner.parameter == "segment[2].x"
    assert (inner.value, inner.allowed) == (err.value, err.allowed)
