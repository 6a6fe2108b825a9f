"""Shared by the benchmark scripts: the machine's description and rewriting one section of docs/performance.md."""

import datetime
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))  # the slow reference implementations

from sandspin.report import machine as described_machine  # noqa: E402  (one description, also the report's)


def machine():
    """CPU model, cores, Python and the date, as one line."""
    return f"{described_machine()}, {datetime.date.today().isoformat()}"


def _section_pattern(name):
    """The section ``name`` of a doc: ``<!-- name:start -->``, its text on the lines between, ``<!-- name:end -->``."""
    return re.compile(f"(<!-- {re.escape(name)}:start -->)\n?(.*?)\n?(<!-- {re.escape(name)}:end -->)", re.S)


def read_section(name, doc="performance.md"):
    """The text of section ``name`` in ``docs/<doc>`` (what :func:`write_section` wrote there), or None."""
    with open(os.path.join(ROOT, "docs", doc)) as f:
        found = _section_pattern(name).search(f.read())
    return found.group(2) if found else None


def write_section(name, text, doc="performance.md"):
    """Replace the text between ``<!-- name:start -->`` and ``<!-- name:end -->`` in ``docs/<doc>``."""
    path = os.path.join(ROOT, "docs", doc)
    with open(path) as f:
        content = f.read()
    pattern = _section_pattern(name)
    if not pattern.search(content):
        raise SystemExit(f"docs/{doc} has no <!-- {name}:start --> … <!-- {name}:end --> section")
    content = pattern.sub(lambda m: f"{m.group(1)}\n{text.rstrip()}\n{m.group(3)}", content)
    with open(path + ".part", "w") as f:
        f.write(content)
    os.replace(path + ".part", path)


def save_json(path, data):
    """Write ``data`` to ``path`` whole or not at all."""
    with open(path + ".part", "w") as f:
        json.dump(data, f, indent=1)
    os.replace(path + ".part", path)


def table_asked(path, table):
    """With ``--table`` on the command line, print ``table`` of the JSON at ``path`` and return True."""
    if "--table" not in sys.argv:
        return False
    with open(path) as f:
        print(table(json.load(f)))
    return True


def study(path, measure, table, section, doc="performance.md"):
    """A study's main: with ``--table``, print ``table`` of the JSON kept at ``path``; else ``measure()``, keep its
    JSON at ``path``, write its table into ``docs/<doc>``'s ``section`` and print it."""
    if table_asked(path, table):
        return
    data = measure()
    save_json(path, data)
    text = table(data)
    write_section(section, text, doc=doc)
    print(text)
