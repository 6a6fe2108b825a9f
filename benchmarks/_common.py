"""Shared by the benchmark scripts: the machine's description and rewriting one section of docs/performance.md."""

import datetime
import os
import platform
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))  # the slow reference implementations


def machine():
    """CPU model, cores, Python and the date, as one line."""
    model = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            names = [line.split(":", 1)[1].strip() for line in f if line.startswith("model name")]
        model = names[0] if names else model
    except OSError:
        pass
    today = datetime.date.today().isoformat()
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}, {today}"


def write_section(name, text, doc="performance.md"):
    """Replace the text between ``<!-- name:start -->`` and ``<!-- name:end -->`` in ``docs/<doc>``."""
    path = os.path.join(ROOT, "docs", doc)
    with open(path) as f:
        content = f.read()
    start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    pattern = re.compile(re.escape(start) + ".*?" + re.escape(end), re.S)
    if not pattern.search(content):
        raise SystemExit(f"docs/{doc} has no {start} … {end} section")
    content = pattern.sub(lambda _: f"{start}\n{text.rstrip()}\n{end}", content)
    with open(path + ".part", "w") as f:
        f.write(content)
    os.replace(path + ".part", path)
