#!/usr/bin/env python3
"""Races the BVH builds of two prism-raycast binaries on the peers' meshes,
A and B alternating in every round, and prints per mesh and thread count the
median build time of each, the median of the per-round ratios A / B (> 1: B
builds faster) and the ratio of the fastest rounds. It also checks that both
trace the same hits (a build change that moves a split shows up there).

    cargo build --release -p prism-bench && cp target/release/prism-raycast /tmp/raycast-old
    # ... change the build ...
    cargo build --release -p prism-bench
    python3 bench/ab_build.py --a /tmp/raycast-old --b target/release/prism-raycast --rounds 9

The meshes come from the peers' `gen_meshes.py` (run here when missing).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# PRISM_PEERS: where shared/peers is when the checkout is not beside it (a worktree).
PEERS = os.environ.get("PRISM_PEERS", os.path.join(ROOT, "..", "shared", "peers"))
sys.path.insert(0, PEERS)
import common  # noqa: E402  (the peers' scene table: mesh, camera)


def run(binary, sc, threads):
    """{threads: (build seconds, hits)} from one process, every thread count."""
    cam = [str(x) for x in (*sc["eye"], *sc["look"], *sc["up"], sc["vhalf"])]
    out = subprocess.run([binary, sc["path"], "64", "48", *cam,
                          "--threads", ",".join(map(str, threads)),
                          "--sets", "primary", "--repeats", "1"],
                         capture_output=True, text=True, check=True).stdout
    rows = [json.loads(l) for l in out.splitlines() if l.startswith("{")]
    return {r["threads"]: (r["build_s"], r["hits"], r["tsum"]) for r in rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", required=True, help="the old prism-raycast")
    ap.add_argument("--b", required=True, help="the new prism-raycast")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--meshes", nargs="+", default=list(common.SCENES))
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    args = ap.parse_args()
    for m in args.meshes:
        if not os.path.exists(common.scene(m)["path"]):
            subprocess.run([sys.executable, os.path.join(PEERS, "gen_meshes.py")], check=True)
    print("| mesh | threads | A build s | B build s | A / B (median of pairs) | fastest / fastest |")
    print("|---|---|---|---|---|---|")
    for m in args.meshes:
        sc = common.scene(m)
        times = {"A": {t: [] for t in args.threads}, "B": {t: [] for t in args.threads}}
        traced = {}
        for r in range(args.rounds):
            pair = [("A", args.a), ("B", args.b)]
            for side, binary in pair if r % 2 == 0 else pair[::-1]:
                for t, (build, hits, tsum) in run(binary, sc, args.threads).items():
                    times[side][t].append(build)
                    traced.setdefault(side, (hits, tsum))
        if traced["A"] != traced["B"]:
            sys.exit(f"{m}: A and B trace different hits: {traced['A']} against {traced['B']}")
        for t in args.threads:
            a, b = times["A"][t], times["B"][t]
            pairs = statistics.median(x / y for x, y in zip(a, b))
            print(f"| {m} | {t} | {statistics.median(a):.4f} | {statistics.median(b):.4f} | "
                  f"{pairs:.3f} | {min(a) / min(b):.3f} |")


if __name__ == "__main__":
    main()
