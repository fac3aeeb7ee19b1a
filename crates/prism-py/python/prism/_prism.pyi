from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

class SceneError(Exception):
    diagnostics: List["Diagnostic"]

class Diagnostic:
    severity: str
    message: str
    path: Optional[str]
    line: Optional[int]
    column: Optional[int]
    source_line: Optional[str]
    notes: List[str]
    text: str

class Image:
    rgb8: Any
    rgb: Any
    aov: Dict[str, Any]
    stats: Dict[str, float]
    diagnostics: List[Diagnostic]
    width: int
    height: int
    def encode(self, format: str, aov: Optional[str] = ...) -> bytes: ...
    def _repr_png_(self) -> bytes: ...

class Scene:
    diagnostics: List[Diagnostic]
    def info(self) -> Dict[str, Any]: ...

def render(
    path: Optional[str] = ..., text: Optional[bytes] = ..., name: str = ...,
    files: Optional[Dict[str, bytes]] = ..., *, width: Optional[int] = ...,
    height: Optional[int] = ..., samples: int = ..., depth: int = ..., cutoff: float = ...,
    shadows: bool = ..., light_samples: int = ..., time: float = ...,
    camera: Optional[Tuple[float, ...]] = ...,
    lights: Optional[List[Tuple[str, Tuple[float, float, float], Optional[Tuple[float, float, float]]]]] = ...,
    threads: Optional[int] = ..., aov: Optional[str] = ..., strict: bool = ...,
    progress: Optional[Callable[[int, int], Any]] = ...,
) -> Image: ...

def load(
    path: Optional[str] = ..., text: Optional[bytes] = ..., name: str = ...,
    files: Optional[Dict[str, bytes]] = ..., *, strict: bool = ...,
) -> Scene: ...
