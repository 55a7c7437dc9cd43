"""NumPy maps: ``.npy`` (a bare 2-D cost array) and ``.npz`` (``cost`` plus optional
``resolution``, ``origin``, ``crs`` and one ``layer_<name>`` array per layer, e.g.
``layer_elevation``).

A ``.npy`` file holds no geometry (resolution 1 m and origin (0, 0) unless ``load_map`` is told
otherwise); ``.npz`` keeps everything a :class:`~terrapath.maps.grid.GridMap` has. Rows are stored
as in the grid (row 0 is the south edge).

>>> import tempfile
>>> from pathlib import Path
>>> import numpy as np
>>> from terrapath.maps.grid import GridMap
>>> from terrapath.maps.io import load_map, save_map
>>> grid = GridMap(np.array([[1.0, 2.0], [np.inf, 1.5]]), resolution=0.25, origin=(10.0, 20.0))
>>> with tempfile.TemporaryDirectory() as tmp:
...     save_map(grid, Path(tmp) / "yard.npz")
...     save_map(grid, Path(tmp) / "yard.npy")
...     full, bare = load_map(Path(tmp) / "yard.npz"), load_map(Path(tmp) / "yard.npy")
>>> full == grid, bare.resolution, bare.origin
(True, 1.0, (0.0, 0.0))
>>> bare.cost
array([[1. , 2. ],
       [inf, 1.5]])
"""

from __future__ import annotations

import math
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path as FsPath
from types import TracebackType
from typing import IO, Any

import numpy as np

from ...errors import InvalidMap
from ...limits import check_cells, max_cells, too_many_cells
from ..grid import GridMap
from ._common import check_file_head, check_geometry, make_grid
from .registry import LoadOptions, MapFormat, SaveOptions

__all__ = ["FORMAT", "NumpyArchive", "read_numpy"]

_NPY_MAGIC = b"\x93NUMPY"
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")  # a zip's first entry, or an empty zip
#: What reading a damaged NumPy file or archive raises (besides our own InvalidMap).
_READ_ERRORS = (ValueError, OSError, EOFError, zipfile.BadZipFile, zlib.error)


def _check_header(fh: IO[bytes], where: str) -> None:
    """Read the ``.npy`` header at ``fh`` and refuse, before any data is read, an array of
    Python objects or one larger than the cell limit (:mod:`terrapath.limits`)."""
    fmt = np.lib.format
    try:
        version = fmt.read_magic(fh)
        # versions 2.0 and 3.0 share the header layout (3.0 allows UTF-8 field names)
        read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        shape, _, dtype = read(fh)
    except _READ_ERRORS as exc:
        raise InvalidMap(f"{where}: not a readable .npy array header ({exc})") from None
    if dtype.hasobject:
        raise InvalidMap(
            f"{where}: holds Python objects (dtype {dtype}), which terrapath does not load: "
            "reading them would unpickle the file, which can run code; save a numeric array "
            "(e.g. arr.astype(float))"
        )
    if len(shape) == 2:
        check_cells(shape[0], shape[1], field="shape", source=where)
    elif math.prod(shape) > max_cells():
        raise too_many_cells(
            math.prod(shape), field="shape", dims=" x ".join(map(str, shape)), source=where
        )


def _read_array(fh: IO[bytes], where: str) -> np.ndarray:
    """One ``.npy`` array from a seekable stream: the header checked, then the data."""
    _check_header(fh, where)
    fh.seek(0)
    try:
        return np.lib.format.read_array(fh, allow_pickle=False)
    except _READ_ERRORS as exc:
        raise InvalidMap(f"{where}: cannot read the array ({exc})") from None


class NumpyArchive:
    """A ``.npz`` archive read member by member, each ``.npy`` header checked first.

    Like :class:`numpy.lib.npyio.NpzFile` (``files``, ``archive[key]``, a context manager),
    but a member holding Python objects or more cells than :func:`terrapath.limits.max_cells`
    is an :class:`~terrapath.errors.InvalidMap` naming the file and key before it is read, as
    is a damaged archive.
    """

    def __init__(self, path: FsPath) -> None:
        self.path = path
        try:
            self.zip = zipfile.ZipFile(path)
            names = [n for n in self.zip.namelist() if not n.endswith("/")]
        except _READ_ERRORS as exc:
            raise InvalidMap(
                f"{path}: cannot read the .npz archive ({exc}); expected a zip of .npy arrays "
                "as numpy.savez writes"
            ) from None
        self._members = {(n[:-4] if n.endswith(".npy") else n): n for n in names}

    @property
    def files(self) -> list[str]:
        """The keys (member names without ``.npy``)."""
        return list(self._members)

    def __iter__(self) -> Iterator[str]:
        return iter(self._members)

    def __getitem__(self, key: str) -> np.ndarray:
        where = f"{self.path}: {key}"
        try:
            with self.zip.open(self._members[key]) as fh:
                if fh.read(len(_NPY_MAGIC)) != _NPY_MAGIC:
                    raise InvalidMap(f"{where}: is not a .npy array (an .npz holds .npy members)")
                fh.seek(0)
                return _read_array(fh, where)
        except InvalidMap:
            raise
        except _READ_ERRORS as exc:
            raise InvalidMap(f"{where}: cannot read the array ({exc})") from None

    def close(self) -> None:
        self.zip.close()

    def __enter__(self) -> NumpyArchive:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def read_numpy(path: FsPath, what: str = "a NumPy array") -> np.ndarray | NumpyArchive:
    """The array of a ``.npy`` file or the :class:`NumpyArchive` of a ``.npz``, by the magic.

    Nothing is unpickled (``allow_pickle=False``), and nothing is read before the header says
    the array is numeric and within the cell limit; anything but a regular file (a FIFO), an
    empty file, a Git LFS pointer, a damaged archive or a file that is neither is an
    :class:`~terrapath.errors.InvalidMap` naming the file.
    """
    head = check_file_head(path, what)
    if head.startswith(_NPY_MAGIC):
        try:
            with open(path, "rb") as fh:
                return _read_array(fh, str(path))
        except InvalidMap:
            raise
        except _READ_ERRORS as exc:
            raise InvalidMap(f"{path}: cannot read NumPy file ({exc}); expected {what}") from None
    if head.startswith(_ZIP_MAGIC):
        return NumpyArchive(path)
    raise InvalidMap(
        f"{path}: cannot read NumPy file: expected a .npy array (starting with \\x93NUMPY) or "
        f"a .npz archive (a zip file), got {head[:8]!r}..."
    )


def _scalar(path: FsPath, arr: np.ndarray, key: str, what: str) -> Any:
    """The one value of a size-1 archive member (``resolution``, ``crs``), or InvalidMap."""
    if arr.size != 1:
        raise InvalidMap(
            f"{path}: {key}: must be a single {what}, got an array of shape {arr.shape}"
        )
    return arr.reshape(()).item()


def _load_numpy(path: FsPath, resolution: float | None, origin: Sequence[float] | None) -> GridMap:
    obj = read_numpy(path, "a 2-D cost array")
    crs: str | None = None
    layers: dict[str, Any] = {}
    if isinstance(obj, NumpyArchive):
        with obj:
            keys = set(obj.files)
            allowed = {"cost", "resolution", "origin", "crs"}
            allowed |= {k for k in keys if k.startswith("layer_")}  # layer_<name>: map layers
            if "cost" not in keys:
                raise InvalidMap(
                    f"{path}: missing array 'cost'; expected keys cost[, resolution, origin, crs]"
                )
            extra = sorted(keys - allowed)
            if extra:
                raise InvalidMap(
                    f"{path}: unknown array {extra[0]!r}; expected keys cost[, resolution, origin, crs, layer_<name>]"
                )
            cost = obj["cost"]
            file_res: Any = 1.0
            if "resolution" in keys:
                file_res = _scalar(path, obj["resolution"], "resolution", "number (metres)")
            file_org: Any = obj["origin"].tolist() if "origin" in keys else (0.0, 0.0)
            if "crs" in keys:
                crs = _crs_text(path, obj["crs"])
            layers = {k[len("layer_") :]: obj[k] for k in sorted(keys) if k.startswith("layer_")}
    else:
        cost, file_res, file_org = obj, 1.0, (0.0, 0.0)
    if cost.dtype.kind not in "biuf":
        raise InvalidMap(f"{path}: cost: expected a numeric 2-D array, got dtype {cost.dtype}")
    r, o = check_geometry(
        path, file_res if resolution is None else resolution, file_org if origin is None else origin
    )
    if layers:
        try:
            return GridMap(cost, r, o, crs=crs, layers=layers)
        except InvalidMap as exc:
            raise InvalidMap(f"{path}: {exc}") from None
    return make_grid(path, cost, r, o, crs)


def _crs_text(path: FsPath, arr: np.ndarray) -> str | None:
    """The archive's ``crs`` member: one string (``""``: none)."""
    value = _scalar(path, arr, "crs", "string (e.g. 'EPSG:32630')")
    if not isinstance(value, str):
        raise InvalidMap(
            f"{path}: crs: must be a string (e.g. 'EPSG:32630'), got {value!r} (dtype {arr.dtype})"
        )
    return value or None


def load(path: FsPath, options: LoadOptions) -> GridMap:
    """Load a ``.npy`` or ``.npz`` map; ``options`` geometry overrides the file's."""
    return _load_numpy(path, options.resolution_m, options.origin_m)


def save(grid: GridMap, path: FsPath, options: SaveOptions) -> None:
    """``.npz``: cost, resolution, origin, CRS and layers; ``.npy``: the cost array only."""
    if path.suffix.lower() == ".npz":
        extra: dict[str, Any] = {"crs": np.array(grid.crs)} if grid.crs else {}
        extra.update({f"layer_{k}": v for k, v in grid.layers.items()})
        with open(path, "wb") as fh:
            np.savez(
                fh,
                cost=grid.cost,
                resolution=np.array(grid.resolution),
                origin=np.array(grid.origin),
                **extra,
            )
    else:
        with open(path, "wb") as fh:
            np.save(fh, grid.cost)


FORMAT = MapFormat(
    name="numpy",
    suffixes=(".npy", ".npz"),
    load=load,
    save=save,
    doc="NumPy cost array (.npy) or archive with geometry and CRS (.npz)",
)
