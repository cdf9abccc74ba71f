"""The disk cache of compiled code: checked before it is used, never able to stop or change a run.

One folder, ``ADCS_TOOLBOX_ENGINE_CACHE`` (default ``<user cache>/adcs_toolbox/engine``), holds

* the compiled engine's generated loops, ``adcs_engine_<hash>.py`` (written by
  :mod:`adcs_toolbox.sim.compiled`, checked here by :func:`write_source`), and numba's
  machine code of each in ``__pycache__/``;
* numba's machine code of the package's own kernels (and of a user's, made with
  :func:`~adcs_toolbox.core._kernels.kernel`), under ``kernels/<folder>_<sha1 of its path>/``,
  so that a read-only install caches too and every checkout keeps its own entries;
* the code derived from declared blocks, ``blocks/adcs_block_<hash>.py`` (written by
  :mod:`adcs_toolbox.sim.derive`, checked by :func:`write_source`), and numba's machine code of
  it in ``blocks/__pycache__/``.

Every numba entry (an index ``*.nbi`` and its data files ``*.nbc``) is written with a
SHA-256 digest of its content and checked before it is unpickled: a damaged, truncated or
emptied file is removed and the function compiled anew, with one :class:`CacheWarning`
naming the variable and the file; an unreadable or unwritable folder is used as far as it
can be (loads without saves), with one warning. This is numba's own extension point: a
:class:`numba.core.caching.FunctionCache` subclass with its own locator and index/data files,
set on each dispatcher by :func:`enable`. Files are written atomically (a temporary file
renamed), with the permissions the umask gives, as numba's are.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import marshal
import os
import pickle
import stat
import uuid
import warnings
from collections.abc import Iterator
from pathlib import Path

from numba.core.caching import (
    CompileResultCacheImpl,
    FunctionCache,
    IndexDataCacheFile,
    _CacheLocator,
    _SourceFileBackedLocatorMixin,
)

from adcs_toolbox.core.io import write_text_atomic
from adcs_toolbox.errors import CacheWarning

__all__ = ["ENV", "cache_root", "enable", "has_entry", "write_source", "entries", "clear", "package_digest", "identity"]

ENV = "ADCS_TOOLBOX_ENGINE_CACHE"
_MAGIC = b"adcs_toolbox numba cache, sha256 of the rest follows\n"
_DIGEST = 32  # bytes of a SHA-256 digest
_INDEX_READ: dict = {}  # index file -> (its stat and source stamp, has_entry's answer), see has_entry
_UNUSABLE: set[str] = set()  # cache folders already warned about in this process (one warning each)


def cache_root() -> Path:
    """The cache folder: ``ADCS_TOOLBOX_ENGINE_CACHE`` if set, else ``<user cache>/adcs_toolbox/engine``.

    Returns
    -------
    pathlib.Path
        ``$XDG_CACHE_HOME/adcs_toolbox/engine`` (``~/.cache/...`` without ``XDG_CACHE_HOME``)
        when the variable is unset or empty.
    """
    environ = os.environ
    return _root(environ.get(ENV) or "", environ.get("XDG_CACHE_HOME") or "", environ.get("HOME") or "")


@functools.lru_cache(maxsize=8)
def _root(env: str, xdg: str, home: str) -> Path:
    """:func:`cache_root` of these variables' values (every simulate call asks: the paths built once)."""
    if env:
        return Path(env).expanduser()  # "~/..." is the home folder, never a folder named "~"
    base = xdg or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "adcs_toolbox" / "engine"


@functools.cache
def package_digest() -> bytes:
    """SHA-256 of every source file of the package (the kernels a generated function calls live in many of them).

    Returns
    -------
    bytes
        The digest of the files' relative paths and contents, computed once per process.
    """
    digest = hashlib.sha256()
    root = Path(__file__).resolve().parents[1]
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.digest()


def identity(function) -> str:
    """A kernel's module, name and a hash of its code (constants included), for a generated source's text.

    Parameters
    ----------
    function : callable
        A numba dispatcher or a plain function.

    Returns
    -------
    str
        ``"<module>.<qualname> <16 hex digits>"`` (``no-code`` for a builtin).
    """
    function = getattr(function, "py_func", function)
    code = getattr(function, "__code__", None)
    digest = "no-code"
    if code is not None:  # the code wherever its file is (a generated module's is in the cache folder)
        digest = hashlib.sha256(marshal.dumps(code.replace(co_filename=""))).hexdigest()[:16]
    return f"{getattr(function, '__module__', '?')}.{getattr(function, '__qualname__', '?')} {digest}"


def _warn(message: str, root: Path) -> None:
    warnings.warn(f"{message} (cache folder: {ENV}={root})", CacheWarning, stacklevel=3)


def _unusable(path: str | os.PathLike, exc: BaseException, consequence: str, root: Path) -> None:
    """One warning per cache folder and process: ``path`` in the cache ``root`` cannot be written (or read)."""
    if str(root) in _UNUSABLE:
        return
    _UNUSABLE.add(str(root))
    _warn(f"Cannot use the compiled-code cache at {path} ({type(exc).__name__}: {exc}): {consequence}", root)


def _damaged(path: str, why: str, removed: bool, root: Path) -> None:
    done = "removed it" if removed else "could not remove it"
    _warn(f"Ignored the damaged cache file {path} ({why}) and {done}; compiling anew, the run is unaffected", root)


def _read_regular(path: str | os.PathLike) -> bytes:
    """A cache file's bytes; a FIFO, device or other non-regular file is refused without blocking on it.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    _Damaged
        If ``path`` is not a regular file (a FIFO would block the read forever, a device never end).
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as handle:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise _Damaged(str(path), "not a regular file")
        return handle.read()


def write_source(path: Path, text: str, root: Path | None = None) -> bool:
    """Make ``path`` hold the generated loop ``text``, checking what a previous run left there.

    Parameters
    ----------
    path : pathlib.Path
        ``<cache>/adcs_engine_<hash>.py`` (or a block's ``<cache>/blocks/adcs_block_<hash>.py``).
    text : str
        The source just generated for the diagram's structure (the file name's hash covers
        the package's sources and numba's version, not the file's content).
    root : pathlib.Path, optional
        The cache folder the warnings name (default ``path``'s folder).

    Returns
    -------
    bool
        True when ``path`` now holds ``text`` (import it, and let numba cache beside it);
        False when the folder cannot be used: the caller compiles in memory. A file that
        differs from ``text`` (edited, truncated, garbage), cannot be read or cannot be
        written gives one :class:`CacheWarning` naming it.
    """
    try:
        source = _read_regular(path).decode("utf-8")
        found: str | None = source
        held = f" (it held {len(source)} characters, not the loop's {len(text)})"
    except FileNotFoundError:
        found, held = None, ""
    except (OSError, UnicodeDecodeError, _Damaged) as exc:
        found, held = f"<unreadable: {exc}>", ""
    if found == text:
        return True
    root = path.parent if root is None else root
    try:
        write_text_atomic(path, text)
    except OSError as exc:
        what = "" if found is None else held
        _unusable(path, exc, f"compiling the loop in memory{what}; the run is unaffected", root)
        return False
    if found is not None:
        _warn(
            f"The cached loop {path} did not hold the source generated for its structure "
            f"({found[:40]!r}... , {len(found)} characters): rewrote it; the run is unaffected",
            root,
        )
    return True


class _Damaged(Exception):
    """A cache file whose content does not match its digest (or header)."""

    def __init__(self, path: str, why: str) -> None:
        super().__init__(f"{path}: {why}")
        self.path, self.why = path, why


def _checked(path: str, raw: bytes) -> bytes:
    """The payload of a file written by :class:`_CheckedFiles`, or :class:`_Damaged`."""
    head = len(_MAGIC)
    if len(raw) < head + _DIGEST or raw[:head] != _MAGIC:
        raise _Damaged(path, f"{len(raw)} bytes without the cache's header")
    payload = raw[head + _DIGEST :]
    if hashlib.sha256(payload).digest() != raw[head : head + _DIGEST]:
        raise _Damaged(path, "content does not match its SHA-256 digest")
    return payload


class _CheckedFiles(IndexDataCacheFile):
    """numba's index and data files, each with a header and the SHA-256 digest of its content."""

    def _load_index(self) -> dict:
        try:
            raw = _read_regular(self._index_path)
        except FileNotFoundError:
            return {}
        version, stamp, overloads = pickle.loads(_checked(self._index_path, raw))
        if version != self._version or stamp != self._source_stamp:
            return {}  # another numba, or an older source: stale, numba overwrites it
        return overloads

    def _save_index(self, overloads: dict) -> None:
        self._write(self._index_path, self._dump((self._version, self._source_stamp, overloads)))

    def _load_data(self, name: str) -> object:
        path = self._data_path(name)
        raw = _read_regular(path)  # a missing file (a save under way elsewhere) is numba's OSError: recompile
        return pickle.loads(_checked(path, raw))

    def _save_data(self, name: str, data: object) -> None:
        self._write(self._data_path(name), self._dump(data))

    def _write(self, path: str, payload: bytes) -> None:
        tmp = f"{path}.tmp.{uuid.uuid4().hex[:16]}"
        try:
            with open(tmp, "wb") as handle:  # mode 0o666 less the umask
                handle.write(_MAGIC + hashlib.sha256(payload).digest() + payload)
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise

    def data_path_of(self, key: object) -> str | None:
        """The data file the index gives for ``key`` (None when the index cannot say)."""
        try:
            name = self._load_index().get(key)
        except Exception:  # noqa: BLE001 - the index itself is the damaged file
            return None
        return None if name is None else self._data_path(name)


class _Locator(_SourceFileBackedLocatorMixin, _CacheLocator):
    """Where a function's numba files go: beside a generated loop, or under ``<cache>/kernels/``."""

    def __init__(self, py_func, py_file) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self.root = root = cache_root()
        folder = Path(py_file).parent
        if folder.resolve() in (root.resolve(), (root / "blocks").resolve()):  # a generated loop or block module
            self._cache_path = str(folder / "__pycache__")
        else:
            self._cache_path = str(root / "kernels" / self.get_suitable_cache_subpath(py_file))

    def get_cache_path(self) -> str:
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        """A locator for a function defined in a file (None for one made by ``exec``); writable or not."""
        return cls(py_func, py_file) if os.path.isfile(py_file) else None


class _Impl(CompileResultCacheImpl):
    _locator_classes = [_Locator]


class _CheckedCache(FunctionCache):
    """numba's per-function cache whose loads check the files and whose failures never reach the run."""

    _impl_class = _Impl

    def __init__(self, py_func) -> None:
        super().__init__(py_func)
        self._cache_file = _CheckedFiles(
            cache_path=self._cache_path,
            filename_base=self._impl.filename_base,
            source_stamp=self._impl.locator.get_source_stamp(),
        )

    @property
    def _root(self) -> Path:
        """The cache folder the entry is in (numba's own locators, chosen by NUMBA_CACHE_LOCATOR_CLASSES, have none)."""
        return getattr(self._impl.locator, "root", None) or cache_root()

    def load_overload(self, sig, target_context):
        target_context.refresh()
        index = self._cache_file._index_path
        try:
            return self._load_overload(sig, target_context)
        except _Damaged as exc:
            self._discard(exc.path, exc.why)
        except OSError as exc:  # the folder or index cannot be read: compile, as without a cache
            _unusable(index, exc, "compiling without it; the run is unaffected", self._root)
        except Exception as exc:  # noqa: BLE001 - checked files that numba cannot rebuild: any error
            data = self._cache_file.data_path_of(self._index_key(sig, target_context.codegen()))
            self._discard(data or index, f"{type(exc).__name__}: {exc}")
        return None

    def save_overload(self, sig, data) -> None:
        try:
            self._save_overload(sig, data)
        except _Damaged as exc:  # an index damaged after this process loaded it
            self._discard(exc.path, exc.why)
        except Exception as exc:  # noqa: BLE001 - a cache that cannot be written never stops a run
            consequence = "compiled code is not kept for the next run; this run is unaffected"
            _unusable(self._cache_path, exc, consequence, self._root)

    def _discard(self, path: str, why: str) -> None:
        try:
            os.unlink(path)
            removed = True
        except FileNotFoundError:
            removed = True
        except OSError:
            removed = False
            _UNUSABLE.add(str(self._root))  # its save fails too: this warning says it
        _damaged(path, why, removed, self._root)


def enable(dispatcher):
    """Cache a numba dispatcher's machine code in the checked cache (what ``njit(cache=True)`` does, checked).

    Parameters
    ----------
    dispatcher : numba dispatcher or function
        From ``numba.njit`` without ``cache`` (with ``NUMBA_DISABLE_JIT=1``, the plain function:
        returned as it is).

    Returns
    -------
    The same dispatcher. A function without a source file is not cached (as numba would refuse).
    """
    py_func = getattr(dispatcher, "py_func", None)
    if py_func is None:
        return dispatcher
    try:
        cache = _CheckedCache(py_func)
    except RuntimeError:  # no locator: a function made by exec() has no file to cache beside
        return dispatcher
    except OSError as exc:  # its source cannot be hashed
        _unusable(cache_root(), exc, "compiling without it; the run is unaffected", cache_root())
        return dispatcher
    dispatcher._cache = cache  # the attribute numba's Dispatcher.enable_caching sets
    return dispatcher


def has_entry(dispatcher) -> bool:
    """True when the checked cache holds machine code of the dispatcher for its current source.

    Parameters
    ----------
    dispatcher : numba dispatcher
        One given to :func:`enable`.

    Returns
    -------
    bool
        True when its index file passes its digest check and lists at least one compiled
        signature for this source and numba; False otherwise (no cache, none yet, stale, damaged;
        a data file is checked only when it is loaded). Nothing is written or removed.
    """
    found = getattr(dispatcher, "_cache", None)
    if not isinstance(found, _CheckedCache):
        return False
    index = found._cache_file
    try:
        status = os.stat(index._index_path)
    except OSError:  # no index (yet), or none readable
        return False
    # engine="auto" asks at every call: the index is read again only when it changed (or its source did)
    signature = (status.st_mtime_ns, status.st_size, status.st_ino, index._source_stamp)
    known = _INDEX_READ.get(index._index_path)
    if known is not None and known[0] == signature:
        return known[1]
    try:
        answer = bool(index._load_index())
    except Exception:  # noqa: BLE001 - a damaged or unreadable index: nothing usable there
        answer = False
    _INDEX_READ[index._index_path] = (signature, answer)
    return answer


def _files(root: Path) -> Iterator[Path]:
    if root.is_dir():
        yield from (path for path in sorted(root.rglob("*")) if path.is_file())


def entries() -> dict:
    """What the cache holds, by kind.

    Returns
    -------
    dict
        ``{"folder": str, "exists": bool, "kinds": {kind: {"files": int, "bytes": int}}}`` with
        kinds ``"loops"`` (generated sources), ``"loop code"`` (numba files of the loops),
        ``"blocks"`` (the code generated for declared blocks, :mod:`adcs_toolbox.sim.derive`, and
        numba's files of it), ``"kernel code"`` (numba files of the kernels), ``"partial"`` (temporary files a
        killed process left) and ``"other"``.
    """
    root = cache_root()
    kinds = {
        kind: {"files": 0, "bytes": 0} for kind in ("loops", "loop code", "blocks", "kernel code", "partial", "other")
    }
    for path in _files(root):
        rel = path.relative_to(root).parts
        if ".tmp" in path.name:
            kind = "partial"
        elif len(rel) == 1 and path.name.startswith("adcs_engine_") and path.suffix == ".py":
            kind = "loops"
        elif rel[0] == "blocks":
            kind = "blocks"
        elif path.suffix in (".nbi", ".nbc"):
            kind = "loop code" if rel[0] == "__pycache__" else "kernel code" if rel[0] == "kernels" else "other"
        else:
            kind = "other"
        kinds[kind]["files"] += 1
        with contextlib.suppress(OSError):
            kinds[kind]["bytes"] += path.stat().st_size
    return {"folder": str(root), "exists": root.exists(), "kinds": kinds}


def _ours(name: str) -> bool:
    """A top-level file the toolbox writes: a loop, or a loop's temporary file (never a user's dot file)."""
    return (name.startswith("adcs_engine_") and name.endswith(".py")) or (
        name.startswith(".adcs_engine_") and name.endswith(".tmp")
    )


def clear() -> tuple:
    """Remove what the toolbox wrote in the cache: the generated loops, ``__pycache__/``, ``kernels/``, ``blocks/``.

    Returns
    -------
    tuple
        ``(files, bytes, kept)``: files and bytes removed, and the paths that could not be
        removed (a read-only folder, another user's files). Other files and the folder stay.
    """
    root = cache_root()
    files = size = 0
    kept = []
    for path in _files(root):
        rel = path.relative_to(root).parts
        if rel[0] in ("__pycache__", "kernels", "blocks") or (len(rel) == 1 and _ours(path.name)):
            try:
                length = path.stat().st_size
                path.unlink()
            except OSError:
                kept.append(str(path))
                continue
            files, size = files + 1, size + length
    for sub in ("__pycache__", "kernels", "blocks"):  # the emptied folders, deepest first
        if (root / sub).is_dir():
            for folder in sorted((p for p in (root / sub).rglob("*") if p.is_dir()), reverse=True) + [root / sub]:
                with contextlib.suppress(OSError):
                    folder.rmdir()
    return files, size, kept
