#!/usr/bin/env python3
"""The Python package's costs over the library's own work.

* call overhead: `prism.render` of the built-in scene at 64x64, wall time of
  the Python call over the library's load + build + render seconds (its
  `stats`), median of `--calls`;
* hand-off: the same for a 3840x2160 frame at depth 0 (the extra is making
  the 8-bit copy and handing both arrays to numpy);
* Dask: a 48-frame animation on a LocalCluster of one and of two worker
  processes (one thread each), frames per second, and the wall per frame
  on one worker beside the same frame rendered in this process (the
  difference is the per-task overhead);
* a tiled frame (`--tiled 8192`, the built-in scene at depth 0) on two
  workers: its wall beside `prism.render` of the same frame in this
  process, and the assembly alone (the tiles' arrays copied into the frame
  and the frame made an Image, as `render_tiled` does once the tiles are
  back), timed on arrays of the tiles' shapes.

Run with the package installed (`pip install ./crates/prism-py[dask]`):
    python3 bench/python.py --calls 50
"""

import argparse
import os
import statistics
import time

import prism

ANIMATED = """#camera 0 0 6  0 0 -1  0 1 0  0.8
#light_dir 0.2 0.2 0.2  1 1 1  1 1 1  -1 -1 -1
#material 0 0 0  0.2 0.2 0.2  0.8 0.3 0.2  0.3 0.3 0.3 20  0 0 0  1  -1 !m!
#key_file move.key
#dynamic_affine slide
  #shape_sphere 0  0 0 0  0.7
"""
MOVE = b"""#DOFS 1 slide
#DURATION 2
#FRAMES 2
1 0 0 0  0 1 0 0  0 0 1 0  -1 0 0 1
1 0 0 0  0 1 0 0  0 0 1 0  1 0 0 1
"""


def overhead(calls, **opts):
    ratios, extra = [], []
    for _ in range(calls):
        t0 = time.perf_counter()
        img = prism.render(**opts)
        wall = time.perf_counter() - t0
        s = img.stats
        lib = s["load_seconds"] + s["build_seconds"] + s["render_seconds"]
        ratios.append(wall / lib)
        extra.append(wall - lib)
        # Freed here, outside the timed call: otherwise the next call's
        # wall would include returning this frame's arrays to the system.
        del img
    return statistics.median(ratios), statistics.median(extra)


def animation(workers, frames, size):
    import distributed
    import prism.dask

    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
    try:
        with distributed.Client(cluster) as client:
            times = [i / 24 for i in range(frames)]
            opts = dict(files={"move.key": MOVE}, name="a.ray", width=size, height=size,
                        samples=4, threads=1)
            prism.dask.render_animation(client, ANIMATED, times[:2], **opts)  # warm-up
            t0 = time.perf_counter()
            prism.dask.render_animation(client, ANIMATED, times, **opts)
            wall = time.perf_counter() - t0
    finally:
        cluster.close()
    local = []
    for t in times[:8]:
        t0 = time.perf_counter()
        prism.render(ANIMATED, time=t, **opts)
        local.append(time.perf_counter() - t0)
    return wall, statistics.median(local)


def tiled(size):
    import distributed
    import numpy as np
    import prism.dask
    from prism import _prism

    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40,
                                       memory_limit=0)
    try:
        with distributed.Client(cluster) as client:
            prism.dask.render_tiled(client, None, width=512, height=512, depth=0)  # warm-up
            t0 = time.perf_counter()
            img = prism.dask.render_tiled(client, None, width=size, height=size, depth=0)
            wall = time.perf_counter() - t0
            del img
    finally:
        cluster.close()
    t0 = time.perf_counter()
    img = prism.render(width=size, height=size, depth=0, threads=2)
    local = time.perf_counter() - t0
    del img
    tile = prism.dask.DEFAULT_TILE
    regions = [(x, y, min(x + tile, size), min(y + tile, size))
               for y in range(0, size, tile) for x in range(0, size, tile)]
    parts = [np.random.default_rng(0).random((y1 - y0, x1 - x0, 3), dtype=np.float32)
             for (x0, y0, x1, y1) in regions]
    t0 = time.perf_counter()
    rgb = np.empty((size, size, 3), dtype=np.float32)
    for (x0, y0, x1, y1), part in zip(regions, parts):
        rgb[y0:y1, x0:x1] = part
    copied = time.perf_counter() - t0
    _prism.image_from_rgb(rgb, {})
    assembled = time.perf_counter() - t0
    return wall, local, copied, assembled, len(regions)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--calls", type=int, default=50)
    p.add_argument("--frames", type=int, default=48)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--tiled", type=int, default=8192)
    args = p.parse_args()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"CPU: {cpu}, {os.cpu_count()} cores")
    r, e = overhead(args.calls, width=64, height=64)
    print(f"64x64 built-in scene: Python wall / library time {r:.3f} (median), {e * 1e3:.3f} ms extra")
    r, e = overhead(max(3, args.calls // 10), width=3840, height=2160, depth=0)
    print(f"3840x2160 depth 0: Python wall / library time {r:.3f}, {e * 1e3:.1f} ms extra (hand-off)")
    one, frame = animation(1, args.frames, args.size)
    two, _ = animation(2, args.frames, args.size)
    print(f"{args.frames}-frame animation {args.size}², 4 samples: 1 worker {one:.2f} s "
          f"({args.frames / one:.1f} frames/s), 2 workers {two:.2f} s ({args.frames / two:.1f} "
          f"frames/s): {one / two:.2f}x; per task on one worker {one / args.frames * 1e3:.1f} ms "
          f"against {frame * 1e3:.1f} ms for the same frame rendered in this process")
    wall, local, copied, assembled, tiles = tiled(args.tiled)
    print(f"{args.tiled}² tiled frame, depth 0, {tiles} tiles on 2 workers: {wall:.2f} s against "
          f"{local:.2f} s for prism.render on 2 threads here; assembly {assembled:.2f} s "
          f"({copied:.2f} s of it placing the tiles)")


if __name__ == "__main__":
    main()
