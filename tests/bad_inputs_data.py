"""Builders of the bad input files of ``tests/test_bad_inputs.py`` (issue 13).

Every file is tiny although many *declare* a huge size: a ``.npy`` header of 10^10 cells, a
50000 x 50000 GeoTIFF whose blocks are never written, a PNG whose header says 400 megapixels.
A loader that believed them would allocate tens of gigabytes; terrapath must refuse them from
the header. Each builder writes into the folder it is given and returns the path.
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import numpy as np

HUGE = 100_000  # 100000 x 100000 = 10^10 cells: 74.5 GiB of float64


def huge_npy(folder: Path, name: str = "huge.npy") -> Path:
    """A ``.npy`` holding only a header that declares a 10^10-cell float64 array."""
    path = folder / name
    with open(path, "wb") as fh:
        np.lib.format.write_array_header_1_0(
            fh, {"descr": "<f8", "fortran_order": False, "shape": (HUGE, HUGE)}
        )
    return path


def huge_npz(folder: Path) -> Path:
    """A ``.npz`` whose ``cost`` member is :func:`huge_npy`'s header."""
    import zipfile

    path = folder / "huge.npz"
    header = huge_npy(folder, "cost-header.npy").read_bytes()
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("cost.npy", header)
    return path


def garbled_npz(folder: Path) -> Path:
    """Starts like a zip (``PK\\x03\\x04``), then garbage: ``BadZipFile`` in NumPy."""
    path = folder / "garbled.npz"
    path.write_bytes(b"PK\x03\x04" + bytes(range(256)) * 4)
    return path


def npz_with(folder: Path, name: str, **arrays: object) -> Path:
    """An ``.npz`` with a 3 x 3 unit ``cost`` plus ``arrays`` (which may replace it)."""
    path = folder / name
    np.savez(path, **{"cost": np.ones((3, 3)), **arrays})  # type: ignore[arg-type]
    return path


def object_npz(folder: Path) -> Path:
    """An ``.npz`` whose ``cost`` is an object array (loading it would unpickle)."""
    return npz_with(folder, "objects.npz", cost=np.array([[1.0, None], [1.0, 1.0]], dtype=object))


def object_npy(folder: Path) -> Path:
    path = folder / "objects.npy"
    np.save(path, np.array([[1.0, None]], dtype=object), allow_pickle=True)
    return path


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_bomb(folder: Path, side: int = 20_000) -> Path:
    """A PNG whose header declares ``side`` x ``side`` 8-bit grey pixels (400 Mpx), a few bytes
    of data: Pillow raises its ``DecompressionBombError`` from the header."""
    path = folder / "bomb.png"
    ihdr = struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + _png_chunk(b"IHDR", ihdr)
        + _png_chunk(b"IDAT", zlib.compress(b"\x00" * 64))
        + _png_chunk(b"IEND", b"")
    )
    return path


def ros_yaml(folder: Path, image: str, name: str = "map.yaml") -> Path:
    """A ROS map_server YAML naming ``image``."""
    path = folder / name
    path.write_text(f"image: {image}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n")
    return path


def huge_pgm(folder: Path) -> Path:
    """A PGM header declaring 10^10 pixels, followed by a few bytes."""
    path = folder / "huge.pgm"
    path.write_bytes(f"P5\n{HUGE} {HUGE}\n255\n".encode() + b"\x00" * 16)
    return path


def huge_movingai(folder: Path) -> Path:
    """A Moving AI header declaring 10^10 cells and one row."""
    path = folder / "huge.map"
    path.write_text(f"type octile\nheight {HUGE}\nwidth {HUGE}\nmap\n....\n")
    return path


def huge_geotiff(folder: Path, side: int = 50_000) -> Path:
    """A ``side`` x ``side`` float32 GeoTIFF of a few kilobytes: tiled, deflate-compressed and
    sparse (no block is ever written). Needs rasterio."""
    import rasterio
    from rasterio.transform import from_origin

    path = folder / "huge.tif"
    profile = {
        "driver": "GTiff",
        "width": side,
        "height": side,
        "count": 1,
        "dtype": "float32",
        "crs": "EPSG:32631",
        "transform": from_origin(500000.0, 4000000.0, 1.0, 1.0),
        "tiled": True,
        "blockxsize": 4096,
        "blockysize": 4096,
        "compress": "deflate",
        "sparse_ok": True,
    }
    with rasterio.open(path, "w", **profile):
        pass
    return path


def fifo(folder: Path, name: str) -> Path:
    """A named pipe: opening it for reading blocks until someone writes."""
    path = folder / name
    os.mkfifo(path)
    return path


def scenario(folder: Path, map_section: str, name: str = "big.yaml") -> Path:
    """A scenario YAML with the given ``map:`` section (flow mapping text) and fixed endpoints."""
    path = folder / name
    path.write_text(f"map: {map_section}\nstart: {{x: 1, y: 1}}\ngoal: {{x: 5, y: 5}}\n")
    return path


def small_npy(folder: Path, name: str = "small.npy") -> Path:
    """A valid 10 x 10 unit-cost map."""
    path = folder / name
    np.save(path, np.ones((10, 10)))
    return path
