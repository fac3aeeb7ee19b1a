#!/usr/bin/env bash
# Installs what ./test.sh needs and a fresh machine lacks: Python's venv,
# Debian's Chromium (the browser tests), Node with npm and the page's npm
# packages, the wasm targets and wasm-bindgen-cli at Cargo.lock's version.
# Each step is skipped when its tool is already there; a failed step stops
# with a message (apt-get needs root).
set -euo pipefail
cd "$(dirname "$0")/.."

if ! python3 -m venv --help >/dev/null 2>&1; then
  echo "test-deps: python3 with venv is needed for the Python package's tests; installing" >&2
  apt-get update -qq && apt-get install -y -qq python3 python3-venv python3-pip
fi
if [ ! -x /usr/bin/chromium ]; then
  echo "test-deps: Chromium is needed for the grade report's browser test; installing" >&2
  apt-get update -qq && apt-get install -y -qq chromium
  if [ ! -x /usr/bin/chromium ]; then
    echo "test-deps: could not install chromium (apt-get install chromium)" >&2
    exit 1
  fi
fi

# The page's browser tests (web/test.sh, run by ./test.sh): the wasm
# targets (the page's; WASI for the SIMD128 kernel's test), wasm-bindgen-cli at the wasm-bindgen version of Cargo.lock,
# Debian's Chromium, Node with npm, and the page's npm packages.
rustup target add wasm32-unknown-unknown wasm32-wasip1
wasm_bindgen=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"$/\1/p')
if [ -z "$wasm_bindgen" ]; then
  echo "test-deps: no wasm-bindgen version in Cargo.lock" >&2
  exit 1
fi
if [ "$(wasm-bindgen --version 2>/dev/null)" != "wasm-bindgen $wasm_bindgen" ]; then
  # Not --locked: the CLI's own lock file names crate versions the
  # registry here may not have yet.
  # Only the `wasm-bindgen` binary, without the TLS stack (its test
  # runner downloads browser drivers; this project does not use it).
  cargo install wasm-bindgen-cli --version "$wasm_bindgen" --no-default-features --bin wasm-bindgen
fi
if [ ! -x /usr/bin/chromium ] || ! command -v npm >/dev/null 2>&1; then
  apt-get update -qq && apt-get install -y -qq chromium nodejs npm
fi
[ -d web/node_modules ] || (cd web && npm ci --no-audit --no-fund)
