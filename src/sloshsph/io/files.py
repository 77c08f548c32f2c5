"""File-system primitives of the run folder: atomic writes, fsync, JSON-able values.

Every file a run replaces while readers may look (summary.json, config.toml, the VTK
collection, checkpoints, the NetCDF files when they are created or cut back) goes through
:func:`atomic_write`: the content is written to a hidden temporary file beside the target
(same folder, hence same file system), fsynced, and renamed over the target with
os.replace, then the folder is fsynced so the rename survives a crash. A reader therefore
sees the old file or the new one, never half of one, and a run killed mid-write leaves the
previous file plus a ``.NAME.XXXX.tmp`` that the next ``--overwrite`` removes.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "atomic_savez",
    "atomic_write",
    "atomic_write_text",
    "copy_file",
    "fsync_dir",
    "fsync_path",
    "jsonable",
    "temp_beside",
    "unlink_if_file",
]

#: mode of the files a run writes: mkstemp makes 0600, a run's outputs should be shareable
FILE_MODE = 0o644


def fsync_path(path: Path) -> None:
    """Flush a closed file's data to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(folder: Path) -> None:
    """Make renames in ``folder`` durable (a no-op where directories cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def temp_beside(path: Path) -> Path:
    """A new empty hidden file ``.NAME.XXXX.tmp`` in the folder of ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    return Path(tmp)


def unlink_if_file(path: Path) -> None:
    """Remove ``path`` if it is a file or a link (never a folder, never following a link)."""
    if path.is_symlink() or path.is_file():
        path.unlink()


def copy_file(src: Path, dst: Path) -> None:
    """Copy the content of ``src`` to ``dst`` and fsync it."""
    shutil.copyfile(src, dst)
    fsync_path(dst)


def atomic_write(path: str | os.PathLike, fill: Callable[[Path], None],
                 rotate_to: str | os.PathLike | None = None) -> None:
    """Replace ``path`` by what ``fill(tmp)`` writes into a temporary file beside it.

    ``fill`` gets the temporary file's path (it exists, empty) and must close what it
    opens. With ``rotate_to`` an existing ``path`` is first renamed to it, so the previous
    version is kept (checkpoint.npz -> checkpoint.prev.npz). On any failure the temporary
    file is removed and ``path`` keeps its previous content.
    """
    path = Path(path)
    tmp = temp_beside(path)
    try:
        fill(tmp)
        fsync_path(tmp)
        os.chmod(tmp, FILE_MODE)
        if rotate_to is not None and path.exists():
            os.replace(path, rotate_to)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Replace ``path`` by ``text`` (UTF-8) atomically: readers never see half a file."""
    atomic_write(path, lambda tmp: tmp.write_bytes(text.encode("utf-8")))


def atomic_savez(path: str | os.PathLike, arrays: Mapping[str, np.ndarray],
                 rotate_to: str | os.PathLike | None = None) -> None:
    """``numpy.savez`` of ``arrays`` to ``path`` atomically (``rotate_to``: see atomic_write)."""
    def fill(tmp: Path) -> None:
        with open(tmp, "wb") as fh:  # a file object: savez would append .npz to a name
            np.savez(fh, **arrays)

    atomic_write(path, fill, rotate_to)


def jsonable(value: Any) -> Any:
    """Plain JSON types from numpy/Path/datetime values, for summary.json and attributes.

    Non-finite floats become null: JSON has no NaN, and strict readers reject it.
    """
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, datetime):
        return value.isoformat()
    return str(value)
