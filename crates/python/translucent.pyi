"""translucent: a CPU renderer for translucent materials, from Python.

Scenes are edited through the description the CLI builds from (the TOML file's keys), renders
return float32 numpy arrays with the GIL released, and ``Image.write`` writes the CLI's EXR.
See docs/python.md.

    import translucent as tl
    scene = tl.load("volumes/jade_studio.toml")
    scene.render_settings.spp = 16
    img = scene.render(threads=8, progress=True)
    img.write("out.exr")
"""

import os
from typing import Any, Callable, Iterator, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
Progress = Union[bool, None, Callable[[int, int], Any]]
FloatArray = npt.NDArray[np.float32]

class Error(Exception):
    """The base class of translucent's errors."""

class SceneError(Error):
    """A scene that does not parse or validate, or a scene file that cannot be read. The message
    is the CLI's: it names the file, line and key, or the edit that set the key."""

    file: str
    """The scene file, or the edit (``render.spp = 0``) that set the key."""
    line: int
    """1-based line, 0 when unknown."""
    col: int
    """1-based column, 0 when unknown."""
    key: str
    """The key path (``render.spp``), empty when the error is about no one key."""

class PrepareError(Error):
    """The prepare stage failed: a field or light that cannot be baked, a folder that cannot be
    created."""

class CacheError(PrepareError):
    """A cache file could not be read, written, locked or baked, or a cache the scene names is
    stale."""

class ImageError(Error):
    """An EXR or PNG could not be written."""

class NotEnoughMemory(Error):
    """The render would not fit in the available memory."""

def load(path: PathLike) -> Scene:
    """Loads a scene file (TOML) and validates it; relative paths resolve against its folder."""

def from_toml(text: str, path: PathLike | None = None) -> Scene:
    """A scene from TOML text; ``path`` names it in errors and relative paths resolve against
    its folder (default: ``<string>`` in the working folder)."""

def from_dict(d: dict[str, Any], path: PathLike | None = None) -> Scene:
    """A scene from a dict of the file's tables (``{"camera": {...}, "lights": [{...}]}``)."""

def write_png(path: PathLike, pixels: FloatArray, exposure: float = 0.0) -> None:
    """Writes an (H, W, 3) or (H, W, 4) float32 array of linear RGB(A) as an sRGB PNG at
    ``exposure`` stops, as the CLI writes its PNG (alpha is dropped)."""

class Section:
    """A table or an array of tables of a scene's description (``scene.materials["jade"]``,
    ``scene.lights[0]``). Attributes and items read the keys below it (tables as sections,
    other values as Python values) and assigning one edits the scene; ``del`` removes a key,
    so its default applies."""

    @property
    def key(self) -> str:
        """The key path of this section (``materials.jade``)."""
    def to_dict(self) -> Any:
        """The section as a dict (a list for an array of tables)."""
    def keys(self) -> list[Any]:
        """A table's keys, or an array's indices."""
    def __getattr__(self, name: str) -> Any: ...
    def __setattr__(self, name: str, value: Any) -> None: ...
    def __delattr__(self, name: str) -> None: ...
    def __getitem__(self, key: str | int) -> Any: ...
    def __setitem__(self, key: str | int, value: Any) -> None: ...
    def __delitem__(self, key: str | int) -> None: ...
    def __contains__(self, key: str) -> bool: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[Any]: ...

class Scene:
    """A scene description, every default filled in, and the edits made to it. An edit sets a
    key as the TOML file would hold it (a value of the wrong type raises ``SceneError`` at
    once); the next build (``validate``, ``render``, ``bake``, ``info``) checks it with the
    file's ranges and names the edit in its errors."""

    @staticmethod
    def load(path: PathLike) -> Scene:
        """Loads a scene file (as ``translucent.load``)."""
    @staticmethod
    def from_toml(text: str, path: PathLike | None = None) -> Scene:
        """A scene from TOML text (as ``translucent.from_toml``)."""
    @staticmethod
    def from_dict(d: dict[str, Any], path: PathLike | None = None) -> Scene:
        """A scene from a dict (as ``translucent.from_dict``)."""
    @staticmethod
    def default() -> Scene:
        """The built-in default scene (``translucent render`` without a scene file)."""

    @property
    def render_settings(self) -> Section:
        """``[render]``: ``scene.render_settings.spp = 16``."""
    @property
    def camera(self) -> Section:
        """``[camera]``."""
    @property
    def materials(self) -> Section:
        """``[materials]``: ``scene.materials["jade"].g = 0.5``."""
    @property
    def lights(self) -> Section:
        """``[[lights]]``: ``scene.lights[0].power = [1, 1, 1]``."""
    @property
    def objects(self) -> Section:
        """``[[objects]]``."""
    @property
    def resolution(self) -> tuple[int, int]:
        """``(width, height)`` of the current description."""
    @property
    def fingerprint(self) -> str:
        """The scene's identity (32 hex digits): its description and the files it names."""
    @property
    def edits(self) -> list[tuple[str, str]]:
        """The edits so far, ``(key, edit)`` in order."""

    def get(self, key: str) -> Any:
        """The value at a key path (``"render.spp"``, ``"lights[0].power"``)."""
    def set(self, key: str, value: Any) -> None:
        """Sets the value at a key path (``None`` removes the key)."""
    def validate(self) -> None:
        """Builds the scene as a render would, raising ``SceneError``."""
    def info(self) -> str:
        """The text of ``translucent info``."""
    def to_dict(self) -> dict[str, Any]:
        """The description as a dict, every default filled in."""
    def to_toml(self) -> str:
        """The description as TOML text."""
    def render(
        self,
        threads: int | None = None,
        progress: Progress = None,
        integrator: str = "fast",
        max_scatter: int | None = None,
        cache: str = "auto",
        light_cache: str = "auto",
        frame: int | None = None,
        crop: tuple[int, int, int, int] | None = None,
    ) -> Image:
        """Renders the scene as ``translucent render`` does, with the GIL released.

        threads: worker threads (default: all cores). progress: ``True`` for a bar on
        ``sys.stderr``, or a callable ``(rows_done, rows_total)`` called on this thread.
        integrator: ``"fast"`` or ``"reference"`` (with ``max_scatter``). cache, light_cache:
        ``"auto"``, ``"off"`` or a folder (``--cache``, ``--light-cache``). frame: the camera
        animation's frame K. crop: ``(x0, y0, x1, y1)``, the pixels ``x0 <= x < x1``,
        ``y0 <= y < y1``.

        Ctrl-C (``KeyboardInterrupt``) or an exception raised by ``progress`` cancels the
        render between rows and is raised.
        """
    def bake(
        self, output: PathLike | None = None, threads: int | None = None, light_caches: bool = True
    ) -> list[dict[str, Any]]:
        """Bakes the density, colour and light caches into ``output`` (default: where
        ``cache="auto"`` looks), as ``translucent bake``; one dict per cache (``cache``,
        ``object``, ``material`` or ``light``, ``path``, ``baked``, ``seconds``,
        ``file_bytes``)."""

class Image:
    """A render as read-only float32 arrays, row-major, top row first."""

    @property
    def beauty(self) -> FloatArray:
        """RGBA, (H, W, 4), linear."""
    @property
    def layers(self) -> dict[str, FloatArray]:
        """``combined`` (a view of the beauty's RGB), ``surface``, ``single``, ``multiple``,
        ``unscattered``: each (H, W, 3)."""
    @property
    def aovs(self) -> dict[str, FloatArray]:
        """``A`` (alpha) and those ``render.aovs`` asks for: ``Z``, ``id`` (H, W); ``P``, ``N``,
        ``albedo`` (H, W, 3); ``CryptoObject00`` ... ``CryptoMaterial02`` (H, W, 4) and the
        previews ``CryptoObject``, ``CryptoMaterial`` (H, W, 3); with
        ``render.noise_target``, ``adaptive`` (each pixel's sample count) (H, W)."""
    @property
    def lights(self) -> dict[str, FloatArray]:
        """The light groups (``render.aovs`` with ``lights``): (H, W, 3) per light by name, and
        ``background``."""
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def elapsed(self) -> float:
        """Wall time of the render stage, seconds."""
    @property
    def conversion_seconds(self) -> float:
        """Seconds spent turning the film into arrays."""
    @property
    def stats(self) -> dict[str, int]:
        """The render's counters (``render --stats``)."""
    def write(self, path: PathLike, reproducible: bool = False) -> None:
        """Writes ``OUT.exr`` (every layer and channel, the CLI's header; without the render
        time when ``reproducible``, as ``--reproducible``) or ``OUT.png`` (sRGB)."""
