"""The map-format registry: one frozen :class:`MapFormat` record per file format.

:func:`~terrapath.maps.io.load_map` and :func:`~terrapath.maps.io.save_map` choose the format by
the file's suffix (case-insensitive) through :func:`format_for`. A new format is one module in
this package that defines a ``FORMAT = MapFormat(...)`` record, plus one
``register_format(<module>.FORMAT)`` line in ``terrapath/maps/io/__init__.py``::

    FORMAT = MapFormat(
        name="esri-ascii",
        suffixes=(".asc",),
        load=load,          # (path, LoadOptions) -> GridMap
        save=None,          # or (grid, path, SaveOptions) -> None
        doc="ESRI ASCII grid (cost per metre, cellsize, xllcorner, yllcorner)",
    )

The registration order is the order in which the suffixes are listed in error messages.

>>> from pathlib import Path
>>> format_for(Path("yard.NPZ")).name
'numpy'
>>> [f.name for f in map_formats()]
['movingai', 'ros', 'numpy', 'geotiff']
>>> format_for(Path("yard.txt"))
Traceback (most recent call last):
    ...
terrapath.errors.InvalidMap: yard.txt: unknown map file extension '.txt'; expected one of .map, ...
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath

from ...errors import InvalidMap
from ..grid import GridMap

__all__ = [
    "LoadOptions",
    "MapFormat",
    "SaveOptions",
    "format_for",
    "map_formats",
    "register_format",
    "registered_suffixes",
]


@dataclass(frozen=True)
class LoadOptions:
    """The keywords of :func:`~terrapath.maps.io.load_map`, as every loader receives them.

    The four costs (per metre) are already validated; ``resolution_m`` and ``origin_m`` are the
    caller's overrides as given (``None``: the file's own, or the format's default), which each
    loader checks together with the file's values so that the message names the file.
    """

    free_cost: float
    occupied_cost: float
    unknown_cost: float
    max_cost: float
    resolution_m: float | None = None
    origin_m: Sequence[float] | None = None


@dataclass(frozen=True)
class SaveOptions:
    """The format-specific keywords of :func:`~terrapath.maps.io.save_map` (ROS YAML uses them)."""

    mode: str = "trinary"
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196
    bits: int = 8


Loader = Callable[[FsPath, LoadOptions], GridMap]
Saver = Callable[[GridMap, FsPath, SaveOptions], None]


@dataclass(frozen=True)
class MapFormat:
    """One map file format.

    Attributes
    ----------
    name : str
        Short unique name (``"movingai"``).
    suffixes : tuple of str
        Lower-case file suffixes with their dot (``(".map",)``), matched against
        ``Path(path).suffix.lower()``.
    load : callable
        ``load(path, options: LoadOptions) -> GridMap``; raises :class:`InvalidMap` naming the file.
    save : callable or None
        ``save(grid, path, options: SaveOptions) -> None``, or ``None`` for a read-only format.
    doc : str
        One line saying what the format is.
    """

    name: str
    suffixes: tuple[str, ...]
    load: Loader
    save: Saver | None
    doc: str

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("MapFormat.name: must be a non-empty string")
        if not self.suffixes:
            raise ValueError(f"MapFormat {self.name!r}: suffixes: expected at least one suffix")
        for s in self.suffixes:
            if not (s.startswith(".") and s.count(".") == 1 and len(s) > 1 and s == s.lower()):
                raise ValueError(
                    f"MapFormat {self.name!r}: suffixes: expected lower-case '.ext', got {s!r}"
                )


_FORMATS: dict[str, MapFormat] = {}  # name -> format, in registration order
_BY_SUFFIX: dict[str, MapFormat] = {}


def register_format(fmt: MapFormat) -> MapFormat:
    """Add ``fmt`` to the registry and return it.

    Raises
    ------
    ValueError
        Its name or one of its suffixes is registered already.
    """
    if fmt.name in _FORMATS:
        raise ValueError(f"map format {fmt.name!r} is registered already")
    taken = [s for s in fmt.suffixes if s in _BY_SUFFIX]
    if taken:
        raise ValueError(
            f"map format {fmt.name!r}: suffix {taken[0]!r} belongs to {_BY_SUFFIX[taken[0]].name!r}"
        )
    _FORMATS[fmt.name] = fmt
    for s in fmt.suffixes:
        _BY_SUFFIX[s] = fmt
    return fmt


def map_formats() -> tuple[MapFormat, ...]:
    """Every registered format, in registration order."""
    return tuple(_FORMATS.values())


def registered_suffixes(*, saving: bool = False) -> tuple[str, ...]:
    """The registered suffixes in registration order (``saving``: only formats that can save)."""
    return tuple(s for f in _FORMATS.values() if f.save or not saving for s in f.suffixes)


def format_for(path: FsPath, *, saving: bool = False) -> MapFormat:
    """The format of ``path`` by its suffix.

    Raises
    ------
    InvalidMap
        Unknown suffix (the message lists the registered ones), or, with ``saving``, a format that
        can only be read.
    """
    fmt = _BY_SUFFIX.get(path.suffix.lower())
    if fmt is None:
        expected = ", ".join(registered_suffixes(saving=saving))
        raise InvalidMap(
            f"{path}: unknown map file extension {path.suffix!r}; expected one of {expected}"
        )
    if saving and fmt.save is None:
        expected = ", ".join(registered_suffixes(saving=True))
        raise InvalidMap(
            f"{path}: {fmt.name} maps can be read but not written; expected one of {expected}"
        )
    return fmt
