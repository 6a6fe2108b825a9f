"""The rules' registry (``sandspin.models.surface.rules``): a third rule plugs in without touching the package."""

import json
from dataclasses import dataclass, field

import numpy as np
import pytest

import sandspin
from sandspin._validate import ParameterError
from sandspin.models.surface import rules
from sandspin.params import SurfaceParams


@dataclass(frozen=True)
class StillOptions:
    """The test rule's one option: a label it only carries (to show that a rule's options reach the file)."""

    label: str = field(default="still", metadata={"help": "test rule: a label written into the dataset"})

    def check(self, params):
        return self


class StillState:
    """The test rule's state: nothing to keep, nothing for a checkpoint."""

    def arrays(self):
        return {}

    def restore(self, arrays):
        pass

    def check(self, params, grid):
        pass


class Still:
    """A rule that never moves a grain: ``new_state`` and ``advance`` are all a stepping module needs."""

    @staticmethod
    def new_state(params, grid):
        return StillState()

    @staticmethod
    def advance(h, params, grid, phases, alphas, w2g=1.0, frame_steps=(), state=None):
        phases, alphas, w2gs, frame_steps, stats = rules.step_arguments(h, grid, phases, alphas, w2g, frame_steps)
        stats.frames[:] = h
        stats.rounds[:] = 0
        return stats


@pytest.fixture
def still_rule():
    rule = rules.register(rules.SurfaceRule("still", StillOptions, Still, "a test rule that moves nothing"))
    yield rule
    rules.unregister("still")


def test_a_registered_rule_runs_through_sandspin_run_and_is_named_in_the_dataset(still_rule, tmp_path):
    p = SurfaceParams(rule="still", rule_options=StillOptions("mine"), alpha=45, dR=0.25, R_max=1.5, max_rotations=2)
    ds = sandspin.run(p)
    assert ds.attrs["model"] == "a test rule that moves nothing"
    assert ds.attrs["rule"] == "still" and ds.attrs["label"] == "mine"
    # Nothing moved: every kept surface is the level start, so no sand is fluid-like and there is no kink.
    np.testing.assert_array_equal(ds.h.values[-1], ds.h_initial.values)
    assert float(ds.R_k) == 0.0 and int(ds.fluid.sum()) == 0
    assert json.loads(json.dumps(sandspin.summary(ds)))["kink"] == "none"
    # The file reads back into the same parameters, the rule's options included.
    sandspin.save(ds, tmp_path / "still.nc")
    import xarray as xr

    assert SurfaceParams.from_attrs(xr.load_dataset(tmp_path / "still.nc").attrs) == p


def test_the_default_rule_is_the_first_registered_and_a_rule_cannot_be_registered_twice(still_rule):
    assert next(iter(rules.RULES)) == "projection" == SurfaceParams().rule
    with pytest.raises(ValueError, match="rule = 'still' is already registered"):
        rules.register(still_rule)
    with pytest.raises(ValueError, match="built in"):
        rules.unregister("projection")


def test_options_of_another_rule_are_refused_naming_both():
    from sandspin.models.surface.bondclip.options import BondClipOptions

    with pytest.raises(ParameterError, match="give ProjectionOptions with rule = 'projection'") as err:
        SurfaceParams(rule_options=BondClipOptions())
    assert err.value.parameter == "rule_options"
    with pytest.raises(ParameterError, match="rule = 'still' is not allowed: choose one of projection, bond-clip"):
        SurfaceParams(rule="still")


def test_importing_the_parameters_imports_no_rule_kernel():
    """A rule's options are light; its kernels are imported only when a run uses it (``sandspin --help`` stays
    quick)."""
    import subprocess
    import sys

    code = (
        "import sys; from sandspin.params import SurfaceParams; SurfaceParams(rule='bond-clip'); "
        "print(sorted(m for m in sys.modules if m.startswith('sandspin.models') or m == 'numba'))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "numba" not in out and "_kernel" not in out and "bondclip.rule" not in out, out
