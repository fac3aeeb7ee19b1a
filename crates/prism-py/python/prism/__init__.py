"""prism: the Whitted ray tracer of the graphics courses, from Python.

Reads every ``.ray`` dialect the courses use, NFF, OBJ and PLY, and renders
exactly the pixels of ``prism render`` (the same library entry point)::

    import prism
    img = prism.render("scene.ray", width=320, height=240)
    img.rgb8            # H x W x 3 uint8, row 0 at the top
    img.rgb             # H x W x 3 float32, linear, unclamped
    img.save("out.png")
    img                 # a notebook cell shows the picture

    prism.render(text, files={"parts/floor.ray": b"...", "wood.bmp": data})

A scene that cannot be read raises :class:`SceneError`, whose ``str()`` is the
compiler-style ``file:line:col`` text of the command line and whose
``.diagnostics`` lists every problem. Ctrl-C stops a render within a tile.
"""

from __future__ import annotations

import os
import tempfile
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

from . import _prism
from ._prism import Diagnostic, Scene, SceneError

__all__ = ["render", "load", "Image", "Scene", "Diagnostic", "SceneError"]

PathLike = Union[str, "os.PathLike[str]"]
Progress = Union[bool, Callable[[int, int], Any], None]
LightSpec = Tuple[str, Sequence[float], Optional[Sequence[float]]]


def _source(scene: Union[PathLike, bytes, None], files: Optional[Mapping[str, bytes]],
            name: str) -> Dict[str, Any]:
    """Whether ``scene`` is a path or scene text, as the native calls take it.

    A ``Path`` is a path; so is a string without a line break, when no
    ``files`` are given or it is one of their names (read from them). Bytes
    and any other string are the text of a scene named ``name``. ``None`` is
    the built-in scene.
    """
    out: Dict[str, Any] = {"name": name}
    if files is not None:
        out["files"] = {str(k): bytes(v) for k, v in files.items()}
    if scene is None:
        return out
    if isinstance(scene, bytes):
        out["text"] = scene
    elif isinstance(scene, os.PathLike):
        out["path"] = os.fspath(scene)
    elif isinstance(scene, str):
        if "\n" not in scene and (files is None or scene in files):
            out["path"] = scene
        else:
            out["text"] = scene.encode("utf-8")
    else:
        raise TypeError(f"scene must be a path, text or bytes, not {type(scene).__name__}")
    return out


def _progress_callback(progress: Progress) -> Optional[Callable[[int, int], Any]]:
    if progress is None or progress is False:
        return None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return None
        bar: Dict[str, Any] = {}

        def update(done: int, total: int) -> None:
            if "bar" not in bar:
                bar["bar"] = tqdm(total=total, unit="px", unit_scale=True)
            b = bar["bar"]
            b.update(done - b.n)
            if done >= total:
                b.close()

        return update
    return progress


def _lights(lights: Sequence[LightSpec]) -> list:
    out = []
    for kind, xyz, *rest in lights:
        color = rest[0] if rest else None
        out.append((kind, tuple(xyz), tuple(color) if color is not None else None))
    return out


class Image:
    """A rendered image.

    ``rgb8``: H x W x 3 ``uint8`` as 8-bit files store it (SPEC 5, no gamma);
    ``rgb``: H x W x 3 ``float32``, linear and unclamped; ``aov``: the
    auxiliary image asked for, by name (raw values); ``stats``: rays per kind
    and seconds per step; ``diagnostics``: the load's warnings.
    """

    def __init__(self, native: Any) -> None:
        self._native = native

    @property
    def rgb8(self) -> Any:
        return self._native.rgb8

    @property
    def rgb(self) -> Any:
        return self._native.rgb

    @property
    def aov(self) -> Dict[str, Any]:
        return self._native.aov

    @property
    def stats(self) -> Dict[str, float]:
        return self._native.stats

    @property
    def diagnostics(self) -> list:
        return self._native.diagnostics

    @property
    def width(self) -> int:
        return self._native.width

    @property
    def height(self) -> int:
        return self._native.height

    def encode(self, format: str = "png", aov: Optional[str] = None) -> bytes:
        """The bytes of the image (or of its AOV) as ``png``, ``ppm``, ``bmp``,
        ``pfm`` or ``exr``."""
        return self._native.encode(format, aov)

    def save(self, path: PathLike, aov: Optional[str] = None) -> None:
        """Writes the image to ``path``, the format from its extension, all
        or nothing: a temporary file beside it, then renamed over it."""
        path = os.fspath(path)
        ext = os.path.splitext(path)[1].lstrip(".").lower() or "png"
        data = self.encode(ext, aov)
        folder = os.path.dirname(os.path.abspath(path))
        fd, temp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                                    dir=folder)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.replace(temp, path)
        except BaseException:
            try:
                os.unlink(temp)
            except OSError:
                pass
            raise

    def _repr_png_(self) -> bytes:
        return self._native._repr_png_()

    def __repr__(self) -> str:
        return f"<prism.Image {self.width}x{self.height}>"


def render(
    scene: Union[PathLike, bytes, None] = None,
    *,
    files: Optional[Mapping[str, bytes]] = None,
    name: str = "scene.ray",
    width: Optional[int] = None,
    height: Optional[int] = None,
    samples: int = 1,
    depth: int = 5,
    cutoff: float = 1e-4,
    shadows: bool = True,
    light_samples: int = 1,
    time: float = 0.0,
    camera: Optional[Sequence[float]] = None,
    lights: Optional[Sequence[LightSpec]] = None,
    threads: Optional[int] = None,
    aov: Optional[str] = None,
    strict: bool = False,
    progress: Progress = None,
) -> Image:
    """Renders a scene with the options of ``prism render``, the same bytes.

    ``scene``: a path, or scene text (with ``files={name: bytes}`` holding
    what it includes: other scene files, textures, MTL and key files; then
    nothing is read from disk), or ``None`` for the built-in scene.
    ``camera``: ``(ex, ey, ez, lx, ly, lz, ux, uy, uz, half_angle_deg)``.
    ``lights`` replace the scene's: ``("point", (x, y, z), (r, g, b))`` or
    ``("dir", (dx, dy, dz), (r, g, b))``, colour optional.
    ``aov``: ``"depth"``, ``"normal"`` or ``"id"``.
    ``progress``: a callable ``(pixels_done, pixels_total)``, or ``True`` for a
    tqdm bar when tqdm is installed.
    """
    native = _prism.render(
        **_source(scene, files, name),
        width=width, height=height, samples=samples, depth=depth, cutoff=cutoff,
        shadows=shadows, light_samples=light_samples, time=time,
        camera=tuple(camera) if camera is not None else None,
        lights=_lights(lights) if lights is not None else None,
        threads=threads, aov=aov, strict=strict,
        progress=_progress_callback(progress),
    )
    return Image(native)


def load(scene: Union[PathLike, bytes], *, files: Optional[Mapping[str, bytes]] = None,
         name: str = "scene.ray", strict: bool = False) -> Scene:
    """Reads a scene without rendering it: ``.info()`` is what ``prism info``
    tells (dialect, counts, bounds, camera, files), ``.diagnostics`` its
    warnings. Raises :class:`SceneError` on an error."""
    return _prism.load(**_source(scene, files, name), strict=strict)
