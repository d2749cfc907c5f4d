"""A resumable store of solved pairs: ``cache=PATH`` of the collection functions.

Each entry is the distance of one *ordered* pair (source, target), keyed by a hash of both
curves' data and labels (``inputs.curve_key``) and a hash of the solver settings and the
package version (:func:`options_key`). So an interrupted run continues where it stopped,
adding curves to a collection solves only the new pairs, and entries solved with other
settings stay in the file but are never read for these.

The file is an ``.npz`` archive (no pickles) that names itself (a ``magic`` member) and
carries a digest of its entries. A cache is *read or created*, never a file of someone
else's: :func:`check_cache_file` refuses, before any work, a path that is an input or
another output, a folder, a FIFO or device, a symbolic link, a file that is not a
morph-app cache, and a file or folder that cannot be written. A morph-app cache that
cannot be read, fails its zip checksums or its digest, or holds inconsistent arrays is
reported with a :class:`CacheWarning` and rebuilt: it is never trusted.

Writes are atomic (a temporary file beside it, created with ``O_EXCL`` so no planted link
is followed, fsync, rename) every ``SAVE_SECONDS`` while a job runs and at its end. Two
runs may share one cache: each save takes an exclusive lock (``flock`` on the cache's
folder) and merges what is on disk with its own entries, so no run drops the
other's pairs. A save that fails (a full disk) during a job is a :class:`CacheWarning` and
the job goes on; a failed final save is a :class:`CacheSaveWarning`, which the CLI turns
into exit 2 after writing its result.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import struct
import tempfile
import time
import warnings
import zipfile
import zlib
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from ..core.options import SolveOptions

__all__ = ["PairCache", "CacheWarning", "CacheSaveWarning", "options_key", "check_cache_file",
           "is_pair_cache", "CACHE_FORMAT", "CACHE_MAGIC", "SAVE_SECONDS", "MAX_CACHE_BYTES"]

#: version of the file layout (part of every options key)
CACHE_FORMAT = 2
#: the archive member that says "this is a morph-app pair cache"
CACHE_MAGIC = "morph-app pair cache"
#: while a job runs, new entries reach the file at most this long after they are solved
SAVE_SECONDS = 10.0
#: the largest cache file read (about 10 M entries)
MAX_CACHE_BYTES = 2**30
_KEY = "S32"
_MEMBERS = {"format.npy", "options.npy", "source.npy", "target.npy", "distance.npy"}
_HEX = frozenset(b"0123456789abcdef")
# what a damaged archive raises from zipfile, zlib or numpy's header parser
_READ_ERRORS = (OSError, ValueError, KeyError, EOFError, TypeError, AttributeError,
                IndexError, OverflowError, MemoryError, NotImplementedError, RuntimeError,
                UnicodeError, zipfile.BadZipFile, zlib.error, struct.error)


class CacheWarning(UserWarning):
    """A cache file was unreadable or inconsistent and is being rebuilt, or a save failed."""


class CacheSaveWarning(CacheWarning):
    """The final save of a cache failed: this run's new pairs are not in it."""


def options_key(options: SolveOptions, extra: str = "") -> str:
    """Hash of the settings that change a distance, the package version and ``extra``."""
    from .. import __version__

    text = json.dumps({"options": options.as_dict(), "version": __version__,
                       "format": CACHE_FORMAT, "extra": extra}, sort_keys=True)
    return hashlib.blake2b(text.encode("utf-8"), digest_size=16).hexdigest()


def _open_regular(path: Path) -> int:
    """A read descriptor of ``path``; refuses links, FIFOs and devices without blocking."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    fd = os.open(path, flags)
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise InputError(f"cache {path}: is not a regular file")
    return fd


def is_pair_cache(path) -> bool:
    """Whether ``path`` is a morph-app pair cache (of any format, damaged or not).

    An archive whose members are those of a cache counts, whatever their content (a damaged
    cache is rebuilt); anything else — text, another zip, an ``.npy`` — does not. An empty
    file counts (it holds nothing to lose).
    """
    path = Path(path)
    try:
        fd = _open_regular(path)
    except (OSError, InputError):
        return False
    with os.fdopen(fd, "rb") as fh:
        if os.fstat(fh.fileno()).st_size == 0:
            return True
        try:
            with zipfile.ZipFile(fh) as zf:
                names = set(zf.namelist())
        except _READ_ERRORS:
            # a damaged archive of ours still starts with the zip header and our first member
            fh.seek(0)
            head = fh.read(64)
            return head.startswith(b"PK\x03\x04") and (b"magic.npy" in head
                                                        or b"format.npy" in head)
    return _MEMBERS <= names


def check_cache_file(path, *, inputs: Iterable = (), outputs: Iterable = ()) -> Path:
    """Validate a cache path before any work: read-or-create, and never anything else.

    Parameters
    ----------
    path : str or Path
    inputs : iterable of paths
        The command's input files; the cache may be none of them.
    outputs : iterable of paths
        The command's other outputs; the cache may be none of them.

    Raises
    ------
    InputError
        The cache is an input or another output, a folder, a symbolic link, a FIFO, device
        or socket, an existing file that is not a morph-app cache, too long a name, or it
        (or its folder) cannot be written.
    """
    path = Path(path)
    for inp in inputs:
        if inp is not None and _same_file(path, Path(inp)):
            raise InputError(f"cache {path}: would replace the input {inp}; choose another "
                             "cache file")
    for out in outputs:
        if out not in (None, "", "-") and _same_file(path, Path(out)):
            raise InputError(f"cache {path}: is also an output ({out}); give the cache its "
                             "own file")
    size = len(os.fsencode(path.name))
    if size > 255:
        raise InputError(f"cache {str(path)[:80]}…: the file name is {size} bytes, longer "
                         "than the 255 file systems take")
    if path.is_symlink():
        raise InputError(f"cache {path}: is a symbolic link; give the cache file itself")
    if path.exists():
        mode = os.stat(path).st_mode
        if stat.S_ISDIR(mode):
            raise InputError(f"cache {path}: is a folder; give a file name")
        if not stat.S_ISREG(mode):
            raise InputError(f"cache {path}: is not a regular file (a FIFO, device or "
                             "socket); give a file name")
        if not is_pair_cache(path):
            raise InputError(f"cache {path}: exists and is not a morph-app distance cache; "
                             "it is left as it is (choose another --cache name)")
        if not os.access(path, os.R_OK | os.W_OK):
            raise InputError(f"cache {path}: cannot be read and written (permissions)")
    if not path.parent.is_dir():
        raise InputError(f"cache {path}: the folder {path.parent} does not exist")
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise InputError(f"cache {path}: the folder {path.parent} is not writable")
    return path


def _same_file(a: Path, b: Path) -> bool:
    # the rule of morph_app.io.atomic.check_not_input (collections do not import io)
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.normcase(os.path.realpath(a)) == os.path.normcase(os.path.realpath(b))


def _digest(opts: np.ndarray, src: np.ndarray, tgt: np.ndarray, values: np.ndarray) -> str:
    h = hashlib.blake2b(digest_size=16)
    for arr in (opts, src, tgt):
        h.update(np.ascontiguousarray(arr, dtype=_KEY).tobytes())
    h.update(np.ascontiguousarray(values, dtype="<f8").tobytes())
    return h.hexdigest()


def _is_key(b: bytes) -> bool:
    return len(b) == 32 and _HEX.issuperset(b)


class _Corrupt(ValueError):
    pass


def _read_entries(path: Path) -> dict[tuple[bytes, bytes, bytes], float]:
    """The entries of the cache file at ``path`` ({} for an empty file).

    Raises ``_Corrupt`` (or one of ``_READ_ERRORS``) for anything that does not check out.
    """
    fd = _open_regular(path)
    with os.fdopen(fd, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        if size == 0:
            return {}
        if size > MAX_CACHE_BYTES:
            raise _Corrupt(f"{size} bytes, more than the {MAX_CACHE_BYTES} read")
        with np.load(fh, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise _Corrupt("not an archive")
            if str(data.get("magic", "")) != CACHE_MAGIC:
                raise _Corrupt("no morph-app cache header (an older format)")
            fmt = int(data["format"])
            if fmt != CACHE_FORMAT:
                raise _Corrupt(f"format {fmt}, this morph-app writes {CACHE_FORMAT}")
            opts, src, tgt = data["options"], data["source"], data["target"]
            values = np.asarray(data["distance"], dtype=float)
            digest = str(data["digest"])
    n = len(values)
    if (values.ndim != 1 or not (opts.shape == src.shape == tgt.shape == (n,))
            or not all(a.dtype == np.dtype(_KEY) for a in (opts, src, tgt))):
        raise _Corrupt("inconsistent arrays")
    if not np.all(np.isfinite(values)) or np.any(values < 0):
        raise _Corrupt("distances that are not finite and >= 0")
    if digest != _digest(opts, src, tgt, values):
        raise _Corrupt("its digest does not match its entries")
    entries = {}
    for o, s, t, v in zip(opts.tolist(), src.tolist(), tgt.tolist(), values.tolist(),
                          strict=True):
        if not (_is_key(o) and _is_key(s) and _is_key(t)):
            raise _Corrupt("keys that are not hashes")
        entries[(o, s, t)] = v
    return entries


@contextmanager
def _locked(path: Path):
    """An exclusive lock on the folder of ``path`` while a save merges and replaces it.

    ``flock`` on the folder itself: no lock file is left behind or could be planted.
    Where ``flock`` is missing (Windows) the save merges without a lock.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    fd = os.open(path.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


class PairCache:
    """Ordered-pair distances on disk.

    Parameters
    ----------
    path : str or Path
        The cache file: created at once when missing (its folder must exist), else a
        morph-app cache (:func:`check_cache_file`).
    options_key : str
        From :func:`options_key`: only entries with this key are read or written.
    """

    def __init__(self, path, options_key: str):
        self.path = check_cache_file(path)
        self.options_key = options_key.encode("ascii")
        self._entries: dict[tuple[bytes, bytes, bytes], float] = {}
        self._dirty = False
        self._saved_at = time.monotonic()
        self._save_failed = False
        self.rebuilt = False
        if self.path.exists():
            self._load()
        else:
            self._dirty = True
            self._write()  # a folder that cannot take the file is found now, not at the end

    def __len__(self) -> int:
        return len(self._entries)

    def _load(self) -> None:
        try:
            self._entries = _read_entries(self.path)
        except InputError:
            raise
        except _READ_ERRORS as exc:
            warnings.warn(f"the distance cache {self.path} is unreadable or corrupt ({exc}); "
                          "it is ignored and rebuilt", CacheWarning, stacklevel=3)
            self.rebuilt = True
            self._dirty = True

    def get(self, source_key: str, target_key: str) -> float | None:
        """The stored distance of (source, target) under these settings, or None."""
        return self._entries.get((self.options_key, source_key.encode("ascii"),
                                  target_key.encode("ascii")))

    def put(self, source_key: str, target_key: str, distance: float) -> None:
        self._entries[(self.options_key, source_key.encode("ascii"),
                       target_key.encode("ascii"))] = float(distance)
        self._dirty = True

    def maybe_save(self) -> None:
        """Save if there is something new and ``SAVE_SECONDS`` passed since the last save.

        A failure (a full disk) is a :class:`CacheWarning`, once; the job goes on and the
        final :meth:`save` tries again.
        """
        if self._dirty and time.monotonic() - self._saved_at >= SAVE_SECONDS:
            try:
                self._write()
            except InputError as exc:
                self._saved_at = time.monotonic()
                if not self._save_failed:
                    warnings.warn(f"{exc}; the job goes on and tries again at its end",
                                  CacheWarning, stacklevel=2)
                self._save_failed = True

    def save(self) -> None:
        """Write every entry, merged with what another run saved meanwhile (atomic).

        A failure is a :class:`CacheSaveWarning` (the caller's result is still written).
        """
        try:
            self._write()
        except InputError as exc:
            warnings.warn(f"{exc}; this run's new pairs are not in it", CacheSaveWarning,
                          stacklevel=2)

    def _write(self) -> None:
        if not self._dirty and self.path.exists():
            return
        try:
            self._merge_and_replace()
        except InputError:
            raise
        except OSError as exc:
            raise InputError(f"cache {self.path}: cannot save the cache "
                             f"({exc.strerror or exc})") from None
        self.rebuilt = False
        self._dirty = False
        self._saved_at = time.monotonic()

    def _merge_and_replace(self) -> None:
        with _locked(self.path):
            if self.path.exists() and not is_pair_cache(self.path):
                # someone put another file under the cache's name while the job ran
                raise InputError(f"cache {self.path}: is no longer a morph-app distance "
                                 "cache; it is left as it is")
            if self.path.exists() and not self.rebuilt:
                try:
                    on_disk = _read_entries(self.path)
                except _READ_ERRORS:
                    on_disk = {}  # replaced by a damaged file meanwhile: rebuilt
                merged = {**on_disk, **self._entries}
            else:
                merged = dict(self._entries)
            self._entries = merged
            self._replace(merged)

    def _replace(self, entries: dict) -> None:
        keys = list(entries)
        opts = np.array([k[0] for k in keys], dtype=_KEY)
        src = np.array([k[1] for k in keys], dtype=_KEY)
        tgt = np.array([k[2] for k in keys], dtype=_KEY)
        values = np.array([entries[k] for k in keys], dtype=float)
        arrays = {"magic": np.str_(CACHE_MAGIC), "format": np.int64(CACHE_FORMAT),
                  "options": opts, "source": src, "target": tgt, "distance": values,
                  "digest": np.str_(_digest(opts, src, tgt, values))}
        # mkstemp opens with O_EXCL: a link planted under its random name is not followed
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.",
                                   suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
