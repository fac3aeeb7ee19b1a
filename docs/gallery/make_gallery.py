#!/usr/bin/env python3
"""Builds the two contact sheets of docs/gallery/ (see README.md there).

    python3 docs/gallery/make_gallery.py            # both sheets
    python3 docs/gallery/make_gallery.py spd        # only the SPD sheet
    python3 docs/gallery/make_gallery.py course     # only the course sheet

Run from the repository root after `cargo build --release -p prism`. Every
scene is rendered with target/release/prism into a scratch folder (kept in
$PRISM_GALLERY_TMP, default /tmp/prism-gallery) and pasted next to its
reference image, each pair labelled. Needs Pillow.
"""

import os
import subprocess
import sys
from pathlib import Path

from PIL import Image, ImageDraw, ImageFont

ROOT = Path(__file__).resolve().parents[2]


def find_shared():
    """$PRISM_SHARED, else the first `shared/` holding `scenes/` beside the
    repository or one of its ancestors (/work/main or a worktree below)."""
    if "PRISM_SHARED" in os.environ:
        return Path(os.environ["PRISM_SHARED"])
    for folder in ROOT.parents:
        if (folder / "shared/scenes").is_dir():
            return folder / "shared"
    sys.exit("cannot find the shared data folder; set PRISM_SHARED")


SHARED = find_shared()
PRISM = ROOT / "target/release/prism"
OUT = ROOT / "docs/gallery"
TMP = Path(os.environ.get("PRISM_GALLERY_TMP", "/tmp/prism-gallery"))

SPD_SIZE = 256
SPD_SCENES = [
    "balls", "balls_s1", "balls_s2", "balls_s3", "balls_s5", "gears", "jacks",
    "jacks_s4", "lattice", "mount", "nurbtst", "rings", "sample", "shells",
    "sombrero", "teapot", "teapot_s12", "tetra", "tree",
]

PUBLIC = SHARED / "scenes/public"
FW = PUBLIC / "fwtan__cs4810-assignments/Assignment2"
AX = PUBLIC / "aarxa__RayForge-CPP-Ray-Tracing-Engine"
MR = PUBLIC / "matthew-richard__cg2/mricha56_HTML"
XW = PUBLIC / "xiawang__CS155Project2-Ray-Tracing"
# (label, scene, student render or None, render width, height, extra prism
# options); the sizes follow the student render's aspect where it has one.
# The xiawang screenshots show their settings: 300×300, recursive depth 0.
XW_OPTIONS = ["--depth", "0"]
COURSE_SCENES = [
    ("a2 fwtan test.ray", FW / "test.ray", None, 320, 240, []),
    ("a2 fwtan dog.ray (eye 2.7e5 away)", FW / "dog.ray", None, 320, 240, []),
    ("a2 ijt3cd entry.ray (depth 0)", PUBLIC / "ijt3cd__4810Assignment3/entry.ray",
     PUBLIC / "ijt3cd__4810Assignment3/ijt3cd_HTML/rayEntry.jpg", 240, 240, ["--depth", "0"]),
    ("c henry-md test.ray", PUBLIC / "henry-md__ray-tracer/RayFiles/test.ray",
     PUBLIC / "henry-md__ray-tracer/RayFiles/correct.jpeg", 320, 240, []),
    ("c aarxa test.spot.ray", AX / "test.spot.ray", AX / "output_spot.bmp", 320, 240, []),
    ("c aarxa test.ray (torus; ref shows the sphere)", AX / "test.ray", AX / "output_test.bmp",
     320, 240, []),
    ("c aarxa lens.ray (CSG, _lens.ray)", AX / "lens.ray", None, 320, 240, []),
    ("c aarxa dog.ray (_dog.ray)", AX / "dog.ray", None, 320, 240, []),
    ("d xiawang rayFiles/test_torus.ray", XW / "rayFiles/test_torus.ray", None, 240, 240, []),
] + [
    (f"d xiawang {scene} (depth 0)", XW / scene, XW / ref, 300, 300, XW_OPTIONS)
    for scene, ref in [
        ("tests/test1.ray", "test_results/test1.png"),
        ("tests/test3.ray", "test_results/test3.png"),
        ("tests/test4.ray", "test_results/test4.png"),
        ("tests/test6.ray", "test_results/test6.png"),
        ("Tests2/02.test_attenuation.ray", "test_results2/02.test_attenuation.png"),
        ("Tests2/03.test_shadow.ray", "test_results2/03.test_shadow.png"),
        ("Tests2/04.test_reflection.ray", "test_results2/04.test_reflection.png"),
        ("Tests2/06.test_transform_refraction.ray",
         "test_results2/06.test_transform_refraction.png"),
    ]
]
COURSE_W, COURSE_H = 320, 240

LABEL_H = 22
PAD = 6


def font(size=14):
    for name in ("DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default()


def render(scene, out, width, height, extra=()):
    """Renders `scene` with the release CLI; returns the image or None."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [str(PRISM), "render", str(scene), "-o", str(out), "--width", str(width),
           "--height", str(height), "--quiet", *extra]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0 or not out.exists():
        print(f"render failed ({result.returncode}): {scene}\n{result.stderr}", file=sys.stderr)
        return None
    return Image.open(out).convert("RGB")


def placeholder(width, height, text):
    img = Image.new("RGB", (width, height), (60, 60, 60))
    ImageDraw.Draw(img).text((8, height // 2 - 8), text, fill=(220, 220, 220), font=font())
    return img


def fit(img, width, height):
    """`img` scaled to fit in width × height (aspect kept), centred on grey."""
    scale = min(width / img.width, height / img.height)
    size = (max(1, round(img.width * scale)), max(1, round(img.height * scale)))
    small = img.resize(size, Image.LANCZOS)
    canvas = Image.new("RGB", (width, height), (40, 40, 40))
    canvas.paste(small, ((width - size[0]) // 2, (height - size[1]) // 2))
    return canvas


def window_content(img):
    """The xiawang renders are screenshots of a 300×300 window (at 2× scale)
    above a terminal: keep the part below the light title bar, square. Other
    images come back unchanged."""
    if img.height <= img.width:
        return img
    row = [img.getpixel((x, 20)) for x in range(img.width)]
    light = [x for x, p in enumerate(row) if min(p) > 150]
    if not light:
        return img
    x0, x1 = light[0], light[-1] + 1
    top = 44
    return img.crop((x0, top, x1, top + (x1 - x0)))


def sheet(pairs, cell_w, cell_h, columns, title, left, right):
    """pairs: (label, ours, reference). Each cell is `ours | reference`."""
    rows = (len(pairs) + columns - 1) // columns
    pair_w = 2 * cell_w + PAD
    width = columns * pair_w + (columns + 1) * 3 * PAD
    height = 40 + rows * (cell_h + LABEL_H + 2 * PAD) + PAD
    img = Image.new("RGB", (width, height), (20, 20, 20))
    draw = ImageDraw.Draw(img)
    draw.text((3 * PAD, 10), f"{title}    (each pair: left = {left}, right = {right})",
              fill=(255, 255, 255), font=font(16))
    for k, (label, ours, ref) in enumerate(pairs):
        r, c = divmod(k, columns)
        x = 3 * PAD + c * (pair_w + 3 * PAD)
        y = 40 + r * (cell_h + LABEL_H + 2 * PAD)
        draw.text((x, y + 2), label, fill=(255, 230, 120), font=font())
        img.paste(ours, (x, y + LABEL_H))
        img.paste(ref, (x + cell_w + PAD, y + LABEL_H))
    return img


def spd_sheet():
    pairs = []
    for name in SPD_SCENES:
        scene = SHARED / f"scenes/spd/nff/{name}.nff"
        ours = render(scene, TMP / "spd" / f"{name}.png", SPD_SIZE, SPD_SIZE)
        ours = ours or placeholder(SPD_SIZE, SPD_SIZE, "render failed")
        ref_path = SHARED / f"scenes/spd/reference-renders/{name}_pov37_512.png"
        ref = Image.open(ref_path).convert("RGB").resize((SPD_SIZE, SPD_SIZE), Image.LANCZOS)
        pairs.append((name, ours, ref))
    out = OUT / "spd_contact_sheet.png"
    sheet(pairs, SPD_SIZE, SPD_SIZE, 4, "SPD NFF scenes, 256×256, depth 5",
          "prism", "POV-Ray 3.7 (512 downscaled)").save(out, optimize=True)
    print(f"wrote {out}")


def course_sheet():
    pairs = []
    for label, scene, student, width, height, extra in COURSE_SCENES:
        stem = scene.parent.name + "_" + scene.stem
        ours = render(scene, TMP / "course" / f"{stem}.png", width, height, extra)
        ours = fit(ours, COURSE_W, COURSE_H) if ours else placeholder(COURSE_W, COURSE_H, "render failed")
        if student is not None and student.exists():
            ref = fit(window_content(Image.open(student).convert("RGB")), COURSE_W, COURSE_H)
        else:
            ref = placeholder(COURSE_W, COURSE_H, "no student render")
        pairs.append((label, ours, ref))
    out = OUT / "course_contact_sheet.png"
    sheet(pairs, COURSE_W, COURSE_H, 3, "Course .ray scenes (depth 5 unless labelled; size follows the student render's aspect)",
          "prism", "student render from the repository").save(out, optimize=True)
    print(f"wrote {out}")


def main():
    which = sys.argv[1:] or ["spd", "course"]
    if not PRISM.exists():
        sys.exit(f"{PRISM} not found: run `cargo build --release -p prism` first")
    if "spd" in which:
        spd_sheet()
    if "course" in which:
        course_sheet()


if __name__ == "__main__":
    main()
