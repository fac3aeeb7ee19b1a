#!/usr/bin/env bash
# The page's browser tests: builds dist/ (web/build.sh), then runs
# tests/*.test.mjs with node's test runner; they serve dist/ locally, drive
# Debian's Chromium through playwright-core and compare the canvas with the
# `prism` command line built by `cargo test --workspace`.
set -euo pipefail
cd "$(dirname "$0")"
if [ ! -d node_modules ]; then
  npm ci --no-audit --no-fund
fi
./build.sh
node --test --test-concurrency=1 tests/
