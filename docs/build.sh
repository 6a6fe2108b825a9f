#!/usr/bin/env bash
# Build the documentation site and run the tutorial notebook, from the repository root:
#
#     docs/build.sh            # sphinx-build -W (warnings are errors), then pytest --nbmake
#
# Needs the docs extra: pip install -e ".[docs]". The site is docs/_build/html/index.html.
# Both steps run even if the first fails; the exit status is non-zero if either failed.
set -u
cd "$(dirname "$0")/.."
export MPLBACKEND=Agg

status=0
echo "== sphinx-build -W -b html docs docs/_build/html"
time sphinx-build -W --keep-going -b html docs docs/_build/html || status=1
echo "== pytest --nbmake examples/tutorial.ipynb"
time pytest --nbmake examples/tutorial.ipynb -p no:cacheprovider || status=1
exit "$status"
