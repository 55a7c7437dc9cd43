"""Greyscale map images: Netpbm PGM (parsed here) and PNG and friends (through Pillow).

These are the image half of the ROS map_server format (:mod:`terrapath.maps.io.ros`); they are
not map formats of their own. Row 0 of an image is its *top* (north) row.

>>> import tempfile
>>> from pathlib import Path
>>> import numpy as np
>>> with tempfile.TemporaryDirectory() as tmp:
...     write_pgm(Path(tmp) / "m.pgm", np.array([[0, 128, 255]]))
...     pixels, maxval = read_pgm(Path(tmp) / "m.pgm")
>>> pixels.tolist(), maxval
([[0, 128, 255]], 255)
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path as FsPath

import numpy as np

from ...errors import InvalidMap, TerrapathError
from ...limits import check_cells, max_cells, too_many_cells
from ._common import check_file_head, fs_path, read_bytes

__all__ = ["read_image", "read_pgm", "write_pgm"]


def read_pgm(path: str | FsPath) -> tuple[np.ndarray, int]:
    """Read a Netpbm greyscale image (``P5`` binary or ``P2`` ASCII; 8- or 16-bit).

    Returns
    -------
    pixels : ndarray, shape (height, width), uint16
        Sample values as stored; row 0 is the *top* of the image.
    maxval : int
        The header's maximum value (255 for 8-bit, up to 65535 for 16-bit).

    Raises
    ------
    InvalidMap
        Missing/empty file, a Git LFS pointer in place of the image, bad magic number or header,
        sample above ``maxval``, fewer pixels than the header promises (the message says
        "truncated"), or a header size above the cell limit (:mod:`terrapath.limits`).
    """
    p = fs_path(path)
    data = read_bytes(p, "an image")  # missing, empty, a Git LFS pointer -> InvalidMap
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise InvalidMap(f"{p}: expected a PGM image (magic 'P5' or 'P2'), got {magic!r}")
    # Header: magic, width, height, maxval, separated by whitespace; '#' starts a comment.
    pos = 2
    fields: list[int] = []
    n = len(data)
    while len(fields) < 3:
        while pos < n and (data[pos : pos + 1].isspace() or data[pos : pos + 1] == b"#"):
            if data[pos : pos + 1] == b"#":
                while pos < n and data[pos : pos + 1] not in (b"\n", b"\r"):
                    pos += 1
            else:
                pos += 1
        start = pos
        while pos < n and not data[pos : pos + 1].isspace() and data[pos : pos + 1] != b"#":
            pos += 1
        token = data[start:pos]
        name = ("width", "height", "maxval")[len(fields)]
        if not token:
            raise InvalidMap(f"{p}: PGM header truncated: expected {name}, got end of file")
        if not token.isdigit():
            raise InvalidMap(
                f"{p}: PGM header: {name} must be a positive integer, got {token[:20]!r}"
            )
        fields.append(int(token))
    width, height, maxval = fields
    if width <= 0 or height <= 0:
        raise InvalidMap(f"{p}: PGM header: width and height must be > 0, got {width} x {height}")
    if not 1 <= maxval <= 65535:
        raise InvalidMap(f"{p}: PGM header: maxval must be in [1, 65535], got {maxval}")
    check_cells(height, width, field="PGM header: height x width", source=str(p))
    count = width * height
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte separates the header from the raster
        itemsize = 1 if maxval < 256 else 2
        raster = data[pos : pos + count * itemsize]
        if len(raster) < count * itemsize:
            raise InvalidMap(
                f"{p}: PGM truncated: expected {count * itemsize} bytes of pixel data "
                f"({width} x {height}, {8 * itemsize}-bit), got {len(raster)}"
            )
        pix = np.frombuffer(raster, dtype=np.uint8 if itemsize == 1 else ">u2").astype(np.uint16)
    else:
        tokens = data[pos:].split()
        if len(tokens) < count:
            raise InvalidMap(
                f"{p}: PGM truncated: expected {count} ASCII samples ({width} x {height}), got {len(tokens)}"
            )
        try:
            vals = np.array([int(t) for t in tokens[:count]], dtype=np.int64)
        except ValueError:
            raise InvalidMap(f"{p}: PGM (P2): samples must be integers") from None
        if vals.min() < 0:
            raise InvalidMap(f"{p}: PGM (P2): samples must be >= 0, got {int(vals.min())}")
        pix = np.minimum(vals, 65536).astype(np.uint32)
    if int(pix.max()) > maxval:
        raise InvalidMap(f"{p}: PGM: a sample exceeds maxval {maxval}: got {int(pix.max())}")
    return pix.astype(np.uint16).reshape(height, width), maxval


def write_pgm(path: str | FsPath, pixels: np.ndarray, maxval: int = 255) -> None:
    """Write a binary (``P5``) PGM; ``pixels`` shape (height, width), row 0 at the top."""
    pix = np.asarray(pixels)
    h, w = pix.shape
    header = f"P5\n# written by terrapath\n{w} {h}\n{maxval}\n".encode("ascii")
    body = pix.astype(np.uint8 if maxval < 256 else ">u2").tobytes()
    FsPath(path).write_bytes(header + body)


def _bomb_error(path: FsPath, exc: Exception) -> TerrapathError:
    """Pillow's ``DecompressionBombError`` (raised by ``Image.open`` from the header, above
    ``2 * PIL.Image.MAX_IMAGE_PIXELS``) as the cell limit's message, or, for an image within
    terrapath's limit, as Pillow's own limit and how to raise it."""
    found = re.search(r"\((\d+) pixels\)", str(exc))
    pixels = int(found.group(1)) if found else None
    where = "image size"
    if pixels is None or pixels > max_cells():
        if pixels is not None:
            return too_many_cells(pixels, field=where, source=str(path))
        return InvalidMap(f"{where}: {exc}", source=str(path))
    return InvalidMap(
        f"{where}: {pixels} pixels is within terrapath's cell limit but above Pillow's "
        "decompression-bomb limit (2 x PIL.Image.MAX_IMAGE_PIXELS); set "
        "PIL.Image.MAX_IMAGE_PIXELS = None (or a larger number) before loading to read it",
        source=str(path),
    )


def read_image(path: FsPath) -> tuple[np.ndarray, np.ndarray | None]:
    """Grey shade in [0, 1] (mean of the colour channels) and alpha in [0, 1] (or None).

    Row 0 is the top of the image. PGM/PNM files are parsed here; other formats (PNG...) via
    Pillow, imported lazily. The image's size is checked against the cell limit
    (:mod:`terrapath.limits`) before its pixels are decoded, and Pillow's own
    decompression-bomb refusal becomes the same :class:`InvalidMap`.
    """
    if path.suffix.lower() in (".pgm", ".pnm"):
        pix, maxval = read_pgm(path)
        return pix.astype(np.float64) / maxval, None
    check_file_head(path, "an image")  # missing, empty, a FIFO, a Git LFS pointer
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            # terrapath's own cell limit applies below; Pillow's warning between its limit and
            # twice that would be a second line on stderr
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            opened = Image.open(path)
        with opened as img:
            width, height = img.size  # from the header: nothing decoded yet
            check_cells(height, width, field="image size (height x width)", source=str(path))
            img.load()
            mode = img.mode
            if mode in ("1", "P", "PA", "CMYK", "YCbCr", "LAB", "HSV", "La", "RGBa", "RGBX"):
                img = img.convert(  # type: ignore[assignment]  # an Image, no longer an ImageFile
                    "RGBA" if mode in ("P", "PA", "La", "RGBa") else "L" if mode == "1" else "RGB"
                )
                mode = img.mode
            arr = np.asarray(img)
    except InvalidMap:
        raise
    except Image.DecompressionBombError as exc:
        raise _bomb_error(path, exc) from None
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise InvalidMap(
            f"{path}: cannot read image ({exc}); expected a PGM or PNG map image"
        ) from None
    if mode.startswith("I"):  # 16-bit greyscale ('I;16', or 'I' from a 16-bit PNG)
        if arr.min() < 0 or arr.max() > 65535:
            raise InvalidMap(f"{path}: 32-bit integer image: expected 16-bit samples in [0, 65535]")
        return arr.astype(np.float64) / 65535.0, None
    if mode == "F":
        raise InvalidMap(f"{path}: floating-point image: expected 8- or 16-bit greyscale or colour")
    a = arr.astype(np.float64) / 255.0
    if a.ndim == 2:
        return a, None
    if mode in ("LA", "RGBA"):
        return a[..., :-1].mean(axis=-1), a[..., -1]
    return a.mean(axis=-1), None
