#!/usr/bin/env bash
# Builds the static page into web/dist/: the WebAssembly module (prism-web,
# release, SIMD128 on), its wasm-bindgen glue, the bundled JavaScript, and
# the bundled examples copied from ../shared beside the repository.
# Needs: the wasm32-unknown-unknown target, wasm-bindgen-cli at the
# wasm-bindgen version of Cargo.lock, and `npm ci` done in web/.
set -euo pipefail
cd "$(dirname "$0")"
root=$(cd .. && pwd)
shared=${PRISM_SHARED:-$root/../shared}
target=${CARGO_TARGET_DIR:-$root/target}
dist=dist

if [ ! -d "$shared/scenes" ]; then
  echo "build: $shared (scenes, models) is missing; set PRISM_SHARED" >&2
  exit 1
fi

# Debug info only makes the module larger; SIMD128 is in every browser
# since 2021 and lets LLVM vectorise the portable kernels' lane loops.
CARGO_PROFILE_RELEASE_DEBUG=0 \
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="-C target-feature=+simd128" \
  cargo build --release --target wasm32-unknown-unknown -p prism-web --manifest-path "$root/Cargo.toml"

rm -rf "$dist"
mkdir -p "$dist/pkg" "$dist/examples"
wasm-bindgen --target web --no-typescript --out-dir "$dist/pkg" \
  "$target/wasm32-unknown-unknown/release/prism_web.wasm"

npx esbuild src/main.js --bundle --minify --format=esm --outfile="$dist/main.js"
cp src/worker.js "$dist/worker.js"
cp src/index.html src/style.css "$dist/"

# The examples: name|scene|companion files (relative to the scene's folder).
copy_example() {
  local dir=$1 src=$2
  shift 2
  mkdir -p "$dist/examples/$dir"
  for f in "$@"; do
    mkdir -p "$dist/examples/$dir/$(dirname "$f")"
    cp "$src/$f" "$dist/examples/$dir/$f"
  done
}
spd=$shared/scenes/spd/nff
copy_example spd "$spd" balls.nff rings.nff teapot.nff gears.nff
copy_example course "$shared/scenes/public/fayetality__Computer-Graphics-Assignment-2" \
  test.ray sphere.ray square.ray
copy_example bunny "$shared/models/bunny" bun_zipper.ply
cp examples.json "$dist/examples/index.json"
echo "build: $(du -sh "$dist" | cut -f1) in $dist"
