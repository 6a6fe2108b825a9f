"""Shared by the benchmark scripts: the machine's description and rewriting one section of docs/performance.md."""

import datetime
import os
import platform
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PERFORMANCE_MD = os.path.join(ROOT, "docs", "performance.md")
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


def write_section(name, text):
    """Replace the text between ``<!-- name:start -->`` and ``<!-- name:end -->`` in docs/performance.md."""
    with open(PERFORMANCE_MD) as f:
        doc = f.read()
    start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    pattern = re.compile(re.escape(start) + ".*?" + re.escape(end), re.S)
    if not pattern.search(doc):
        raise SystemExit(f"docs/performance.md has no {start} … {end} section")
    doc = pattern.sub(lambda _: f"{start}\n{text.rstrip()}\n{end}", doc)
    tmp = PERFORMANCE_MD + ".part"
    with open(tmp, "w") as f:
        f.write(doc)
    os.replace(tmp, PERFORMANCE_MD)
