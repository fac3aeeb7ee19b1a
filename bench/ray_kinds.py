#!/usr/bin/env python3
"""What each kind of ray costs in whole renders: camera, shadow and
secondary (reflected + transmitted) rays per second, and each against the
camera rays.

    python3 bench/ray_kinds.py [--rounds 3] [--threads 1] [--size 512] [scenes...]

Each scene is rendered three ways, alternating in every round:

  A  `--depth 0 --no-shadows`   camera rays and the shading of their hits
  B  `--depth 0`                A plus the camera hits' shadow rays
  C  the scene's own depth      B plus secondary rays, their shading and
                                their hits' shadow rays

and the closing stats line gives the rays of each kind. With medians of the
render phase (`render … s` of the stats line: no loading, no BVH build, no
encoding):

  camera rays/s      = camera rays / A
  shadow rays/s      = shadow rays of B / (B - A)
  secondary rays/s   = secondary rays / (C - B - (shadow rays of C - of B) / shadow rays/s)

so each figure is the cost of that ray kind including what it costs to
shade its hit (a shadow ray has none), and the secondary figure does not
carry its hits' own shadow rays. With no scenes, the analytic-shape SPD
scenes and the teapot.
"""

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SHARED = os.path.normpath(os.path.join(ROOT, "..", "shared"))
PRISM = os.path.join(ROOT, "target", "release", "prism")
DEFAULT = [os.path.join(SHARED, "scenes", "spd", "nff", n + ".nff")
           for n in ("balls", "gears", "lattice", "mount", "rings", "shells", "tree", "teapot")]
STATS = re.compile(r"render ([0-9.]+) s\); rays: (\d+) camera, (\d+) shadow, (\d+) reflected, (\d+) transmitted")
MODES = {"A": ["--depth", "0", "--no-shadows"], "B": ["--depth", "0"], "C": []}


def cpu_name():
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        return next(l.split(":", 1)[1].strip() for l in out.splitlines() if l.startswith("Model name"))
    except (OSError, StopIteration):
        return platform.processor() or "unknown CPU"


def render(scene, mode, a):
    cmd = [PRISM, "render", scene, "-o", "/tmp/prism-ray-kinds.png", "--width", str(a.size),
           "--height", str(a.size), "--threads", str(a.threads), *MODES[mode]]
    r = subprocess.run(cmd, capture_output=True, text=True)
    m = STATS.search(r.stderr)
    if r.returncode != 0 or not m:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr[-2000:]}")
    t, cam, shadow, refl, trans = m.groups()
    return float(t), int(cam), int(shadow), int(refl) + int(trans)


def rate(n, seconds):
    return n / seconds / 1e6 if seconds > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("scenes", nargs="*", default=DEFAULT)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "prism"], cwd=ROOT, check=True)
    print(f"CPU: {cpu_name()}; {a.size}², --threads {a.threads}, medians of {a.rounds} rounds")
    print("| scene | camera Mrays/s | shadow Mrays/s (× camera) | secondary Mrays/s (× camera) "
          "| render s | camera / shadow / secondary share of it |")
    print("|---|---|---|---|---|---|")
    for scene in a.scenes:
        runs = {m: [] for m in MODES}
        for _ in range(a.rounds):
            for m in MODES:
                runs[m].append(render(scene, m, a))
        t = {m: statistics.median(r[0] for r in runs[m]) for m in MODES}
        _, cam, _, _ = runs["A"][0]
        _, _, shadow_b, _ = runs["B"][0]
        _, _, shadow_c, secondary = runs["C"][0]
        cam_rate = rate(cam, t["A"])
        shadow_time = t["B"] - t["A"]
        shadow_rate = rate(shadow_b, shadow_time)
        extra_shadow = (shadow_c - shadow_b) / (shadow_rate * 1e6) if shadow_b else 0.0
        secondary_time = t["C"] - t["B"] - extra_shadow
        sec_rate = rate(secondary, secondary_time) if secondary else float("nan")
        name = os.path.splitext(os.path.basename(scene))[0]
        sec = f"{sec_rate:.2f} ({sec_rate / cam_rate:.2f}×)" if secondary else "none traced"
        shares = (t["A"] / t["C"], (shadow_time + extra_shadow) / t["C"], max(secondary_time, 0) / t["C"])
        print(f"| {name} | {cam_rate:.2f} | {shadow_rate:.2f} ({shadow_rate / cam_rate:.2f}×) | {sec} "
              f"| {t['C']:.3f} | {' / '.join(f'{100 * s:.0f} %' for s in shares)} |", flush=True)


if __name__ == "__main__":
    main()
