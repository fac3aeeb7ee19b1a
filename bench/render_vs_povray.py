#!/usr/bin/env python3
"""Whole renders, prism vs POV-Ray 3.7, wall time including parsing.

Scenes:
  * the peer meshes (ico80k, ico1m, soup100k; ../shared/peers) with one point
    light and shadows, at 640×480 and 1920×1080: POV-Ray renders the files
    ../shared/peers/make_pov.py writes, prism renders the PLY with the same
    camera and light (--camera, --light);
  * the SPD scenes at 512×512: POV-Ray renders ../shared/scenes/spd/pov/NAME.pov,
    prism the NFF of the same scene.
Each round runs POV-Ray then prism (interleaved, so the machine's noise
touches both), and the table gives medians, the median of the paired
ratios POV-Ray wall / prism wall (> 1: prism is faster) and the lowest and
highest of those ratios, which show how much the machine moved during the run.
The last column is POV-Ray's fastest wall over prism's fastest: a busy host
only ever slows a run down, so each side's best is the run it disturbed
least, and their ratio does not move with a burst that hit one side of a
pair (on a shared host, bursts slow prism's short compute-bound runs by more
than POV-Ray's, whose wall is mostly fixed start-up).

usage: bench/render_vs_povray.py [--rounds 5] [--threads 2] [--only meshes|spd]
       [--meshes ...] [--spd ...]
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SHARED = os.path.join(ROOT, "..", "shared")
PEERS = os.path.join(SHARED, "peers")
sys.path.insert(0, PEERS)
import common  # noqa: E402

PRISM = os.path.join(ROOT, "target", "release", "prism")
WORK = "/tmp/prism-vs-pov"
SPD = ["balls", "gears", "mount", "rings", "teapot", "tetra", "tree", "jacks", "lattice", "shells",
       "sombrero", "sample", "nurbtst"]


def wall(cmd, cwd):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr[-2000:]}")
    return dt


def pair(pov_cmd, prism_cmd, rounds, cwd):
    wall(pov_cmd, cwd)  # warm-up (file cache)
    wall(prism_cmd, cwd)
    rows = []
    for _ in range(rounds):
        rows.append((wall(pov_cmd, cwd), wall(prism_cmd, cwd)))
    pov = statistics.median(p for p, _ in rows)
    pri = statistics.median(q for _, q in rows)
    ratios = [p / q for p, q in rows]
    best = min(p for p, _ in rows) / min(q for _, q in rows)
    return pov, pri, statistics.median(ratios), min(ratios), max(ratios), best


def print_row(scene, size, result):
    p, q, r, lo, hi, best = result
    print(f"| {scene} | {size} | {p:.3f} | {q:.3f} | {r:.1f} | {lo:.1f}-{hi:.1f} | {best:.1f} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", choices=["meshes", "spd"])
    ap.add_argument("--meshes", nargs="+", default=list(common.SCENES))
    ap.add_argument("--res", nargs="+", default=["640x480", "1920x1080"])
    ap.add_argument("--spd", nargs="+", default=SPD)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "prism"], cwd=ROOT, check=True)
    os.makedirs(WORK, exist_ok=True)
    t = a.threads
    print(f"| scene | size | POV-Ray +WT{t} wall s | prism --threads {t} wall s | POV / prism (median of pairs) "
          "| lowest-highest pair | fastest POV / fastest prism |")
    print("|---|---|---|---|---|---|---|")
    if a.only != "spd":
        for m in a.meshes:
            sc = common.scene(m)
            pov = os.path.join(common.MESH_DIR, m + ".pov")
            if not os.path.exists(pov):
                subprocess.run([sys.executable, os.path.join(PEERS, "make_pov.py"), m], check=True)
            cam = ",".join(str(x) for x in (*sc["eye"], *sc["look"], *sc["up"], sc["vhalf"]))
            light = "point," + ",".join(str(x) for x in sc["light"])
            for res in a.res:
                w, h = res.split("x")
                pov_cmd = ["povray", f"+I{pov}", f"+O{m}.png", f"+W{w}", f"+H{h}", "-D", "-A", f"+WT{t}"]
                prism_cmd = [PRISM, "render", sc["path"], "-o", f"{m}-prism.png", "--width", w, "--height", h,
                             "--camera", cam, "--light", light, "--threads", str(t), "-q"]
                print_row(m, res, pair(pov_cmd, prism_cmd, a.rounds, WORK))
    if a.only != "meshes":
        povdir = os.path.join(WORK, "pov")
        shutil.copytree(os.path.join(SHARED, "scenes", "spd", "pov"), povdir, dirs_exist_ok=True)
        for s in a.spd:
            pov_cmd = ["povray", f"+I{s}.pov", f"+O{s}.png", "+W512", "+H512", "-D", "-A", f"+WT{t}"]
            nff = os.path.join(SHARED, "scenes", "spd", "nff", s + ".nff")
            prism_cmd = [PRISM, "render", nff, "-o", f"{s}-prism.png", "--width", "512", "--height", "512",
                         "--threads", str(t), "-q"]
            print_row(f"{s} (SPD)", "512x512", pair(pov_cmd, prism_cmd, a.rounds, povdir))


if __name__ == "__main__":
    main()
