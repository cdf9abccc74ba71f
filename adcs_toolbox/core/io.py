"""Atomic file writing: a crash leaves the old file or the new one, never a partial one."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["write_atomic", "write_text_atomic"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Create ``path`` by calling ``writer(temporary_path)`` and renaming the result.

    Parameters
    ----------
    path : path-like
        Destination; its folder is created if needed.
    writer : callable
        Writes the complete file to the temporary path it is given (same folder, so the
        rename is atomic on POSIX file systems).

    Returns
    -------
    pathlib.Path
        The destination path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        writer(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`write_atomic`).

    Parameters
    ----------
    path : path-like
        Destination; its folder is created if needed.
    text : str
        The complete file content, written as UTF-8.

    Returns
    -------
    pathlib.Path
        The destination path.
    """

    def writer(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    return write_atomic(path, writer)
