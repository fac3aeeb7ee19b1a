#!/usr/bin/env bash
# The page's browser tests: builds dist/ (web/build.sh), then runs
# tests/*.test.mjs with node's test runner; they serve dist/ locally, drive
# Debian's Chromium through playwright-core and compare the canvas with the
# `prism` command line built by `cargo test --workspace`. Then the SIMD128
# kernel's agreement test.
set -euo pipefail
cd "$(dirname "$0")"
if [ ! -d node_modules ]; then
  npm ci --no-audit --no-fund
fi
./build.sh
node --test tests/page.test.mjs

# The SIMD128 kernel's agreement with the portable one, run as WebAssembly
# (wasm32-wasip1, +simd128) under Node's WASI.
CARGO_TARGET_WASM32_WASIP1_RUNNER="node $PWD/tests/wasi-run.mjs" \
CARGO_TARGET_WASM32_WASIP1_RUSTFLAGS="-C target-feature=+simd128" \
  cargo test --manifest-path ../Cargo.toml -p prism-core --target wasm32-wasip1 --lib simd128
