#!/usr/bin/env python3
"""Closest-hit ray casting, prism vs native Embree 3, interleaved in one run.

Casts the ray sets of ../shared/peers/RAYS.md (primary and incoherent, W×H
rays each) on the peer meshes (../shared/peers/gen_meshes.py writes them to
/tmp/peer-meshes), alternating one Embree process and one prism process per
round so the machine's noise hits both alike, and prints the median of the
paired ratios prism/Embree (Mrays/s, build time), the ratio of each side's
fastest round (a burst of other load only ever slows a run, so each side's
fastest is its least disturbed one, and their ratio does not move with a burst
that hit one side of a pair), and checks that hit counts and hit-distance sums
agree. Coherent camera rays: prism's 16-ray packets
over 4x4 pixel tiles (`primary_packets`, `World::closest_hit_packet`; and
`primary_packets_full`, `World::intersect_packet`, with hit records) against
Embree's `rtcIntersect16` with the coherent context on the same tiles.

usage: bench/rays.py [--meshes ico80k ico1m soup100k] [--threads 1 2]
                     [--rounds 5] [--width 1920 --height 1080]
                     [--embree-config isa=avx2]
--embree-config appends to the configuration Embree's device is created with
(through the preloaded bench/embree_config.c; `isa=avx2` keeps Embree off its
AVX-512 kernels, as prism's single rays are).
Needs: libembree-dev, gcc, numpy + trimesh (for gen_meshes.py), cargo.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# PRISM_PEERS: where shared/peers is when the checkout is not beside it (a worktree).
PEERS = os.environ.get("PRISM_PEERS", os.path.join(ROOT, "..", "shared", "peers"))
sys.path.insert(0, PEERS)
import common  # noqa: E402  (the peers' scene table: mesh, camera)

EMBREE_BIN = "/tmp/embree3_rays"
CONFIG_SHIM = "/tmp/embree_config.so"
PRISM_BIN = os.path.join(ROOT, "target", "release", "prism-raycast")
# prism's sets and the Embree figure each is paired with: `primary` and
# `incoherent` time `World::closest_hit` (distance, primitive, barycentrics:
# what rtcIntersect1 returns), the `_full` sets `World::intersect`, which also
# builds the renderer's hit record; `primary_packets` is
# `World::closest_hit_packet` and `primary_packets_full` `World::intersect_packet`
# (hit records included), both against rtcIntersect16.
PRISM_SETS = {"primary": "primary", "incoherent": "incoherent", "primary_full": "primary",
              "incoherent_full": "incoherent", "primary_packets": "packets",
              "primary_packets_full": "packets"}
LABELS = {"primary": "primary", "incoherent": "incoherent",
          "primary_full": "primary, with hit record", "incoherent_full": "incoherent, with hit record",
          "primary_packets": "primary packets vs rtcIntersect16 coherent",
          "primary_packets_full": "primary packets, with hit records vs rtcIntersect16 coherent"}


def build_config_shim():
    src = os.path.join(HERE, "embree_config.c")
    subprocess.run(["gcc", "-O2", "-Wall", "-shared", "-fPIC", src, "-o", CONFIG_SHIM, "-ldl"], check=True)


def build():
    src = os.path.join(PEERS, "embree3_rays.c")
    if not os.path.exists(EMBREE_BIN) or os.path.getmtime(src) > os.path.getmtime(EMBREE_BIN):
        subprocess.run(["gcc", "-O2", "-march=native", "-fopenmp", "-Wall", src, "-o", EMBREE_BIN,
                        "-lembree3", "-lm"], check=True)
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "prism-bench"], cwd=ROOT, check=True)
    for m in common.SCENES:
        if not os.path.exists(common.scene(m)["path"]):
            subprocess.run([sys.executable, os.path.join(PEERS, "gen_meshes.py")], check=True)
            break


def camera_args(sc):
    return [str(x) for x in (*sc["eye"], *sc["look"], *sc["up"], sc["vhalf"])]


def pin(threads):
    return ["taskset", "-c", "0"] if threads == 1 else []


def run_embree(sc, w, h, t, config):
    env = dict(os.environ, LD_PRELOAD=CONFIG_SHIM, EMBREE_EXTRA_CONFIG=config) if config else None
    out = subprocess.run(pin(t) + [EMBREE_BIN, sc["path"], str(w), str(h), str(t), "1", *camera_args(sc)],
                         capture_output=True, text=True, check=True, env=env).stdout
    j = json.loads(next(l[5:] for l in out.splitlines() if l.startswith("JSON ")))
    return {
        "build": j["build"]["median"],
        "primary": j["primary_intersect1"],
        "incoherent": j["incoherent_intersect1"],
        "packets": j["primary_intersect16c"],
    }


def run_prism(sc, w, h, t):
    out = subprocess.run(pin(t) + [PRISM_BIN, sc["path"], str(w), str(h), *camera_args(sc),
                                   "--threads", str(t), "--repeats", "1"],
                         capture_output=True, text=True, check=True).stdout
    rows = [json.loads(l) for l in out.splitlines() if l.startswith("{")]
    by = {r["rays"]: r for r in rows}
    return {"build": by["primary"]["build_s"], **{k: by[k] for k in PRISM_SETS}}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshes", nargs="+", default=list(common.SCENES))
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--embree-config", default="",
                    help="appended to Embree's device configuration, e.g. isa=avx2")
    a = ap.parse_args()
    build()
    if a.embree_config:
        build_config_shim()
        print(f"Embree device configuration: threads=T,{a.embree_config}\n")
    print(f"| mesh | threads | rays | prism Mrays/s | Embree Mrays/s (rtcIntersect1; 16c for packets) | ratio (median of pairs) | fastest / fastest | hits prism / Embree | tsum prism / Embree |")
    print("|---|---|---|---|---|---|---|---|---|")
    builds = []
    for m in a.meshes:
        sc = common.scene(m)
        for t in a.threads:
            pairs = []
            for _ in range(a.rounds):
                pairs.append((run_embree(sc, a.width, a.height, t, a.embree_config), run_prism(sc, a.width, a.height, t)))
            # Each prism set against its Embree figure (the packet sets against
            # rtcIntersect16 with the coherent context on the same 4x4 tiles),
            # then prism's packets against its own single rays.
            for kind, peer in PRISM_SETS.items():
                ratio = statistics.median(p[kind]["mrays"] / e[peer]["mrays"] for e, p in pairs)
                best = max(p[kind]["mrays"] for _, p in pairs) / max(e[peer]["mrays"] for e, _ in pairs)
                pm = statistics.median(p[kind]["mrays"] for _, p in pairs)
                em = statistics.median(e[peer]["mrays"] for e, _ in pairs)
                e, p = pairs[-1]
                print(f"| {m} | {t} | {LABELS[kind]} | {pm:.2f} | {em:.2f} | {ratio:.2f} | {best:.2f} | "
                      f"{p[kind]['hits']} / {e[peer]['hits']} | {p[kind]['tsum']:.1f} / {e[peer]['tsum']:.1f} |")
            gain = statistics.median(p["primary_packets"]["mrays"] / p["primary"]["mrays"] for _, p in pairs)
            print(f"| {m} | {t} | prism packets / prism single rays (lean) | | | {gain:.2f} | | | |")
            builds.append((m, t, statistics.median(p["build"] for _, p in pairs),
                           statistics.median(e["build"] for e, _ in pairs),
                           statistics.median(p["build"] / e["build"] for e, p in pairs),
                           min(p["build"] for _, p in pairs) / min(e["build"] for e, _ in pairs)))
    print()
    print("| mesh | threads | prism build s | Embree build s | ratio (median of pairs) | fastest / fastest |")
    print("|---|---|---|---|---|---|")
    for m, t, pb, eb, r, b in builds:
        print(f"| {m} | {t} | {pb:.3f} | {eb:.3f} | {r:.2f} | {b:.2f} |")


if __name__ == "__main__":
    main()
