#!/usr/bin/env bash
# Runs every test: the cargo workspace's, then the Python package's against
# a wheel built from this checkout into a virtual environment under target/,
# then the web page's in headless Chromium (web/test.sh).
set -euo pipefail
cd "$(dirname "$0")"

# What a fresh machine lacks (each step skipped when present).
scripts/test-deps.sh

cargo test --workspace

venv=target/py-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet numpy pytest "dask[distributed]" nbclient nbformat ipykernel
"$venv/bin/pip" install --quiet --force-reinstall --no-deps ./crates/prism-py
# The tests compare with the command line's output: it was built by cargo test.
"$venv/bin/python" -m pytest -q crates/prism-py/tests

# prism grade's report in a real browser: Debian's Chromium (.ci/run
# installs it), driven by Playwright's Python client; no browser download.
"$venv/bin/pip" install --quiet playwright
"$venv/bin/python" -m pytest -q crates/prism-diff/tests/browser
# The page's tests compare with the same command line (web/test.sh).
web/test.sh
