"""Helpers shared by the format modules: reading a file, checking geometry, building the grid."""

from __future__ import annotations

import errno
import math
import os
import stat
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ...errors import InvalidMap, InvalidParameter, format_value
from ..grid import GridMap, _real_number, _real_pair

#: How a Git LFS pointer file begins (https://github.com/git-lfs/git-lfs/blob/main/docs/spec.md).
LFS_POINTER = b"version https://git-lfs.github.com/spec/v1"


def check_not_lfs_pointer(path: FsPath, head: bytes, what: str = "a map file") -> None:
    """Raise :class:`InvalidMap` if ``head`` (a file's first bytes) is a Git LFS pointer.

    A repository cloned without ``git lfs`` holds small text pointers in place of its large
    files; reading one as a map would report a bad header or magic number instead.
    """
    if head.startswith(LFS_POINTER):
        raise InvalidMap(f"{path}: is a Git LFS pointer, not {what}: fetch it with git lfs pull")


def fs_path(path: Any, what: str = "path") -> FsPath:
    """``path`` (a ``str``, ``bytes`` or ``os.PathLike``) as a :class:`pathlib.Path`.

    Raises
    ------
    InvalidParameter
        Anything else (``5``, ``None``), or an empty string.
    """
    if isinstance(path, (str, bytes, os.PathLike)):
        try:
            text = os.fsdecode(path)
        except (TypeError, UnicodeDecodeError):
            text = None
        if text:
            return FsPath(text)
    raise InvalidParameter(
        f"{what}: must be a file path (a str or os.PathLike), got {type(path).__name__} {path!r}"
    )


def shown(path: Any, limit: int = 80) -> str:
    """``path`` for a message: a very long one shortened in the middle (with its length), one
    with control characters (a NUL byte) quoted."""
    text = str(path)
    if not text.isprintable():
        text = repr(text)
    if len(text) <= limit:
        return text
    return f"{text[: limit // 2]}...{text[-(limit // 4) :]} ({len(text)} characters)"


def check_regular_file(path: FsPath, what: str = "a map file") -> os.stat_result:
    """``os.stat(path)`` if ``path`` is a regular file (links followed), else :class:`InvalidMap`.

    A FIFO, a socket or a device given as a map would block the reader forever or never end;
    a directory is not a file. Missing files, too long names and unreadable folders are named
    as such.
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InvalidMap(f"{shown(path)}: file not found") from None
    except (OSError, ValueError) as exc:  # ValueError: an embedded NUL byte
        code = getattr(exc, "errno", None)
        if code == errno.ENAMETOOLONG:
            raise InvalidMap(
                f"{shown(path)}: file name too long for the file system, expected {what}"
            ) from None
        reason = getattr(exc, "strerror", None) or str(exc)
        raise InvalidMap(f"{shown(path)}: cannot be read ({reason})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InvalidMap(f"{path}: is a directory, expected {what}")
    if not stat.S_ISREG(st.st_mode):
        kind = (
            "a FIFO (named pipe)"
            if stat.S_ISFIFO(st.st_mode)
            else "a socket"
            if stat.S_ISSOCK(st.st_mode)
            else "a device"
            if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
            else "not a regular file"
        )
        raise InvalidMap(f"{path}: is {kind}, expected {what} (a regular file)")
    return st


def check_file_head(path: FsPath, what: str = "a map file") -> bytes:
    """Check that ``path`` is a non-empty regular file and not a Git LFS pointer, reading only
    its first bytes, which it returns (for the formats whose own reader opens the file)."""
    st = check_regular_file(path, what)
    if st.st_size == 0:
        raise InvalidMap(f"{path}: file is empty, expected {what}")
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(LFS_POINTER))
    except OSError as exc:
        raise InvalidMap(f"{path}: cannot be read ({exc.strerror or exc})") from None
    check_not_lfs_pointer(path, head, what)
    return head


def read_bytes(path: FsPath, what: str = "a map file") -> bytes:
    """Read a whole file, turning missing/unreadable/empty files, anything but a regular file
    (a FIFO would block) and Git LFS pointers into :class:`InvalidMap` (``what`` names what the
    file should be: ``"an image"``)."""
    check_regular_file(path, what)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InvalidMap(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not data:
        raise InvalidMap(f"{path}: file is empty, expected {what}")
    check_not_lfs_pointer(path, data[: len(LFS_POINTER)], what)
    return data


def check_geometry(path: Any, resolution: Any, origin: Any) -> tuple[float, tuple[float, float]]:
    """Validate resolution/origin for a file, naming the file in the message.

    Only numbers pass: ``True``, ``"1.0"``, a complex number or an array of two are refused.
    """
    r = _real_number(resolution)
    if r is None:
        raise InvalidMap(
            f"{path}: resolution: must be a number > 0 (metres per cell), "
            f"got {format_value(resolution)}"
        )
    if not (math.isfinite(r) and r > 0.0):
        raise InvalidMap(
            f"{path}: resolution: must be a finite number > 0 (metres per cell), "
            f"got {format_value(resolution)}"
        )
    xy = None if isinstance(origin, (str, bytes)) else _real_pair(origin)
    if xy is None:
        raise InvalidMap(
            f"{path}: origin: must be two numbers (x0, y0) in metres, got {format_value(origin)}"
        )
    if not all(math.isfinite(v) for v in xy):
        raise InvalidMap(
            f"{path}: origin: must be two finite numbers (x0, y0) in metres, "
            f"got {format_value(origin)}"
        )
    return r, (xy[0], xy[1])


def make_grid(
    path: Any, cost: np.ndarray, resolution: float, origin: Sequence[float], crs: str | None = None
) -> GridMap:
    """Build a GridMap, prefixing GridMap's own validation message with the file name."""
    try:
        return GridMap(cost, resolution, origin, crs=crs)
    except InvalidMap as exc:
        raise InvalidMap(f"{path}: {exc}") from None
