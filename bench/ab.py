#!/usr/bin/env python3
"""Races two prism binaries on the same renders, alternating A and B in every
round so the host's noise hits both, and prints per scene the median of the
per-round ratios A wall / B wall (> 1: B faster) and the ratio of the two
fastest rounds.

    python3 bench/ab.py --a /tmp/prism-old --b target/release/prism \\
        --rounds 5 --size 512 ../shared/scenes/spd/nff/balls.nff ...

With no scenes it uses the SPD set's analytic-shape scenes and two meshes.
"""

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.normpath(os.path.join(HERE, "..", "..", "shared"))
DEFAULT_SCENES = [
    os.path.join(SHARED, "scenes/spd/nff", n + ".nff")
    for n in ("balls", "gears", "lattice", "mount", "rings", "shells", "tree")
] + [
    os.path.join(SHARED, "models", "bunny", "bun_zipper.ply"),
    os.path.join(SHARED, "models", "dragon", "dragon_100k.obj"),
    os.path.join(SHARED, "scenes/public/xiawang__CS155Project2-Ray-Tracing/rayFiles/7.reflect.ray"),
]


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def wall(binary, scene, size, threads, out):
    cmd = [binary, "render", scene, "-q", "-o", out, "--width", str(size), "--height", str(size)]
    if threads:
        cmd += ["--threads", str(threads)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--a", required=True, help="the reference binary")
    p.add_argument("--b", required=True, help="the candidate binary")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--size", type=int, default=512, help="square image side")
    p.add_argument("--threads", type=int, default=0, help="0: one per core")
    p.add_argument("scenes", nargs="*")
    args = p.parse_args()
    scenes = args.scenes or [s for s in DEFAULT_SCENES if os.path.exists(s)]
    if not scenes:
        sys.exit("ab.py: no scenes (is ../shared beside the repository?)")
    print(f"CPU: {cpu_name()}, {os.cpu_count()} cores; {args.rounds} rounds, {args.size}², "
          f"threads {args.threads or 'all'}")
    print(f"A = {args.a}\nB = {args.b}")
    print(f"{'scene':<22} {'A s':>8} {'B s':>8} {'A/B median':>11} {'A/B best':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        out_a, out_b = os.path.join(tmp, "a.png"), os.path.join(tmp, "b.png")
        for scene in scenes:
            ta, tb = [], []
            for _ in range(args.rounds):
                ta.append(wall(args.a, scene, args.size, args.threads, out_a))
                tb.append(wall(args.b, scene, args.size, args.threads, out_b))
            same = open(out_a, "rb").read() == open(out_b, "rb").read()
            ratios = [a / b for a, b in zip(ta, tb)]
            name = os.path.basename(scene)
            print(f"{name:<22} {statistics.median(ta):8.3f} {statistics.median(tb):8.3f} "
                  f"{statistics.median(ratios):11.3f} {min(ta) / min(tb):9.3f}"
                  f"{'' if same else '  (images differ)'}")


if __name__ == "__main__":
    main()
