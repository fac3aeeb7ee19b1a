#!/usr/bin/env python3
"""Scene loading speed and memory: a 1M-triangle .ray (a2: #vertex +
#shape_triangle lines) and the same mesh as binary PLY, loaded by
`prism info` (release build), timed with hyperfine; prints MB/s of input and
the bytes per triangle of the loaded scene that `prism info` reports.

usage: bench/load.py [--triangles 1000000] [--runs 5]
Files go to /tmp/prism-load (regenerated when missing).
"""
import argparse
import json
import math
import os
import re
import struct
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRISM = os.path.join(ROOT, "target", "release", "prism")
OUT = "/tmp/prism-load"


def grid(triangles):
    """A wavy n×n height field with 2(n-1)² ≈ `triangles` triangles."""
    n = int(math.sqrt(triangles / 2)) + 1
    verts = [(i / n, math.sin(i * 0.05) * math.cos(j * 0.05) * 0.1, j / n) for j in range(n) for i in range(n)]
    tris = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            tris.append((a, a + n, a + 1))
            tris.append((a + 1, a + n, a + n + 1))
    return verts, tris


def write_ray(path, verts, tris):
    with open(path, "w") as f:
        f.write("#camera 0.5 2 2.5 0 -0.6 -1 0 1 0 0.8\n#light_num 1\n#light_dir 1 1 1 0 -1 -1\n")
        f.write("#material_num 1\n#material 0 0 0 0.1 0.1 0.1 0.7 0.7 0.7 0.2 0.2 0.2 32 0 0 0 1 -1 !m!\n")
        f.write(f"#vertex_num {len(verts)}\n")
        f.writelines(f"#vertex {x:.6f} {y:.6f} {z:.6f} 0 1 0 0 0\n" for x, y, z in verts)
        f.writelines(f"#shape_triangle 0 {a} {b} {c}\n" for a, b, c in tris)


def write_ply(path, verts, tris):
    with open(path, "wb") as f:
        f.write((f"ply\nformat binary_little_endian 1.0\nelement vertex {len(verts)}\n"
                 "property float x\nproperty float y\nproperty float z\n"
                 f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n").encode())
        f.write(b"".join(struct.pack("<3f", *v) for v in verts))
        f.write(b"".join(struct.pack("<B3i", 3, *t) for t in tris))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "prism"], cwd=ROOT, check=True)
    os.makedirs(OUT, exist_ok=True)
    ray, ply = os.path.join(OUT, f"grid{a.triangles}.ray"), os.path.join(OUT, f"grid{a.triangles}.ply")
    if not (os.path.exists(ray) and os.path.exists(ply)):
        verts, tris = grid(a.triangles)
        write_ray(ray, verts, tris)
        write_ply(ply, verts, tris)
    print("| file | size MB | load s (median) | MB/s | triangles | vertices | scene bytes | bytes/triangle |")
    print("|---|---|---|---|---|---|---|---|")
    for path in (ray, ply):
        info = subprocess.run([PRISM, "info", path], capture_output=True, text=True, check=True).stdout
        tris = int(re.search(r"triangles:\s+(\d+)", info).group(1))
        verts = int(re.search(r"vertices:\s+(\d+)", info).group(1))
        mem = int(re.search(r"memory:.*\((\d+) bytes\)", info).group(1))
        js = os.path.join(OUT, "hf.json")
        subprocess.run(["taskset", "-c", "0", "hyperfine", "-N", "-w", "1", "-r", str(a.runs), "--export-json", js,
                        f"{PRISM} check {path}"], check=True, capture_output=True)
        t = json.load(open(js))["results"][0]["median"]
        mb = os.path.getsize(path) / 1e6
        print(f"| {os.path.basename(path)} | {mb:.1f} | {t:.3f} | {mb / t:.0f} | {tris} | {verts} | {mem} | "
              f"{(mem - 32 * verts) / tris:.1f} + 32/vertex |")


if __name__ == "__main__":
    main()
