"""Every subcommand's argument list, fuzzed: exit code 0, 1 or 2, never a traceback, nothing written on exit 2.

The work itself is stubbed at the boundary where validation ends (the driver,
the Dask client, LAMMPS): the stub fails like a model that did not converge
(exit 1), so every argument list reaches as far as a real one would without
spending minutes on a run. What is fuzzed is what a person can type.
"""

import contextlib
import io
import json
import os
import tempfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sandspin import cli

EXAMPLES = 200


class _Stubbed(RuntimeError):
    pass


def _stub(*args, **kwargs):
    raise _Stubbed("stub: the work is not run in this test")


@pytest.fixture
def stubbed(monkeypatch):
    monkeypatch.setattr("sandspin.simulate.drive", _stub)
    monkeypatch.setattr("sandspin.drive.drive", _stub)  # the tracers' drive (sandspin paths)
    monkeypatch.setattr("sandspin.sweeps._client", _stub)
    monkeypatch.setattr("sandspin.dem.bucket.run_script", _stub)
    monkeypatch.setattr("sandspin.dem.repose.run_script", _stub)


def _commands():
    """``{"run": [its option strings], …, "dem run": […]}`` from the parser itself."""
    out = {}

    def walk(parser, prefix):
        for action in parser._actions:
            if action.__class__.__name__ == "_SubParsersAction":
                for name, sub in action.choices.items():
                    walk(sub, [*prefix, name])
        if prefix:
            out[" ".join(prefix)] = [s for a in parser._actions for s in a.option_strings if s not in ("-h",)]

    walk(cli.build_parser(), [])
    return {k: v for k, v in out.items() if k != "dem"}


COMMANDS = _commands()
WORDS = [
    "tilt", "spin-then-tilt", "1d", "2d", "sand", "silica-gel", "sugar", "glass", "omega-up", "omega-random",
    "alpha-jump", "radial", "eq6", "front", "x.nc", "out", "s.zarr", "/no/such/dir/x.nc", "0:90:30", "40,50",
    "2.5", "", "nan", "-inf", "1e308", "p.toml", "tcp://127.0.0.1:1", "1", "2", "3", "5",
]  # fmt: skip
VALUES = st.one_of(
    st.integers(-3, 400).map(str),
    st.floats(allow_nan=True, allow_infinity=True, width=32).map(lambda x: f"{x:g}"),
    st.sampled_from(WORDS),
)


def _argv(command):
    options = st.sampled_from(COMMANDS[command])
    token = st.one_of(options, VALUES)
    return st.lists(token, max_size=8).map(lambda rest: [*command.split(), *rest])


def _call(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def test_the_fuzzed_commands_are_every_subcommand():
    assert set(COMMANDS) >= {
        "critical-radius", "run", "run2d", "figure", "hysteresis", "sweep", "dem run", "dem repose",
        "materials", "reproduce", "paths", "export",
    }  # fmt: skip


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_fuzzed_arguments_exit_0_1_or_2_without_traceback_or_files(stubbed, command):
    @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
    @given(_argv(command))
    def check(argv):
        here = os.getcwd()
        with tempfile.TemporaryDirectory() as folder:
            os.chdir(folder)
            try:
                code, out, err = _call(argv)
            finally:
                os.chdir(here)
            assert code in (0, 1, 2), (argv, code, err)
            assert "Traceback" not in err, (argv, err)
            if code == 2:
                assert os.listdir(folder) == [], (argv, os.listdir(folder))
                assert len(err.strip().splitlines()) == 1, (argv, err)
                if "--json" in argv:
                    data = json.loads(out)
                    assert "error" in data and set(data) <= {"error", "parameter", "value", "allowed"}, (argv, data)
                    assert data.get("parameter", "x") not in ("", "None", None), (argv, data)

    check()


#: The parameters that set how much a run asks for, with values from the reasonable to the absurd.
SIZES = {
    "--dR": ["1e-9", "1e-6", "1e-4", "0.05", "1"],
    "--R-max": ["0.5", "4", "1e6", "1e308"],
    "--dphi-deg": ["1e-6", "0.001", "6", "90"],
    "--rotations": ["1", "3", "100000", "1000000000"],
    "--dr-mm": ["1e-6", "0.01", "1"],
    "--radius-cm": ["1", "1e9", "1e300"],
    "--rpm": ["1", "230", "1e6", "1e308"],
}


@pytest.fixture
def small_limit(monkeypatch):
    """The memory limit in force, and small: what passes it allocates little before the stub."""
    monkeypatch.setenv("SANDSPIN_MAX_MEMORY", str(64 * 2**20))


@pytest.mark.parametrize("command", ["run", "run2d"])
def test_fuzzed_sizes_are_refused_or_fit_the_limit(stubbed, small_limit, command):
    """Every combination of the size parameters ends in a refusal naming one of them (exit 2, one line), or
    reaches the work within the limit (the stub's exit 1): never a MemoryError, an overflow or a traceback."""
    pairs = st.sampled_from(sorted(SIZES)).flatmap(lambda flag: st.tuples(st.just(flag), st.sampled_from(SIZES[flag])))
    size_names = {flag.lstrip("-").replace("-", "_") for flag in SIZES} | {"max_rotations", "rotations", "box"}

    @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
    @given(st.lists(pairs, min_size=1, max_size=4, unique_by=lambda p: p[0]))
    def check(options):
        argv = [command, *(token for pair in options for token in pair), "--json"]
        if command == "run2d":
            argv = [a for a in argv if a != "--json"] + ["--json"]
        code, out, err = _call(argv)
        assert code in (1, 2), (argv, code, err)
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, (argv, err)
        data = json.loads(out)
        if code == 2:
            assert data.get("parameter") in size_names | {"model", "out"} or "is not allowed here" in data["error"], (
                argv,
                data,
            )
        else:
            assert "stub" in data["error"], (argv, data)

    check()
