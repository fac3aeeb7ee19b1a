#!/usr/bin/env python3
"""Render time per pixel against triangle count, 1k to 10M triangles.

Meshes: icospheres of radius 1 (trimesh) with 1,280 to 5.2M triangles, plus
a 10.5M-triangle icosphere-pair (two 5.2M spheres side by side), written as
binary PLY to /tmp/prism-scaling. Each is rendered by `prism render` at
640×480 with the peers' camera and point light (shadows on), 2 threads;
the render time (after loading and the BVH build, from prism's closing line)
per pixel is plotted against log10(triangles) into docs/scaling.png.

usage: bench/scaling.py [--max-level 9] [--runs 3]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "..", "shared", "peers"))
import common  # noqa: E402  (write_ply)

PRISM = os.path.join(ROOT, "target", "release", "prism")
OUT = "/tmp/prism-scaling"


def icosphere(level):
    import trimesh
    m = trimesh.creation.icosphere(subdivisions=level, radius=1.0)
    return np.asarray(m.vertices, dtype=np.float32), np.asarray(m.faces, dtype=np.int32)


def mesh(level, pair=False):
    path = os.path.join(OUT, f"ico{level}{'x2' if pair else ''}.ply")
    if not os.path.exists(path):
        v, f = icosphere(level)
        if pair:
            v = np.concatenate([v * 0.5 - [0.55, 0, 0], v * 0.5 + [0.55, 0, 0]]).astype(np.float32)
            f = np.concatenate([f, f + len(v) // 2])
        common.write_ply(path, v, f)
    return path, (20 * 4 ** level) * (2 if pair else 1)


def render_seconds(path, runs):
    times = []
    for _ in range(runs):
        r = subprocess.run([PRISM, "render", path, "-o", os.path.join(OUT, "out.png"), "--width", "640",
                            "--height", "480", "--camera", "0,0,2.5,0,0,0,0,1,0,25", "--light", "point,2,3,4",
                            "--threads", "2"], capture_output=True, text=True, check=True)
        times.append(float(re.search(r"render ([0-9.]+) s", r.stderr).group(1)))
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--min-level", type=int, default=3)
    ap.add_argument("--max-level", type=int, default=9)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--plot", default=os.path.join(ROOT, "docs", "scaling.png"))
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "prism"], cwd=ROOT, check=True)
    os.makedirs(OUT, exist_ok=True)
    rows = []
    cases = [(lv, False) for lv in range(a.min_level, a.max_level + 1)]
    if a.max_level >= 9:
        cases.append((9, True))
    print("| triangles | render s (640×480, 2 threads, median) | ns per pixel |")
    print("|---|---|---|")
    for lv, pair in cases:
        path, tris = mesh(lv, pair)
        s = render_seconds(path, a.runs)
        ns = s / (640 * 480) * 1e9
        rows.append((tris, ns))
        print(f"| {tris:,} | {s:.3f} | {ns:.0f} |", flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    x = np.log10([t for t, _ in rows])
    y = [n for _, n in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.plot(x, y, "o-", label="prism render time per pixel")
    k = np.polyfit(x, y, 1)
    ax.plot(x, np.polyval(k, x), "--", alpha=0.6, label=f"fit: {k[0]:.0f} ns per decade + {k[1]:.0f} ns")
    ax.set_xlabel("log10(triangles)")
    ax.set_ylabel("ns per pixel (camera + shadow rays)")
    ax.set_title("Icospheres 1k–10M triangles, 640×480, 1 point light, 2 threads")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.plot, dpi=100)
    print(f"plot -> {a.plot}")


if __name__ == "__main__":
    main()
