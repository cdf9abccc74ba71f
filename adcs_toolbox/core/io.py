"""Atomic file writing: a crash leaves the old file or the new one, never a partial one.

The temporary file is removed when the writer fails, on Ctrl-C (SIGINT) and on SIGTERM
(a ``kill``, a batch scheduler's time limit): while a write is under way in the main
thread, SIGTERM with its default action raises :class:`SystemExit` (status 143), the
temporary file is removed, and the process ends as it would have.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

from adcs_toolbox.core.validation import read_only
from adcs_toolbox.errors import OutputPathError

__all__ = ["write_atomic", "write_text_atomic"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _terminate(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def _sigterm_as_exit() -> Iterator[None]:
    """SIGTERM raises SystemExit in the main thread (when it has its default action), so cleanup runs."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGTERM) != signal.SIG_DFL:
        yield
        return
    signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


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

    Raises
    ------
    OutputPathError
        If ``path`` is an existing folder, an existing file protected read-only (no write
        permission bit: replacing it would defeat the protection), or lies under a file.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(f"Cannot write {str(path)!r}: it is an existing folder, expected a file.")
    if path.is_file() and read_only(path):
        raise OutputPathError(
            f"Cannot write {str(path)!r}: the file is protected read-only (no write permission bit), so it is "
            "not replaced; make it writable or write elsewhere."
        )
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputPathError(f"Cannot write {str(path)!r}: {str(path.parent)!r} is a file, not a folder.") from None
    with _sigterm_as_exit():
        # the temporary name is chosen before the file exists, so a signal at any point (even
        # just after the file is created) finds the name it must remove in the guarded region
        tmp, ours = str(path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp"), True
        try:
            try:
                os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
            except FileExistsError:  # another file of that name (2**-64): never remove it
                ours = False
                raise
            writer(tmp)
            os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, path)
        except BaseException:
            if ours and os.path.exists(tmp):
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
