"""prism.dask on a LocalCluster of two worker processes: tiled frames and
animations equal local renders byte for byte, files travel with the tasks,
errors come before any task, a killed worker costs only its tasks."""

import os
import signal
from pathlib import Path

import numpy as np
import pytest

import prism

import distributed  # the optional extra dask[distributed]; test.sh installs it
import prism.dask

SHARED = Path(os.environ.get("PRISM_SHARED", Path(__file__).resolve().parents[4] / "shared"))

ANIMATED = """#camera 0 0 6  0 0 -1  0 1 0  0.8
#light_dir 0.2 0.2 0.2  1 1 1  1 1 1  -1 -1 -1
#material 0 0 0  0.2 0.2 0.2  0.8 0.3 0.2  0.3 0.3 0.3 20  0 0 0  1  -1 !m!
#key_file move.key
#dynamic_affine slide
  #shape_sphere 0  0 0 0  0.7
"""

# Two key frames one second apart: the sphere slides from x = -1 to x = 1.
MOVE = b"""#DOFS 1 slide
#DURATION 1
#FRAMES 2
1 0 0 0  0 1 0 0  0 0 1 0  -1 0 0 1
1 0 0 0  0 1 0 0  0 0 1 0  1 0 0 1
"""


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_a_tiled_frame_is_the_local_render(client):
    opts = dict(width=200, height=150, samples=4)
    tiled = prism.dask.render_tiled(client, None, tile=64, **opts)
    local = prism.render(**opts)
    assert np.array_equal(tiled.rgb8, local.rgb8)
    assert np.array_equal(tiled.rgb, local.rgb)
    assert tiled.stats["camera_rays"] == local.stats["camera_rays"]
    assert tiled.encode("png") == local.encode("png")


def test_scene_files_travel_with_the_tasks(client, tmp_path):
    # lens.ray includes two files, one of them textured with a JPEG.
    scene = SHARED / "scenes/public/aarxa__RayForge-CPP-Ray-Tracing-Engine/lens.ray"
    assert scene.exists(), f"the shared corpus is missing at {SHARED}"
    packed = prism.dask.pack(str(scene))
    names = sorted(os.path.basename(p) for p in packed["files"])
    assert names == ["_lens.ray", "_square.ray", "checker.jpg", "lens.ray"]
    # Workers read nothing from disk: render from a copy whose files are gone.
    opts = dict(width=96, height=96, camera=(0, 2.2, 5, 0, 1, 0, 0, 1, 0, 15))
    local = prism.render(scene, **opts)
    tiled = prism.dask.render_tiled(client, packed["path"], files=packed["files"], tile=32, **opts)
    assert np.array_equal(tiled.rgb8, local.rgb8)


def test_an_animation_is_the_local_renders(client, tmp_path):
    files = {"move.key": MOVE}
    # Time wraps at the key file's duration (1 s): 24 frames of one loop.
    times = [i / 24 for i in range(24)]
    frames = prism.dask.render_animation(client, ANIMATED, times, files=files, name="a.ray",
                                         width=48, height=32)
    assert len(frames) == 24
    for t, frame in zip(times, frames):
        local = prism.render(ANIMATED, files=files, name="a.ray", width=48, height=32, time=t)
        assert np.array_equal(frame, local.rgb8), t
    # The sphere moved.
    assert not np.array_equal(frames[0], frames[-1])

    out = tmp_path / "frames"
    paths = prism.dask.render_animation(client, ANIMATED, times, str(out), files=files,
                                        name="a.ray", width=48, height=32)
    assert [os.path.basename(p) for p in paths] == [f"frame_{i:04d}.png" for i in range(24)]
    first = Path(paths[0]).read_bytes()
    assert first == prism.render(ANIMATED, files=files, name="a.ray", width=48, height=32,
                                 time=0.0).encode("png")
    # A re-run renders only what is missing or broken.
    stamps = {p: os.stat(p).st_mtime_ns for p in paths}
    Path(paths[5]).unlink()
    Path(paths[6]).write_bytes(first[:100])
    again = prism.dask.render_animation(client, ANIMATED, times, str(out), files=files,
                                        name="a.ray", width=48, height=32)
    assert again == paths
    changed = [p for p in paths if os.stat(p).st_mtime_ns != stamps.get(p)]
    assert sorted(changed) == sorted([paths[5], paths[6]])


def test_scene_errors_come_before_any_task(client):
    # By key, not by count: the earlier tests' tasks may still be leaving
    # the scheduler while this one runs.
    before = set(client.cluster.scheduler.tasks)
    with pytest.raises(prism.SceneError) as caught:
        prism.dask.render_tiled(client, "#shape_sphere 0 0 0 zero 1\n", files={}, name="bad.ray")
    assert "bad.ray:1:" in str(caught.value)
    assert set(client.cluster.scheduler.tasks) <= before


def test_a_worker_killed_mid_job_costs_only_its_tasks(tmp_path):
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=50)
    try:
        with distributed.Client(cluster) as c:
            opts = dict(width=256, height=256, samples=64, threads=1)
            done, killed = [], []

            def kill_one_after_the_first_tile(n, total):
                done.append(n)
                if n == 1:
                    victim = next(iter(cluster.workers.values()))
                    killed.append(victim.process.process.pid)
                    os.kill(killed[0], signal.SIGKILL)

            tiled = prism.dask.render_tiled(c, None, tile=32, progress=kill_one_after_the_first_tile,
                                            **opts)
            assert done[-1] == 64
            # A worker was killed with 63 of the 64 tiles left (its Nanny starts
            # a new one; the scheduler gives its tasks to the living).
            assert killed and len(done) == 64
    finally:
        cluster.close()
    local = prism.render(**opts)
    assert np.array_equal(tiled.rgb8, local.rgb8)
