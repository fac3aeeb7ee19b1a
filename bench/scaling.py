#!/usr/bin/env python3
"""Render time per pixel against triangle count, 1k to 10M triangles.

Meshes: icospheres of radius 1 (trimesh) with 1,280 to 5.2M triangles, plus
a latitude-longitude sphere of radius 1 with 10.5M triangles (the same
silhouette, so every mesh covers the same pixels), written as binary PLY to
/tmp/prism-scaling. Each is rendered by `prism render` at
640×480 with the peers' camera and point light (shadows on), 2 threads;
the render time (after loading and the BVH build, from prism's closing line)
per pixel (the fastest of the runs, and the median beside it) is plotted
against log10(triangles) into docs/scaling.png.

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
WIDTH, HEIGHT = 640, 480


def icosphere(level):
    import trimesh
    m = trimesh.creation.icosphere(subdivisions=level, radius=1.0)
    return np.asarray(m.vertices, dtype=np.float32), np.asarray(m.faces, dtype=np.int32)


def uv_sphere(rings, segments):
    """A latitude-longitude sphere of radius 1: `rings` bands from pole to
    pole, `segments` around; 2 · segments · (rings − 1) triangles, wound
    outward like trimesh's icospheres, poles at x = ±1."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), st * np.sin(phi), np.broadcast_to(ct, (rings - 1, segments))], axis=-1)
    v = np.concatenate([[[0.0, 0.0, 1.0]], ring.reshape(-1, 3), [[0.0, 0.0, -1.0]]])
    # Poles on the x axis (a cyclic permutation, so still wound outward):
    # on the silhouette, not facing the camera, whose view they would fill
    # with slivers.
    v = v[:, [2, 0, 1]].astype(np.float32)
    top, bottom = 0, len(v) - 1
    at = lambda r, k: 1 + r * segments + k % segments  # noqa: E731
    k = np.arange(segments)
    faces = [np.stack([np.full(segments, top), at(0, k), at(0, k + 1)], axis=1)]
    for r in range(rings - 2):
        a, b, c, d = at(r, k), at(r, k + 1), at(r + 1, k), at(r + 1, k + 1)
        faces += [np.stack([a, c, d], axis=1), np.stack([a, d, b], axis=1)]
    faces.append(np.stack([np.full(segments, bottom), at(rings - 2, k + 1), at(rings - 2, k)], axis=1))
    return v, np.concatenate(faces).astype(np.int32)


# The 10.5M-triangle case: 2 · 3240 · 1619 = 10,491,120 triangles.
UV_RINGS, UV_SEGMENTS = 1620, 3240


def mesh(level):
    """An icosphere of `level` subdivisions, or for `level` None the
    latitude-longitude sphere; returns (path, triangles)."""
    if level is None:
        name, tris = f"uv{UV_RINGS}x{UV_SEGMENTS}", 2 * UV_SEGMENTS * (UV_RINGS - 1)
        make = lambda: uv_sphere(UV_RINGS, UV_SEGMENTS)  # noqa: E731
    else:
        name, tris = f"ico{level}", 20 * 4 ** level
        make = lambda: icosphere(level)  # noqa: E731
    path = os.path.join(OUT, f"{name}.ply")
    if not os.path.exists(path):
        v, f = make()
        assert len(f) == tris
        common.write_ply(path, v, f)
    return path, tris


def render_seconds(path, runs):
    """(fastest, median) render time of `runs` renders: on a shared host a
    burst of other load only ever slows a run, so the fastest is the least
    disturbed one; the median is kept beside it."""
    times = []
    for _ in range(runs):
        r = subprocess.run([PRISM, "render", path, "-o", os.path.join(OUT, "out.png"), "--width", str(WIDTH),
                            "--height", str(HEIGHT), "--camera", "0,0,2.5,0,0,0,0,1,0,25", "--light", "point,2,3,4",
                            "--threads", "2"], capture_output=True, text=True, check=True)
        times.append(float(re.search(r"render ([0-9.]+) s", r.stderr).group(1)))
    return min(times), statistics.median(times)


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
    cases = list(range(a.min_level, a.max_level + 1))
    if a.max_level >= 9:
        cases.append(None)
    print("| triangles | render s, fastest | render s, median | ns per pixel, fastest | ns per pixel, median |")
    print("|---|---|---|---|---|")
    per_pixel = 1e9 / (WIDTH * HEIGHT)
    for lv in cases:
        path, tris = mesh(lv)
        fastest, median = render_seconds(path, a.runs)
        rows.append((tris, fastest * per_pixel, median * per_pixel))
        print(f"| {tris:,} | {fastest:.3f} | {median:.3f} | {fastest * per_pixel:.0f} | {median * per_pixel:.0f} |",
              flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    x = np.log10([t for t, _, _ in rows])
    y = [n for _, n, _ in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.plot(x, [n for _, _, n in rows], "o:", color="grey", alpha=0.6, label="median run")
    ax.plot(x, y, "o-", label="prism render time per pixel (fastest run)")
    k = np.polyfit(x, y, 1)
    ax.plot(x, np.polyval(k, x), "--", alpha=0.6, label=f"fit: {k[0]:.0f} ns per decade + {k[1]:.0f} ns")
    ax.set_xlabel("log10(triangles)")
    ax.set_ylabel("ns per pixel (camera + shadow rays)")
    ax.set_title(f"Spheres of 1k–10M triangles, {WIDTH}×{HEIGHT}, 1 point light, 2 threads")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.plot, dpi=100)
    print(f"plot -> {a.plot}")


if __name__ == "__main__":
    main()
