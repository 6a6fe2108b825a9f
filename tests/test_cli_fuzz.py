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
        "materials", "reproduce",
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
                    assert set(data) == {"error", "parameter", "value", "allowed"}, (argv, data)

    check()
