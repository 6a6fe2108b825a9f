"""The command line's run parameters come from the fields' metadata: one declaration, every command's flags."""

import contextlib
import io
import json
from dataclasses import dataclass, field, fields

import pytest

from sandspin import cli, protocols
from sandspin.models.surface.rules import SurfaceRule, register, unregister
from sandspin.params import (
    RUN_CLASSES,
    ExperimentParams,
    RunParams,
    SurfaceExperimentParams,
    SurfaceParams,
    material_angles,
    params_class,
)
from sandspin.params.metadata import parameters


def _call(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def _help(*command):
    code, out, _ = _call(*command, "--help")
    assert code == 0
    return " ".join(out.split())  # argparse wraps lines


def test_every_user_facing_field_declares_its_help():
    table = parameters()
    for cls in RUN_CLASSES:
        for f in fields(cls):
            if f.name != "rule_options":  # the rule's options come one by one, each with its own metadata
                assert f.name in table, (cls.__name__, f.name)
    assert {"line_map", "stop_margin_deg"} <= set(table)


@pytest.mark.parametrize(
    "argv,flag",
    [
        (["run", "--radius", "3"], "--radius"),  # was read as --radius-cm
        (["run", "--rot", "3"], "--rot"),
        (["sweep", "--alph", "40,50", "--store", "s.zarr"], "--alph"),
        (["dem", "run", "--out", "d", "--snapshots", "3"], "--snapshots"),
    ],
)
def test_abbreviated_options_are_refused(tmp_path, monkeypatch, argv, flag):
    monkeypatch.chdir(tmp_path)
    code, out, err = _call(*argv, "--json")
    assert code == 2 and len(err.strip().splitlines()) == 1 and flag in err, err
    assert json.loads(out)["parameter"] == flag.lstrip("-").replace("-", "_")
    assert list(tmp_path.iterdir()) == []


def test_sweep_help_lists_every_parameter_a_sweep_takes():
    text = _help("sweep")
    assert "start:stop:step" in text and "a,b,c" in text and "one value" in text
    for param in parameters().values():
        if param.rule is None and "metavar" not in param.metadata:
            assert f"{param.flag} VALUES" in text, param.name
            assert " ".join(param.help_text().split()) in text, param.name
    assert "--rpm VALUES" in text


def test_run_help_has_every_flag_of_the_metadata_with_its_help():
    text = _help("run")
    for param in parameters().values():
        if param.metadata.get("sweep_only"):
            assert param.flag + " " not in text, param.name
        else:
            assert param.flag in text and " ".join(param.help_text().split()) in text, param.name
    assert "(default 0.01; 2D 0.05)" in text  # dR: the defaults of every class that declares it


def test_where_a_parameter_belongs_comes_from_the_class_that_declares_it():
    table = parameters()
    assert table["dR"].dimensionless_only and not table["dR"].physical_only
    assert table["radius_cm"].physical_only and table["box"].surface_only
    assert not table["alpha"].dimensionless_only  # a physical run takes it in its schedule
    assert table["line_map"].surface_only and table["line_map"].rule == "projection"
    assert table["max_rotations"].flags == ("--rotations", "--max-rotations")


def test_a_newly_registered_rule_gets_flags_for_its_options():
    @dataclass(frozen=True)
    class WobbleOptions:
        wobble: float = field(default=0.5, metadata={"help": "2D wobble rule: how much it wobbles"})

        def check(self, params):
            return self

    register(SurfaceRule("wobble", WobbleOptions, "sandspin.models.surface.projection.rule", "a test rule"))
    try:
        assert "2D wobble rule: how much it wobbles (default 0.5)" in _help("run")
        args = cli.build_parser().parse_args(["run", "--model", "2d", "--rule", "wobble", "--wobble", "0.25"])
        assert cli._run_params(args).rule_options == WobbleOptions(0.25)
        code, _, err = _call("run", "--model", "2d", "--wobble", "0.25")
        assert code == 2 and "--wobble is not allowed here: it is an option of another rule than 'projection'" in err
        code, _, err = _call("run", "--wobble", "0.25")
        assert code == 2 and "--wobble is not allowed here: it belongs to the whole surface" in err
    finally:
        unregister("wobble")
    assert "--wobble" not in _help("run")


def test_params_class():
    assert params_class(False, "1d") is RunParams and params_class(True, 1) is ExperimentParams
    assert params_class(False, 2) is SurfaceParams and params_class(True, "2d") is SurfaceExperimentParams
    with pytest.raises(ValueError, match="model = '3d' is not allowed"):
        params_class(False, "3d")


def test_material_angles():
    assert material_angles("sand") == {"theta_f": 34.0, "theta_start": 34.0, "theta_stop": 34.0}
    with pytest.raises(ValueError, match="theta_f is required for material 'sugar'"):
        material_angles("sugar")


def test_preparation_is_the_schedule_of_every_caller():
    for init in ("tilt", "spin-then-tilt"):
        params = RunParams(alpha=50, init=init, max_rotations=7, tilt_rotations=3)
        assert protocols.for_params(params) == protocols.preparation(50.0, None, init, 3, 7)
    assert protocols.preparation(rpm=230) == protocols.tilt_then_spin(45.0, 230, 60)
    with pytest.raises(ValueError, match="init = 'shake' is not allowed"):
        protocols.preparation(init="shake")
