"""Names of earlier versions that issue 28 moved or renamed still work for one release, each with a warning."""

import subprocess
import sys

import pytest

#: old import -> the object it must be now
MOVED = [
    ("sandspin.models.automaton1d", "advance", "sandspin.models.diameter", "advance"),
    ("sandspin.models.automaton2d", "Grid", "sandspin.models.surface.grid", "Grid"),
    ("sandspin.models.automaton2d", "KernelState", "sandspin.models.surface.bondclip.rule", "KernelState"),
    ("sandspin.models.sweeping", "SweepState", "sandspin.models.surface.projection.rule", "SweepState"),
    ("sandspin.models.raster", "RasterModel", "sandspin.models.surface.model", "RasterModel"),
    ("sandspin.claims", "all_claims", "sandspin.measurements", "all_claims"),
]


@pytest.mark.parametrize(("old", "name", "new", "new_name"), MOVED)
def test_an_old_module_path_warns_and_gives_the_new_object(old, name, new, new_name):
    code = (
        "import importlib, warnings\n"
        "with warnings.catch_warnings(record=True) as seen:\n"
        "    warnings.simplefilter('always')\n"
        f"    old = getattr(importlib.import_module({old!r}), {name!r})\n"
        f"new = getattr(importlib.import_module({new!r}), {new_name!r})\n"
        "print(old is new, any(issubclass(w.category, DeprecationWarning) and 'deprecated' in str(w.message)"
        " for w in seen))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["True", "True"]


def test_old_names_inside_modules_warn_and_give_the_new_objects():
    import sandspin.models
    import sandspin.params
    from sandspin.models import Model
    from sandspin.models.diameter import site_radii
    from sandspin.models.surface.grid import Grid
    from sandspin.models.surface.rules import RULES
    from sandspin.params import SurfaceParams

    with pytest.warns(DeprecationWarning, match="sandspin.models.site_radii is deprecated"):
        assert sandspin.models.site_radii is site_radii
    with pytest.warns(DeprecationWarning, match="SurfaceModel is deprecated"):
        assert sandspin.models.SurfaceModel is Model
    with pytest.warns(DeprecationWarning, match="sandspin.params.RULES is deprecated"):
        assert sandspin.params.RULES == tuple(RULES)
    with pytest.warns(DeprecationWarning, match="Grid.dR is deprecated"):
        assert Grid.of(SurfaceParams(dR=0.5)).dR == 0.5
