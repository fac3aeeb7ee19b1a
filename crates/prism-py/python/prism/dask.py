"""Distributed rendering on Dask, for the two jobs that outgrow one machine.

* :func:`render_tiled`: one big frame split into tiles, one task per tile,
  assembled into one :class:`prism.Image`, byte-identical to rendering the
  same scene and options on one machine (every pixel's samples depend on its
  coordinates only).
* :func:`render_animation`: a key-framed scene rendered at a list of times,
  one task per frame; frames are written as numbered PNG files (atomically;
  a re-run skips the frames already written and valid) or returned as
  arrays.

Both take any ``distributed.Client`` (a ``LocalCluster``, a scheduler
address, a dask-jobqueue cluster). The scene and every file it reads
(includes, textures, MTL and key files) travel with the tasks as bytes, so
workers need no shared file system, and a scene with errors raises
:class:`prism.SceneError` before any task is sent::

    from distributed import Client
    import prism.dask
    client = Client("tcp://scheduler:8786")
    img = prism.dask.render_tiled(client, "scene.ray", width=16384, height=16384, samples=16)
    img.save("big.png")
    prism.dask.render_animation(client, "walk.ray", [i / 24 for i in range(120)], "frames/")

``python -m prism.dask tile|animate ...`` runs the same from a shell.
"""

from __future__ import annotations

import os
import uuid
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _prism, _source, Image, _lights

__all__ = ["render_tiled", "render_animation", "pack"]

#: Side of the tiles a frame is cut into (a multiple of the renderer's 16).
DEFAULT_TILE = 512


def pack(scene: Any, files: Optional[Dict[str, bytes]] = None,
         name: str = "scene.ray", strict: bool = False) -> Dict[str, Any]:
    """The scene and every file it reads, as the keyword arguments of a
    render that needs no disk. Loads it once, so that a scene with errors
    raises :class:`prism.SceneError` here, before any task exists."""
    src = _source(scene, files, name)
    loaded = _prism.load(**src, strict=strict)
    if "files" not in src:
        packed = {}
        for path in loaded.files:
            if os.path.isfile(path):
                with open(path, "rb") as f:
                    packed[path] = f.read()
        src["files"] = packed
    src["resolution"] = loaded.resolution
    return src


def _size(src: Dict[str, Any], opts: Dict[str, Any]) -> Tuple[int, int]:
    own = src.get("resolution") or (640, 480)
    return opts.get("width") or own[0], opts.get("height") or own[1]


def _native_options(opts: Dict[str, Any]) -> Dict[str, Any]:
    opts = dict(opts)
    if opts.get("lights") is not None:
        opts["lights"] = _lights(opts["lights"])
    if opts.get("camera") is not None:
        opts["camera"] = tuple(opts["camera"])
    return opts


def _collect(client: Any, futures: List[Any], progress: Any) -> List[Any]:
    """The futures' results in order; ``progress(done, total)`` after each
    finishes, in the order they finish."""
    if progress is not None:
        from distributed import as_completed

        for done, _ in enumerate(as_completed(futures), 1):
            progress(done, len(futures))
    return client.gather(futures)


def _render_region(src: Dict[str, Any], region: Tuple[int, int, int, int],
                   opts: Dict[str, Any]) -> Tuple[np.ndarray, Dict[str, float]]:
    args = {k: v for k, v in src.items() if k != "resolution"}
    img = _prism.render(**args, region=region, **opts)
    return img.rgb, img.stats


def render_tiled(client: Any, scene: Any, *, files: Optional[Dict[str, bytes]] = None,
                 name: str = "scene.ray", tile: int = DEFAULT_TILE, **options: Any) -> Image:
    """Renders ``scene`` (a path, or text with ``files``) on the cluster of
    ``client``, one task per ``tile`` x ``tile`` square, and assembles the
    frame. ``options`` are those of :func:`prism.render` (``width``,
    ``height``, ``samples``, ...); ``threads`` is per task. The result has
    the bytes of ``prism.render(scene, **options)``."""
    if tile <= 0 or tile % 16:
        raise ValueError(f"tile must be a positive multiple of 16, not {tile}")
    progress = options.pop("progress", None)
    if options.get("aov") is not None:
        raise ValueError("render_tiled does not take `aov`")
    src = pack(scene, files, name, options.get("strict", False))
    width, height = _size(src, options)
    opts = _native_options({**options, "width": width, "height": height})
    regions = [(x, y, min(x + tile, width), min(y + tile, height))
               for y in range(0, height, tile) for x in range(0, width, tile)]
    # In a list: a dict given to scatter is read as {key: data}. On every
    # worker: a worker killed mid-job must not take the only copy with it.
    [shared] = client.scatter([src], hash=False, broadcast=True)
    job = uuid.uuid4().hex
    futures = [client.submit(_render_region, shared, r, opts, key=f"prism-tile-{job}-{r}")
               for r in regions]
    rgb = np.empty((height, width, 3), dtype=np.float32)
    stats: Dict[str, float] = {}
    for (x0, y0, x1, y1), (part, part_stats) in zip(regions, _collect(client, futures, progress)):
        rgb[y0:y1, x0:x1] = part
        for k, v in part_stats.items():
            stats[k] = stats.get(k, 0) + v
    return Image(_prism.image_from_rgb(rgb, stats))


def _valid_png(path: str, width: int, height: int) -> bool:
    """Whether ``path`` is a PNG of that size, completely written (it ends
    with the IEND chunk)."""
    try:
        with open(path, "rb") as f:
            head = f.read(24)
            f.seek(-12, os.SEEK_END)
            tail = f.read(12)
    except OSError:
        return False
    return (head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
            and int.from_bytes(head[16:20], "big") == width
            and int.from_bytes(head[20:24], "big") == height
            and tail[4:8] == b"IEND")


def _render_frame(src: Dict[str, Any], time: float, opts: Dict[str, Any],
                  path: Optional[str]) -> Any:
    if path is not None and _valid_png(path, opts["width"], opts["height"]):
        return path
    args = {k: v for k, v in src.items() if k != "resolution"}
    native = _prism.render(**args, time=time, **opts)
    if path is None:
        return native.rgb8
    Image(native).save(path)
    return path


def render_animation(client: Any, scene: Any, frames: Sequence[float],
                     out_dir: Optional[str] = None, *, files: Optional[Dict[str, bytes]] = None,
                     name: str = "scene.ray", pattern: str = "frame_{:04d}.png",
                     **options: Any) -> List[Any]:
    """Renders ``scene`` at each time of ``frames`` (seconds, as
    ``prism render --time``), one task per frame. With ``out_dir`` frame
    ``i`` is written to ``out_dir/pattern.format(i)`` and the paths are
    returned (frames already there and complete are not rendered again);
    without, the H x W x 3 ``uint8`` arrays."""
    progress = options.pop("progress", None)
    for bad in ("time", "aov"):
        if options.get(bad) is not None:
            raise ValueError(f"render_animation does not take `{bad}`")
    src = pack(scene, files, name, options.get("strict", False))
    width, height = _size(src, options)
    opts = _native_options({**options, "width": width, "height": height})
    if out_dir is not None:
        os.makedirs(out_dir, exist_ok=True)
    # In a list: a dict given to scatter is read as {key: data}. On every
    # worker: a worker killed mid-job must not take the only copy with it.
    [shared] = client.scatter([src], hash=False, broadcast=True)
    job = uuid.uuid4().hex
    futures = []
    for i, t in enumerate(frames):
        path = os.path.join(out_dir, pattern.format(i)) if out_dir is not None else None
        futures.append(client.submit(_render_frame, shared, float(t), opts, path,
                                     key=f"prism-frame-{job}-{i}"))
    return _collect(client, futures, progress)


def _frames(spec: str) -> range:
    parts = [int(p) for p in spec.split(":")]
    if len(parts) not in (2, 3):
        raise ValueError(f"--frames takes START:STOP[:STEP], not {spec!r}")
    return range(*parts)


def _bar() -> Any:
    """A tqdm bar over the tasks when tqdm is installed, else a line per
    tenth."""
    try:
        from tqdm import tqdm
    except ImportError:
        def report(done: int, total: int) -> None:
            if done == total or done % max(1, total // 10) == 0:
                print(f"{done}/{total} tasks", flush=True)
        return report
    state: Dict[str, Any] = {}

    def update(done: int, total: int) -> None:
        bar = state.setdefault("bar", tqdm(total=total, unit="task"))
        bar.update(done - bar.n)
        if done == total:
            bar.close()
    return update


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m prism.dask tile|animate SCENE ...``"""
    import argparse

    from distributed import Client, LocalCluster

    p = argparse.ArgumentParser(prog="python -m prism.dask", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    for name in ("tile", "animate"):
        s = sub.add_parser(name)
        s.add_argument("scene")
        s.add_argument("--scheduler", help="a scheduler's address; a LocalCluster when left out")
        s.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes")
        s.add_argument("--width", type=int)
        s.add_argument("--height", type=int)
        s.add_argument("--samples", type=int, default=1)
        s.add_argument("--depth", type=int, default=5)
    sub.choices["tile"].add_argument("-o", "--output", default="prism.png")
    sub.choices["tile"].add_argument("--tile", type=int, default=DEFAULT_TILE)
    sub.choices["animate"].add_argument("--frames", required=True, help="START:STOP[:STEP]")
    sub.choices["animate"].add_argument("--fps", type=float, default=24.0)
    sub.choices["animate"].add_argument("--out", required=True, help="folder for the frames")
    args = p.parse_args(argv)
    cluster = None if args.scheduler else LocalCluster(n_workers=args.workers,
                                                       threads_per_worker=1)
    with Client(args.scheduler or cluster) as client:
        opts = dict(width=args.width, height=args.height, samples=args.samples, depth=args.depth,
                    progress=_bar())
        if args.command == "tile":
            img = render_tiled(client, args.scene, tile=args.tile, **opts)
            img.save(args.output)
            print(f"{args.output}: {img.width}x{img.height}")
        else:
            frames = _frames(args.frames)
            paths = render_animation(client, args.scene, [i / args.fps for i in frames],
                                     args.out, pattern="frame_{:04d}.png", **opts)
            print(f"{len(paths)} frames in {args.out}")
    if cluster is not None:
        cluster.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
