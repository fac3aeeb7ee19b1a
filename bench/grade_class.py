#!/usr/bin/env python3
"""Times `prism grade` on a generated class: STUDENTS students × 10 scenes of
640×480 from the shared corpus (one course's .ray files).

    python3 bench/grade_class.py --prism target/release/prism --students 200

It renders each scene once with the given prism (the "student" images are
made from those renders), writes the submissions to a temporary folder, then
times two runs of `prism grade`: cold (an empty reference cache: the ten
references are rendered, and the renders that attribute the failing images)
and warm (all of them from the cache). The class is, per scene: 50 % exact
copies, 30 % with one level of noise on every seventh sample (these pass:
every metric is computed in full but ꟻLIP, which `prism grade` computes for
failing images only unless `--flip all` is passed on), and 20 % faults in
turn: rows flipped, red and blue swapped, gamma 2.2 applied, a missing file, a
corrupt file, a wrong size.
"""

import argparse
import os
import platform
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.normpath(os.path.join(HERE, "..", "..", "shared"))
COURSE = os.path.join(SHARED, "scenes/public/angelacantfly__raytrace_zhou_zellner/rayFiles")
SCENES = ["lab", "8.transmit", "12.spot", "15.spheresurface", "20.refract", "99.box",
          "snowman2", "3.xfm", "22.dtriangle", "35.spotbutplight"]
W, H = 640, 480


def png(w, h, rgb):
    """A PNG of 8-bit RGB rows (filter 0), as a student's tracer writes one."""
    raw = b"".join(b"\0" + rgb[y * 3 * w:(y + 1) * 3 * w] for y in range(h))

    def chunk(kind, data):
        c = kind + data
        return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def read_ppm(path):
    data = open(path, "rb").read()
    return data[len(data) - 3 * W * H:]


def make_class(prism, root, students):
    scenes_dir = os.path.join(root, "scenes")
    os.makedirs(scenes_dir)
    manifest = f"width = {W}\nheight = {H}\npoints = 10\n"
    refs = {}
    for name in SCENES:
        src = os.path.join(COURSE, name + ".ray")
        manifest += f'[[scene]]\npath = "{src}"\nname = "{name}"\n'
        out = os.path.join(scenes_dir, name + ".ppm")
        subprocess.run([prism, "render", src, "-q", "-o", out, "--width", str(W), "--height", str(H)],
                       check=True)
        refs[name] = read_ppm(out)
    with open(os.path.join(root, "class.toml"), "w") as f:
        f.write(manifest)
    variants = {}
    for name, px in refs.items():
        noisy = bytearray(px)
        for i in range(0, len(noisy), 7):
            noisy[i] = min(255, noisy[i] + 1)
        rows = [px[y * 3 * W:(y + 1) * 3 * W] for y in range(H)]
        bgr = bytearray(px)
        bgr[0::3], bgr[2::3] = px[2::3], px[0::3]
        gamma = bytes(round(255 * (v / 255) ** (1 / 2.2)) for v in range(256))
        variants[name] = {
            "copy": png(W, H, px),
            "noise": png(W, H, bytes(noisy)),
            "flip": png(W, H, b"".join(reversed(rows))),
            "swap": png(W, H, bytes(bgr)),
            "gamma": png(W, H, px.translate(gamma)),
            "small": png(W // 2, H // 2, px[:3 * (W // 2) * (H // 2)]),
        }
    faults = ["flip", "swap", "gamma", "missing", "corrupt", "small"]
    subs = os.path.join(root, "subs")
    for s in range(students):
        d = os.path.join(subs, f"student{s:03d}")
        os.makedirs(d)
        for k, name in enumerate(SCENES):
            slot = (s + k) % 10
            kind = "copy" if slot < 5 else "noise" if slot < 8 else faults[(s + k) % len(faults)]
            path = os.path.join(d, name + ".png")
            if kind == "missing":
                continue
            data = variants[name]["copy"][:5000] if kind == "corrupt" else variants[name][kind]
            with open(path, "wb") as f:
                f.write(data)
    return os.path.join(root, "class.toml"), subs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prism", default=os.path.join(HERE, "..", "target", "release", "prism"))
    ap.add_argument("--students", type=int, default=200)
    ap.add_argument("--threads", type=int)
    ap.add_argument("--flip", choices=["failing", "all"], help="passed on to prism grade")
    ap.add_argument("--keep", help="keep the class and the reports in this folder")
    a = ap.parse_args()
    root = a.keep or tempfile.mkdtemp(prefix="prism-grade-bench-")
    if a.keep:
        shutil.rmtree(root, ignore_errors=True)
        os.makedirs(root)
    try:
        t = time.time()
        manifest, subs = make_class(a.prism, root, a.students)
        print(f"class of {a.students} × {len(SCENES)} made in {time.time() - t:.1f} s", file=sys.stderr)
        out = os.path.join(root, "out")
        cmd = [a.prism, "grade", manifest, subs, "-o", out]
        if a.threads:
            cmd += ["--threads", str(a.threads)]
        if a.flip:
            cmd += ["--flip", a.flip]
        for run in ("cold", "warm"):
            t = time.time()
            subprocess.run(cmd, check=True)
            print(f"{run}: {time.time() - t:.2f} s wall  ({platform.node()}, {' '.join(cmd[1:2])} ...)")
        size = os.path.getsize(os.path.join(out, "report.html"))
        print(f"report.html: {size / 1e6:.1f} MB")
    finally:
        if not a.keep:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
