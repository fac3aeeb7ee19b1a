"""The Python package against the command line and its own promises:
same bytes as `prism render`, scenes from memory, errors with their
file:line:col, AOVs, atomic saves, progress, Ctrl-C and the GIL."""

import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import prism

ROOT = Path(__file__).resolve().parents[3]
SHARED = Path(os.environ.get("PRISM_SHARED", ROOT.parent / "shared"))

FLOOR = b"""#camera 0 0 0  0 0 0  0 0 0  0
#texture checker.ppm
#material 0 0 0  0.3 0.3 0.3  0.9 0.9 0.9  0 0 0 1  0 0 0  1  0  !floor!
#vertex -3 0 3  0 1 0  0 1
#vertex 3 0 3  0 1 0  1 1
#vertex 3 0 -3  0 1 0  1 0
#vertex -3 0 -3  0 1 0  0 0
#shape_triangles 0
  #shape_list_begin
    #shape_triangle 0 1 2
    #shape_triangle 0 2 3
  #shape_list_end
"""

MAIN = """#camera 0 3 6  0 -0.447214 -0.894427  0 0.894427 -0.447214  0.8
#light_dir 0.3 0.3 0.3  1 1 1  1 1 1  -0.5 -1 -0.5
#material 0 0 0  0.2 0.05 0.05  0.8 0.1 0.1  0.3 0.3 0.3 20  0 0 0  1  -1 !ball!
#ray_file parts/floor.ray
#ray_file_instance 0
#shape_sphere 0  0 1 0  0.8
"""

# Blue and yellow texels, 4x4, as a binary PPM.
CHECKER = b"P6\n4 4\n255\n" + bytes(
    v for i in range(16) for v in ((25, 51, 230) if (i % 4 + i // 4) % 2 == 0 else (230, 204, 25))
)


def prism_binary():
    for profile in ("debug", "release"):
        exe = ROOT / "target" / profile / "prism"
        if exe.exists():
            return exe
    pytest.fail("the prism command is not built (run `cargo build -p prism` first)")


def read_ppm(path):
    data = Path(path).read_bytes()
    m = re.match(rb"P6\s+(\d+)\s+(\d+)\s+255\s", data)
    w, h = int(m.group(1)), int(m.group(2))
    return np.frombuffer(data[m.end():], dtype=np.uint8).reshape(h, w, 3)


def test_the_builtin_scene_gives_the_command_lines_bytes(tmp_path):
    img = prism.render(width=96, height=72)
    assert img.rgb8.shape == (72, 96, 3) and img.rgb8.dtype == np.uint8
    assert img.rgb.shape == (72, 96, 3) and img.rgb.dtype == np.float32
    out = tmp_path / "cli.ppm"
    subprocess.run([prism_binary(), "render", "-q", "-o", out, "--width", "96", "--height", "72"],
                   check=True)
    assert np.array_equal(img.rgb8, read_ppm(out))
    # SPEC 5: floor(255 c + 0.5) of the clamped linear value, no gamma.
    expect = np.floor(np.clip(img.rgb, 0, 1) * 255 + 0.5).astype(np.uint8)
    assert np.array_equal(img.rgb8, expect)
    assert img.stats["camera_rays"] == 96 * 72


def test_a_course_file_gives_the_command_lines_bytes(tmp_path):
    scene = SHARED / "scenes/public/xiawang__CS155Project2-Ray-Tracing/rayFiles/7.reflect.ray"
    assert scene.exists(), f"the shared corpus is missing at {SHARED}"
    img = prism.render(scene, width=64, height=64, depth=2)
    out = tmp_path / "cli.ppm"
    subprocess.run([prism_binary(), "render", str(scene), "-q", "-o", out, "--width", "64",
                    "--height", "64", "--depth", "2"], check=True)
    assert np.array_equal(img.rgb8, read_ppm(out))


B_SCENE = """#camera 0 0 8  0 0 -1  0 1 0  0.35
#light_dir 1 1 1  1 -1 -1
#material 0.2 0.2 0.2  0.2 0.7 0.3  0.3 0.3 0.3  0 0 0  30 0 1  -1 green
#shape_cylinder 0  -1.5 0 0  0.707107 0.707107 0  0.4 1
#shape_cone 0  1.5 0 0  -0.6 0.8 0  0.7 1.2
"""

# One scene of each format prism reads (dialect b from text: the corpus has
# no b file that loads cleanly).
EACH_FORMAT = [
    ("a1", "scenes/public/amm4yv__RayTracer/triangle_sphere.ray"),
    ("a2", "scenes/public/fwtan__cs4810-assignments/Assignment2/dog.ray"),
    ("c", "scenes/public/aarxa__RayForge-CPP-Ray-Tracing-Engine/lens.ray"),
    ("d", "scenes/public/Oseifert__raytracer/TestFiles/Mirror.ray"),
    ("nff", "scenes/spd/nff/balls.nff"),
    ("obj", "models/cornell/CornellBox-Original.obj"),
    ("ply", "models/bunny/bun_zipper_res4.ply"),
    ("b", None),
]


@pytest.mark.parametrize("kind,relative", EACH_FORMAT)
def test_each_format_gives_the_command_lines_bytes(kind, relative, tmp_path):
    if relative is None:
        scene = tmp_path / "b.ray"
        scene.write_text(B_SCENE)
    else:
        scene = SHARED / relative
        assert scene.exists(), f"the shared corpus is missing at {SHARED}"
    info = prism.load(scene).info()
    dialect = {"nff": "NFF", "obj": "Wavefront OBJ", "ply": "PLY"}.get(kind, f"dialect {kind}")
    assert dialect in info["format"], info["format"]
    img = prism.render(scene, width=48, height=40, depth=3)
    out = tmp_path / "cli.ppm"
    subprocess.run([prism_binary(), "render", str(scene), "-q", "-o", out, "--width", "48",
                    "--height", "40", "--depth", "3"], check=True)
    assert np.array_equal(img.rgb8, read_ppm(out))
    assert img.rgb8.any(), "the scene shows something"


def test_text_with_files_in_memory_matches_the_same_files_on_disk(tmp_path):
    files = {"parts/floor.ray": FLOOR, "parts/checker.ppm": CHECKER}
    memory = prism.render(MAIN, files=files, name="main.ray", width=80, height=60)
    (tmp_path / "parts").mkdir()
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    (tmp_path / "main.ray").write_text(MAIN)
    disk = prism.render(tmp_path / "main.ray", width=80, height=60)
    assert np.array_equal(memory.rgb8, disk.rgb8)
    # The texture is there: blue texels on the floor.
    px = memory.rgb8.reshape(-1, 3).astype(int)
    assert ((px[:, 2] > 2 * px[:, :2].max(axis=1)) & (px[:, 2] > 60)).any()
    assert memory.diagnostics == []


def test_scene_errors_carry_file_line_and_column():
    bad = "#camera 0 0 5  0 0 -1  0 1 0  0.5\n#shape_sphere 0 0 0 zero 1\n"
    with pytest.raises(prism.SceneError) as caught:
        prism.render(bad, files={}, name="bad.ray", width=8, height=8)
    text = str(caught.value)
    assert text.startswith("bad.ray:2:"), text
    assert ": error: " in text
    last = caught.value.diagnostics[-1]
    assert (last.severity, last.path, last.line) == ("error", "bad.ray", 2)
    assert last.source_line == "#shape_sphere 0 0 0 zero 1"
    assert last.column == int(text.split(":")[2])


def test_strict_turns_warnings_into_errors():
    # A texture that is not among the files: a warning, or with strict an error.
    text = MAIN.replace("#ray_file parts/floor.ray\n#ray_file_instance 0\n", "")
    text = text.replace("#material", "#texture missing.bmp\n#material", 1)
    scene = prism.load(text, files={}, name="main.ray")
    assert [d.severity for d in scene.diagnostics] == ["warning"]
    assert "missing.bmp" in scene.diagnostics[0].message
    with pytest.raises(prism.SceneError) as caught:
        prism.load(text, files={}, name="main.ray", strict=True)
    assert "--strict" in str(caught.value)


def test_load_tells_what_prism_info_tells():
    files = {"parts/floor.ray": FLOOR, "parts/checker.ppm": CHECKER}
    info = prism.load(MAIN, files=files, name="main.ray").info()
    assert info["format"].startswith(".ray dialect c")
    assert info["triangles"] == 2 and info["shapes"]["sphere"] == 1
    assert info["lights"] == {"directional": 1}
    roles = sorted(f["role"] for f in info["files"])
    assert roles == ["include", "scene", "texture"]
    lo, hi = info["bounds"]
    assert lo[0] == pytest.approx(-3) and hi[1] == pytest.approx(1.8)
    assert info["camera"]["half_angle_deg"] == pytest.approx(np.degrees(0.4))


def test_aovs_are_raw_arrays(tmp_path):
    img = prism.render(width=32, height=24, aov="depth")
    depth = img.aov["depth"]
    assert depth.shape == (24, 32, 3) and depth.dtype == np.float32
    finite = depth[np.isfinite(depth)]
    assert finite.size > 0 and (finite > 0).all()
    img.save(tmp_path / "d.pfm", aov="depth")
    assert (tmp_path / "d.pfm").read_bytes().startswith(b"PF")
    with pytest.raises(ValueError):
        img.encode("png", aov="normal")


def test_save_is_atomic_and_follows_the_extension(tmp_path):
    img = prism.render(width=16, height=12)
    img.save(tmp_path / "a.png")
    assert (tmp_path / "a.png").read_bytes() == img.encode("png") == img._repr_png_()
    kept = tmp_path / "kept.png"
    kept.write_bytes(b"old")
    with pytest.raises(ValueError):
        img.save(tmp_path / "kept.xyz")
    assert kept.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "kept.png"]


def test_options_and_lights_match_the_command_line(tmp_path):
    opts = dict(width=40, height=30, samples=4, depth=1, shadows=False,
                camera=(0, 1, 5, 0, 1, 0, 0, 1, 0, 30),
                lights=[("point", (0, 3, 3)), ("dir", (0, -1, -1), (0.5, 0.5, 0.5))])
    img = prism.render(**opts)
    out = tmp_path / "cli.ppm"
    subprocess.run([prism_binary(), "render", "-q", "-o", out, "--width", "40", "--height", "30",
                    "--samples", "4", "--depth", "1", "--no-shadows",
                    "--camera", "0,1,5,0,1,0,0,1,0,30",
                    "--light", "point,0,3,3", "--light", "dir,0,-1,-1,0.5,0.5,0.5"], check=True)
    assert np.array_equal(img.rgb8, read_ppm(out))


def test_progress_reaches_the_pixel_count():
    seen = []
    prism.render(width=64, height=64, samples=4, progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1] == (64 * 64, 64 * 64)


def test_an_exception_in_the_progress_callback_stops_the_render():
    calls = []

    def interrupt(done, total):
        calls.append(done)
        raise KeyboardInterrupt

    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        prism.render(width=1024, height=1024, samples=64, progress=interrupt)
    assert len(calls) == 1
    assert time.monotonic() - start < 10


def test_ctrl_c_stops_a_long_render_within_a_tiles_time():
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # About a minute of work on two cores.
            prism.render(width=1024, height=1024, samples=256)
    finally:
        timer.cancel()
    assert time.monotonic() - start < 10


def test_the_gil_is_released_while_rendering():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        prism.render(width=256, height=256, samples=16)
    finally:
        stop.set()
        t.join()
    assert len(ticks) > 20


def test_two_renders_from_two_threads_overlap():
    # Each render holds the GIL only to start, to report progress (every
    # 50 ms) and to finish, so two Python threads render at once: their
    # progress reports interleave. (The test above is the stricter one: it
    # gives the interpreter no callback in which to switch threads.)
    events = []

    def run(name):
        prism.render(width=256, height=256, samples=32, threads=1,
                     progress=lambda done, total: events.append(name))

    threads = [threading.Thread(target=run, args=(n,)) for n in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    order = "".join(events)
    assert order.count("a") > 2 and order.count("b") > 2, order
    first_b, last_a = order.index("b"), order.rindex("a")
    first_a, last_b = order.index("a"), order.rindex("b")
    assert first_b < last_a and first_a < last_b, order
