"""The tables the docs show are those their scripts build from the kept data (``benchmarks/``, ``docs/data/``)."""

import importlib
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _benchmark(name):
    """The module of ``benchmarks/<name>.py``."""
    sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(os.path.join(ROOT, "benchmarks"))


def _section(doc, name):
    with open(os.path.join(ROOT, "docs", doc)) as f:
        found = re.search(f"<!-- {name}:start -->\n(.*?)\n<!-- {name}:end -->", f.read(), re.S)
    assert found, f"docs/{doc} has no section {name}"
    return found.group(1)


def test_the_dem_tables_of_the_validation_page_are_those_of_the_kept_run_summaries():
    """Every file of docs/data/dem/ is a run's summary, and each DEM table of docs/validation.md is the one
    ``benchmarks/dem_validation_table.py`` prints from them."""
    script = _benchmark("dem_validation_table")
    tables = script.tables(script.kept_summaries())
    assert len(tables) == 4
    for name, text in tables.items():
        assert _section("validation.md", name) == text.rstrip(), name
