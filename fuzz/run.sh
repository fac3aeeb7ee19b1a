#!/usr/bin/env bash
# Seeds the corpora from ../shared (or $PRISM_SHARED) and runs every fuzz
# target for SECONDS seconds each (default 20): `fuzz/run.sh 300`, or
# `fuzz/run.sh 60 ply obj` for some targets. Needs the nightly toolchain
# and cargo-fuzz. The corpora live in fuzz/corpus/ (not committed); crash
# inputs land in fuzz/artifacts/<target>/ and the run fails.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-20}"
shift || true
all=(detect ray_a1 ray_a2 ray_b ray_c ray_d nff obj ply diagnostics texture render)
targets=("${@:-${all[@]}}")
shared="${PRISM_SHARED:-../../shared}"
[ -d "$shared/scenes" ] || { echo "fuzz: no scenes at $shared" >&2; exit 1; }

# Seeds: every corpus file of a target's kind, at most 64 KiB each, and
# the target's own small seeds in seeds/<target>/ (committed).
seed() {
  local target=$1; shift
  mkdir -p "corpus/$target"
  if [ -d "seeds/$target" ]; then cp seeds/"$target"/* "corpus/$target/"; fi
  find "$shared/scenes" "$shared/models" -type f \( "$@" \) -size -64k -print0 |
    while IFS= read -r -d '' f; do
      cp "$f" "corpus/$target/seed-$(printf '%s' "$f" | md5sum | cut -c1-12)"
    done
}
dict_of() {
  case $1 in
    ray_*|render|detect) echo dict/ray.dict ;;
    nff) echo dict/nff.dict ;;
    obj) echo dict/obj.dict ;;
    ply) echo dict/ply.dict ;;
    *) echo "" ;;
  esac
}
for t in "${targets[@]}"; do
  case $t in
    ray_*) seed "$t" -name '*.ray' ;;
    nff) seed "$t" -name '*.nff' ;;
    obj) seed "$t" -name '*.obj' -o -name '*.mtl' ;;
    ply) seed "$t" -name '*.ply' ;;
    texture) seed "$t" -name '*.bmp' -o -name '*.ppm' -o -name '*.tga' -o -name '*.png' -o -name '*.jpg' ;;
    *) seed "$t" -name '*.ray' -o -name '*.nff' -o -name '*.obj' -o -name '*.ply' ;;
  esac
  dict=$(dict_of "$t")
  # Whole images decode at a few executions a second under the sanitizer;
  # texture inputs are cut to 8 KiB, headers and first rows, and the small
  # committed seeds keep every format's structure within that.
  max_len=65536
  [ "$t" = texture ] && max_len=8192
  # The timeout is wall time: a fuzzer at the lowest priority beside a
  # build can get no CPU for seconds, and inputs that run in a fraction of
  # a second alone were reported at 10 s. A hang still ends the run.
  echo "== fuzz $t for ${seconds}s"
  rc=0
  cargo +nightly fuzz run "$t" "corpus/$t" -- \
    -max_total_time="$seconds" -max_len="$max_len" -timeout=30 -rss_limit_mb=2048 \
    -print_final_stats=1 ${dict:+-dict=$dict} >"corpus/$t.log" 2>&1 || rc=$?
  grep -E '^#[0-9]+ *(INITED|DONE)|stat::number_of_executed_units|SUMMARY|Test unit written' "corpus/$t.log" || true
  [ "$rc" -eq 0 ] || { tail -n 40 "corpus/$t.log" >&2; echo "fuzz: $t failed (fuzz/corpus/$t.log)" >&2; exit 1; }
done
