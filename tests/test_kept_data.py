"""The tables the docs show are those their scripts build from the kept data (``benchmarks/``, ``docs/data/``)."""

import importlib
import json
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _benchmark(name):
    """The module of ``benchmarks/<name>.py``."""
    sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(os.path.join(ROOT, "benchmarks"))


def _section(doc, name):
    text = _benchmark("_common").read_section(name, doc)
    assert text is not None, f"docs/{doc} has no section {name}"
    return text


def test_the_dem_tables_of_the_validation_page_are_those_of_the_kept_run_summaries():
    """Every file of docs/data/dem/ is a run's summary, and each DEM table of docs/validation.md is the one
    ``benchmarks/dem_validation_table.py`` prints from them."""
    script = _benchmark("dem_validation_table")
    tables = script.tables(script.kept_summaries())
    assert len(tables) == 5  # with the kink against the material's angles (docs/data/dem_angles.json)
    for name, text in tables.items():
        assert _section("validation.md", name) == text.rstrip(), name


@pytest.mark.parametrize(
    "script, section, doc",
    [
        ("kernel_sweep", "kernel-sweep", "performance.md"),
        ("kink_law", "kink-law", "performance.md"),
        ("two_angle_claims", "two-angle-claims", "model.md"),
    ],
)
def test_a_benchmarks_table_in_the_docs_is_the_one_its_kept_json_gives(script, section, doc):
    """The scripts that keep their measurements in docs/data/ rebuild their table from them (``--table``)."""
    module = _benchmark(script)
    with open(module.DATA) as f:
        assert _section(doc, section) == module.table(json.load(f)).rstrip()
