"""A resumable store of solved pairs: ``cache=PATH`` of the collection functions.

Each entry is the distance of one *ordered* pair (source, target), keyed by a hash of both
curves' data and labels (``inputs.curve_key``) and a hash of the solver settings and the
package version (:func:`options_key`). So an interrupted run continues where it stopped,
adding curves to a collection solves only the new pairs, and entries solved with other
settings stay in the file but are never read for these.

Layout (format 3), made for collections of 10 000 shapes (50 million pairs): a header
(``CACHE_MAGIC`` and the format), then *blocks* that runs append and never rewrite (only
a repair of damage does). A block is a marker, its record count and a digest of both and
its records; a record is the options key, the source and target keys (16 bytes each) and
the distance (float64), 56 bytes. A job buffers at most ``FLUSH_RECORDS`` new pairs and
appends them as one block when the buffer is full, every ``SAVE_SECONDS`` and at its end;
reading streams the file one block at a time. So the cache costs a job ``FLUSH_RECORDS``
records of memory (and one block read at a time) whatever the number of pairs in it or in
the job, and a save writes only what is new.

A cache is *read or created*, never a file of someone else's: :func:`check_cache_file`
refuses, before any work, a path that is an input or another output, a folder, a FIFO or
device, a symbolic link, a file that is not a morph-app cache, and a file or folder that
cannot be written. Nothing damaged is trusted and nothing whole is lost: a block that does
not check out (a torn block from a run killed while saving, a flipped byte, a forged
distance) is skipped with a :class:`CacheWarning`, and reading resumes at the next block
whose digest matches. The next save repairs the file: a torn tail is cut off; damage
between whole blocks is removed by writing the whole blocks to a new file that replaces
the old one atomically (temporary file, fsync, rename), so a run killed during the repair
leaves the old file as it was. The damaged pairs are solved again. A cache of the earlier
single-archive layout (format 2) is reported and replaced the same way at the first save.

Two runs may share one cache: every read and append takes an exclusive lock (``flock`` on
the cache's folder), and each append goes after whatever the other run appended, so no
run drops the other's pairs. A save that fails (a full disk) during a job is a
:class:`CacheWarning`, the buffered pairs are dropped (memory stays bounded) and the job
goes on; at its end a failed save, or pairs dropped earlier, is a
:class:`CacheSaveWarning`, which the CLI turns into exit 2 after writing its result.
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
from collections.abc import Callable, Iterable
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from ..core.options import SolveOptions

__all__ = ["PairCache", "CacheWarning", "CacheSaveWarning", "options_key", "check_cache_file",
           "is_pair_cache", "key_bytes", "CACHE_FORMAT", "CACHE_MAGIC", "SAVE_SECONDS",
           "FLUSH_RECORDS", "RECORD", "RECORD_BYTES", "MAX_BLOCK_RECORDS"]

#: version of the file layout (part of every options key)
CACHE_FORMAT = 3
#: the first bytes of every cache file (then the format, a little-endian uint32)
CACHE_MAGIC = b"morph-app pair cache\n"
_HEADER = CACHE_MAGIC + struct.pack("<I", CACHE_FORMAT)
#: while a job runs, new entries reach the file at most this long after they are solved
SAVE_SECONDS = 10.0
#: most new pairs a job holds before it appends them (the cache's memory: 56 bytes each)
FLUSH_RECORDS = 4096
#: one record: options key, source key, target key (16-byte digests) and the distance
RECORD = np.dtype([("options", "S16"), ("source", "S16"), ("target", "S16"),
                   ("distance", "<f8")])
RECORD_BYTES = RECORD.itemsize
#: most records in one block; a block header claiming more is damage
MAX_BLOCK_RECORDS = 1 << 16
_BLOCK = struct.Struct("<4sI16s")  # marker, record count, digest of count and records
_MARKER = b"PB03"
#: records read at once from the start of a block (the read's memory, about 3.5 MB)
_READ_RECORDS = MAX_BLOCK_RECORDS
# the members of the earlier archive layout (format 2), recognised to be rebuilt
_OLD_MEMBERS = {"format.npy", "options.npy", "source.npy", "target.npy", "distance.npy"}


class CacheWarning(UserWarning):
    """A cache file was unreadable or inconsistent and is being rebuilt, or a save failed."""


class CacheSaveWarning(CacheWarning):
    """The final save of a cache failed: some of this run's new pairs are not in it."""


def options_key(options: SolveOptions, extra: str = "") -> str:
    """Hash of the settings that change a distance, the package version and ``extra``."""
    from .. import __version__

    text = json.dumps({"options": options.as_dict(), "version": __version__,
                       "format": CACHE_FORMAT, "extra": extra}, sort_keys=True)
    return hashlib.blake2b(text.encode("utf-8"), digest_size=16).hexdigest()


def key_bytes(key: str) -> bytes:
    """A curve key (32 hex digits, ``inputs.curve_key``) as the 16 bytes a record holds."""
    try:
        raw = bytes.fromhex(key)
    except (TypeError, ValueError):
        raw = b""
    if len(raw) != 16:
        raise InputError(f"a cache key must be 32 hex digits, got {key!r}")
    return raw


def _options_bytes(key: str) -> bytes:
    # any text names a setting; its digest is what records carry
    return hashlib.blake2b(key.encode("utf-8"), digest_size=16).digest()


def _open_regular(path: Path, flags: int = os.O_RDONLY) -> int:
    """A descriptor of ``path``; refuses links, FIFOs and devices without blocking."""
    fd = os.open(path, flags | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise InputError(f"cache {path}: is not a regular file")
    return fd


def _kind_of(fh) -> str:
    """``"empty"``, ``"current"``, ``"old"`` (format 2 or another format of ours) or
    ``"foreign"``, from the first bytes of an open file."""
    fh.seek(0)
    head = fh.read(len(_HEADER))
    if not head:
        return "empty"
    if head == _HEADER:
        return "current"
    if head.startswith(CACHE_MAGIC):
        return "old"  # another format of this layout
    if len(head) < len(_HEADER) and CACHE_MAGIC.startswith(head):
        return "old"  # a header torn at its creation
    if not head.startswith(b"PK\x03\x04"):
        return "foreign"
    fh.seek(0)
    try:
        with zipfile.ZipFile(fh) as zf:
            names = set(zf.namelist())
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, struct.error):
        # a damaged archive of ours still starts with the zip header and our first member
        fh.seek(0)
        head = fh.read(64)
        return "old" if (b"magic.npy" in head or b"format.npy" in head) else "foreign"
    return "old" if _OLD_MEMBERS <= names else "foreign"


def is_pair_cache(path) -> bool:
    """Whether ``path`` is a morph-app pair cache (of any format, damaged or not).

    A file that starts with the cache header counts, whatever follows (a damaged cache is
    rebuilt), and so does an archive of the earlier layout; anything else — text, another
    zip, an ``.npy`` — does not. An empty file counts (it holds nothing to lose).
    """
    path = Path(path)
    try:
        fd = _open_regular(path)
    except (OSError, InputError):
        return False
    with os.fdopen(fd, "rb") as fh:
        return _kind_of(fh) != "foreign"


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
        try:
            with os.fdopen(_open_regular(path), "rb") as fh:
                ours = _kind_of(fh) != "foreign"
        except OSError as exc:
            raise InputError(f"cache {path}: cannot be read ({exc.strerror or exc})") from None
        if not ours:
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


def _block_digest(count: int, payload: bytes) -> bytes:
    h = hashlib.blake2b(digest_size=16)
    h.update(struct.pack("<I", count))
    h.update(payload)
    return h.digest()


def _pack_block(records: np.ndarray) -> bytes:
    if not len(records):
        return b""
    payload = np.ascontiguousarray(records, dtype=RECORD).tobytes()
    return _BLOCK.pack(_MARKER, len(records), _block_digest(len(records), payload)) + payload


class _Damage(ValueError):
    """Where a cache stops checking out, and why."""

    def __init__(self, offset: int, why: str):
        super().__init__(why)
        self.offset = offset


def _block_at(fh, offset: int, size: int, verify: bool) -> tuple[int, np.ndarray | None]:
    """The record count of the block at ``offset`` and (``verify``) its checked records.

    Raises ``_Damage`` for a torn, malformed or forged block.
    """
    fh.seek(offset)
    head = fh.read(_BLOCK.size)
    if len(head) < _BLOCK.size:
        raise _Damage(offset, "it ends in a torn block (a run was stopped while saving)")
    marker, count, digest = _BLOCK.unpack(head)
    if marker != _MARKER or not 1 <= count <= MAX_BLOCK_RECORDS:
        raise _Damage(offset, f"a malformed block at byte {offset}")
    end = offset + _BLOCK.size + count * RECORD_BYTES
    if end > size:
        raise _Damage(offset, "it ends in a torn block (a run was stopped while saving)")
    if not verify:
        return count, None
    payload = fh.read(count * RECORD_BYTES)
    if len(payload) != count * RECORD_BYTES or _block_digest(count, payload) != digest:
        raise _Damage(offset, f"the block at byte {offset} fails its digest")
    records = np.frombuffer(payload, dtype=RECORD)
    dist = records["distance"]
    if not np.all(np.isfinite(dist)) or np.any(dist < 0):
        raise _Damage(offset, f"the block at byte {offset} holds distances that are not "
                              "finite and >= 0")
    return count, records


#: bytes scanned at once when looking for the next whole block after damage
_SCAN_BYTES = 1 << 20


def _next_block(fh, start: int, size: int) -> int | None:
    """The offset of the first block at or after ``start`` that checks out (marker, count,
    digest and values), or None: where reading resumes after damage.

    A marker inside a damaged region, or inside a record, is not taken for a block unless
    the 16-byte digest of what follows it matches, so nothing damaged is read as data.
    """
    pos = start
    while pos < size:
        fh.seek(pos)
        chunk = fh.read(min(_SCAN_BYTES, size - pos) + len(_MARKER) - 1)
        hit = chunk.find(_MARKER)
        while hit >= 0:
            try:
                _block_at(fh, pos + hit, size, verify=True)
                return pos + hit
            except _Damage:
                hit = chunk.find(_MARKER, hit + 1)
        pos += _SCAN_BYTES
    return None


@contextmanager
def _locked(path: Path):
    """An exclusive lock on the folder of ``path`` while a run reads or appends to it.

    ``flock`` on the folder itself: no lock file is left behind or could be planted.
    Where ``flock`` is missing (Windows) there is no lock.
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
    """Ordered-pair distances on disk, appended in blocks, read as a stream.

    Parameters
    ----------
    path : str or Path
        The cache file: created at once when missing (its folder must exist), else a
        morph-app cache (:func:`check_cache_file`).
    options_key : str
        From :func:`options_key`: only entries with this key are read or written.

    Notes
    -----
    Memory: a buffer of ``FLUSH_RECORDS`` records (56 bytes each) and, while
    :meth:`read` runs, one block; never the file's entries.
    """

    def __init__(self, path, options_key: str):
        self.path = check_cache_file(path)
        self.options_key = options_key
        self._okey = _options_bytes(options_key)
        self._buffer = np.zeros(FLUSH_RECORDS, dtype=RECORD)
        self._buffer["options"] = self._okey
        self._held = 0                # records in the buffer
        self._end: int | None = None  # where the blocks known whole end, once known
        self._ident: tuple | None = None  # (device, inode) of the file _end refers to
        self._damaged = False         # read() found damage from _end on or between blocks
        self._reset = False           # not this layout: start the file afresh
        self._saved_at = time.monotonic()
        self._save_failed = False
        self.dropped = 0              # new pairs a failed save could not keep
        self.appends = 0              # blocks this object appended
        with _locked(self.path):
            if self.path.exists():
                self._check_header()
            else:
                self._create()  # a folder that cannot take the file is found now

    # -- the file's state ---------------------------------------------------------------
    def _create(self) -> None:
        # the file appears whole, with its header: a temporary file beside it (mkstemp
        # opens with O_EXCL, so no link planted under its name is followed), then rename
        try:
            fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.",
                                       suffix=".tmp")
            try:
                with os.fdopen(fd, "wb") as fh:
                    fh.write(_HEADER)
                    fh.flush()
                    os.fsync(fh.fileno())
                os.replace(tmp, self.path)
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
            _fsync_folder(self.path.parent)
        except OSError as exc:
            raise InputError(f"cache {self.path}: cannot create the cache "
                             f"({exc.strerror or exc})") from None
        self._end, self._ident = len(_HEADER), _identity(os.stat(self.path))

    def _check_header(self) -> None:
        try:
            with os.fdopen(_open_regular(self.path), "rb") as fh:
                kind = _kind_of(fh)
        except OSError as exc:
            raise InputError(f"cache {self.path}: cannot be read "
                             f"({exc.strerror or exc})") from None
        if kind == "foreign":  # pragma: no cover - check_cache_file refused it
            raise InputError(f"cache {self.path}: is not a morph-app distance cache")
        if kind == "old":
            self._warn_rebuilt("it is of an earlier format")
            self._reset = True
        elif kind == "empty":
            self._reset = True

    def _warn_rebuilt(self, why: str) -> None:
        warnings.warn(f"the distance cache {self.path} is corrupt or unreadable ({why}); "
                      "what it cannot vouch for is ignored and rebuilt", CacheWarning,
                      stacklevel=4)

    # -- reading ------------------------------------------------------------------------
    def read(self, visit: Callable[[np.ndarray, np.ndarray, np.ndarray], None]) -> int:
        """Stream the entries of these settings: ``visit(sources, targets, distances)``
        per block (``(m,)`` arrays of 16-byte keys and float distances).

        Returns the number of entries visited. Damage is a :class:`CacheWarning`: the
        damaged bytes are skipped, reading resumes at the next block that checks out (so
        no whole block before or after the damage is lost), and the next save repairs the
        file.

        Raises
        ------
        InputError
            The file cannot be read (permissions, an I/O error).
        """
        if self._reset:
            return 0
        try:
            with _locked(self.path):
                return self._read(visit)
        except OSError as exc:
            raise InputError(f"cache {self.path}: cannot be read "
                             f"({exc.strerror or exc})") from None

    def _read(self, visit) -> int:
        seen = 0
        fd = _open_regular(self.path)
        with os.fdopen(fd, "rb", buffering=1 << 20) as fh:
            info = os.fstat(fh.fileno())
            size = info.st_size
            kind = _kind_of(fh)
            if kind != "current":
                if kind != "empty":
                    self._warn_rebuilt("it was replaced by a file of another format")
                self._reset = True
                return 0
            offset, damage, skipped = len(_HEADER), None, 0
            good_end = offset
            while offset < size:
                try:
                    count, records = _block_at(fh, offset, size, verify=True)
                except _Damage as exc:
                    damage = damage or str(exc)
                    resume = _next_block(fh, offset + 1, size)
                    skipped += (size if resume is None else resume) - offset
                    if resume is None:
                        break
                    offset = resume
                    continue
                assert records is not None  # verify=True
                mine = records[records["options"] == self._okey]
                if len(mine):
                    visit(mine["source"], mine["target"], mine["distance"])
                    seen += len(mine)
                offset += _BLOCK.size + count * RECORD_BYTES
                if damage is None:
                    good_end = offset
            if damage is not None:
                self._warn_rebuilt(f"{damage}; {skipped} damaged bytes are skipped, every "
                                   "whole block is kept")
            self._end, self._ident = good_end, _identity(info)
            self._damaged = damage is not None
        return seen

    def get(self, source_key: str, target_key: str) -> float | None:
        """The stored distance of (source, target) under these settings, or None.

        Reads the whole file (a check, not the way jobs look pairs up: they :meth:`read`
        once into the table of their pairs).
        """
        src, tgt = key_bytes(source_key), key_bytes(target_key)
        found: list[float] = []

        def visit(s, t, d):
            hit = np.flatnonzero((s == src) & (t == tgt))
            if len(hit):
                found.append(float(d[hit[-1]]))

        self.read(visit)
        held = self._buffer[:self._held]
        hit = np.flatnonzero((held["source"] == src) & (held["target"] == tgt))
        if len(hit):
            return float(held["distance"][hit[-1]])
        return found[-1] if found else None

    # -- writing ------------------------------------------------------------------------
    def put(self, source_key: str, target_key: str, distance: float) -> None:
        """Buffer one solved pair; a full buffer is appended at once."""
        self.put_many(np.array([key_bytes(source_key)], dtype="S16"),
                      np.array([key_bytes(target_key)], dtype="S16"), [distance])

    def put_many(self, sources: np.ndarray, targets: np.ndarray, distances) -> None:
        """Buffer solved pairs: ``(m,)`` arrays of 16-byte keys (``S16``, from
        :func:`key_bytes`) and their distances; each time the buffer fills it is appended.
        """
        sources, targets = np.asarray(sources), np.asarray(targets)
        distances = np.asarray(distances, dtype=float)
        m = len(distances)
        if (sources.dtype != np.dtype("S16") or targets.dtype != np.dtype("S16")
                or sources.shape != (m,) or targets.shape != (m,)):
            raise InputError("put_many takes (m,) arrays of 16-byte keys and m distances")
        start = 0
        while start < m:
            take = min(len(self._buffer) - self._held, m - start)
            buf = self._buffer[self._held:self._held + take]
            buf["source"] = sources[start:start + take]
            buf["target"] = targets[start:start + take]
            buf["distance"] = distances[start:start + take]
            self._held += take
            start += take
            if self._held == len(self._buffer):
                self._flush_during_job()

    def maybe_save(self) -> None:
        """Append the buffer if ``SAVE_SECONDS`` passed since the last save.

        A failure (a full disk) is a :class:`CacheWarning`, once; the buffered pairs are
        dropped (memory stays bounded) and the job goes on.
        """
        if self._held and time.monotonic() - self._saved_at >= SAVE_SECONDS:
            self._flush_during_job()

    def _flush_during_job(self) -> None:
        try:
            self._flush()
        except InputError as exc:
            self.dropped += self._held
            self._held = 0
            self._saved_at = time.monotonic()
            if not self._save_failed:
                warnings.warn(f"{exc}; the job goes on, and pairs solved meanwhile may be "
                              "missing from the cache", CacheWarning, stacklevel=3)
            self._save_failed = True

    def save(self) -> None:
        """Append what is buffered (the end of a job).

        A failure, or pairs an earlier failed save dropped, is a :class:`CacheSaveWarning`
        (the caller's result is still written).
        """
        try:
            self._flush()
        except InputError as exc:
            self.dropped += self._held
            self._held = 0
            if not self.dropped:  # only the repair of damage failed: nothing new is lost
                warnings.warn(f"{exc}; the damaged cache is left as it was (its whole "
                              "blocks are still read)", CacheWarning, stacklevel=2)
                return
            warnings.warn(f"{exc}; {self.dropped} of this run's new pairs are not in it",
                          CacheSaveWarning, stacklevel=2)
            return
        if self.dropped:
            warnings.warn(f"cache {self.path}: {self.dropped} of this run's new pairs are "
                          "not in it (a save failed during the job)", CacheSaveWarning,
                          stacklevel=2)

    def _flush(self) -> None:
        if not self._held and not self._damaged:
            return  # (damage read() found is repaired even when nothing is new)
        try:
            with _locked(self.path):
                self._append(self._buffer[:self._held])
        except InputError:
            raise
        except OSError as exc:
            raise InputError(f"cache {self.path}: cannot save the cache "
                             f"({exc.strerror or exc})") from None
        self._held = 0
        self._saved_at = time.monotonic()

    def _append(self, records: np.ndarray) -> None:
        """Append ``records`` as one block after every block on disk (the lock is held).

        A block is written after the last whole block, so a run killed while appending
        leaves a torn tail that the next append cuts off. Damage between whole blocks
        (found by :meth:`read`, or by this walk) is repaired by :meth:`_rewrite`: the
        blocks that check out and this one, into a new file that replaces the old one
        atomically.
        """
        if not self.path.exists():
            raise InputError(f"cache {self.path}: was removed while the job ran")
        fd = _open_regular(self.path, os.O_RDWR)
        with os.fdopen(fd, "r+b") as fh:
            kind = _kind_of(fh)
            if kind == "foreign":
                # someone put another file under the cache's name while the job ran
                raise InputError(f"cache {self.path}: is no longer a morph-app distance "
                                 "cache; it is left as it is")
            info = os.fstat(fh.fileno())
            size = info.st_size
            if kind != "current" or self._reset:
                self._rewrite(None, records)  # the old content is not of this layout
                return
            end = self._end
            if end is None or self._ident != _identity(info) or end > size:
                end = len(_HEADER)  # another run repaired the file: walk it afresh
            # past the blocks other runs appended since; where read() found damage, every
            # block is checked, elsewhere its frame
            verify = self._damaged
            while end < size:
                try:
                    count, _ = _block_at(fh, end, size, verify=verify)
                except _Damage:
                    if _next_block(fh, end + 1, size) is not None:
                        self._rewrite(fh, records)  # whole blocks lie past the damage
                        return
                    break  # a torn tail (a run killed while appending): cut off
                end += _BLOCK.size + count * RECORD_BYTES
            if end != size:
                fh.truncate(end)
            fh.seek(end)
            fh.write(_pack_block(records))
            fh.flush()
            os.fsync(fh.fileno())
            self._end, self._ident, self._damaged = fh.tell(), _identity(info), False
        self.appends += bool(len(records))

    def _rewrite(self, old, records: np.ndarray) -> None:
        """Replace the file, atomically, by the blocks of ``old`` (an open cache file, or
        None) that check out and a block of ``records`` (the lock is held).

        The new file is written beside the old (``mkstemp``: ``O_EXCL``, no link followed),
        fsynced and renamed over it: a run killed meanwhile leaves the old file whole. One
        block is held at a time.
        """
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.",
                                   suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as out:
                out.write(_HEADER)
                if old is not None:
                    size = os.fstat(old.fileno()).st_size
                    offset = len(_HEADER)
                    while offset < size:
                        try:
                            count, _ = _block_at(old, offset, size, verify=True)
                        except _Damage:
                            resume = _next_block(old, offset + 1, size)
                            if resume is None:
                                break
                            offset = resume
                            continue
                        length = _BLOCK.size + count * RECORD_BYTES
                        old.seek(offset)
                        out.write(old.read(length))
                        offset += length
                out.write(_pack_block(records))
                out.flush()
                os.fsync(out.fileno())
                end = out.tell()
            os.replace(tmp, self.path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        _fsync_folder(self.path.parent)
        self._end, self._ident = end, _identity(os.stat(self.path))
        self._damaged = self._reset = False
        self.appends += bool(len(records))


def _identity(info: os.stat_result) -> tuple[int, int]:
    return info.st_dev, info.st_ino


def _fsync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable (where folders can be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # pragma: no cover - Windows
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - file systems without folder fsync
        pass
    finally:
        os.close(fd)
