"""A resumable store of solved pairs: ``cache=PATH`` of the collection functions.

Each entry is the distance of one *ordered* pair (source, target), keyed by a hash of both
curves' data and labels (``inputs.curve_key``) and a hash of the solver settings and the
package version (:func:`options_key`). So an interrupted run continues where it stopped,
adding curves to a collection solves only the new pairs, and entries solved with other
settings stay in the file but are never read for these.

The file is an ``.npz`` archive (no pickles) written atomically — a temporary file in the
same folder, fsync, rename — every ``SAVE_SECONDS`` while a job runs and at its end. A file
that cannot be read, fails its zip checksums or holds inconsistent arrays is reported with a
:class:`CacheWarning` and rebuilt from scratch: it is never trusted.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
import warnings
import zipfile
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from ..core.options import SolveOptions

__all__ = ["PairCache", "CacheWarning", "options_key", "CACHE_FORMAT", "SAVE_SECONDS"]

#: version of the file layout (part of every options key)
CACHE_FORMAT = 1
#: while a job runs, new entries reach the file at most this long after they are solved
SAVE_SECONDS = 10.0
_KEY = "S32"


class CacheWarning(UserWarning):
    """A cache file was unreadable or inconsistent and is being rebuilt."""


def options_key(options: SolveOptions, extra: str = "") -> str:
    """Hash of the settings that change a distance, the package version and ``extra``."""
    from .. import __version__

    text = json.dumps({"options": options.as_dict(), "version": __version__,
                       "format": CACHE_FORMAT, "extra": extra}, sort_keys=True)
    return hashlib.blake2b(text.encode("utf-8"), digest_size=16).hexdigest()


class PairCache:
    """Ordered-pair distances on disk.

    Parameters
    ----------
    path : str or Path
        The cache file (created on the first save; its folder must exist).
    options_key : str
        From :func:`options_key`: only entries with this key are read or written.
    """

    def __init__(self, path, options_key: str):
        self.path = Path(path)
        if self.path.is_dir():
            raise InputError(f"cache {self.path} is a folder; give a file name")
        if not self.path.parent.is_dir():
            raise InputError(f"cache {self.path}: the folder {self.path.parent} does not "
                             "exist")
        self.options_key = options_key.encode("ascii")
        self._entries: dict[tuple[bytes, bytes, bytes], float] = {}
        self._dirty = False
        self._saved_at = time.monotonic()
        self.rebuilt = False
        if self.path.exists():
            self._load()

    def __len__(self) -> int:
        return len(self._entries)

    def _load(self) -> None:
        try:
            with np.load(self.path, allow_pickle=False) as data:
                fmt = int(data["format"])
                opts, src, tgt = data["options"], data["source"], data["target"]
                values = np.asarray(data["distance"], dtype=float)
            n = len(values)
            if (fmt != CACHE_FORMAT or values.ndim != 1
                    or not (opts.shape == src.shape == tgt.shape == (n,))
                    or not np.all(np.isfinite(values)) or np.any(values < 0)):
                raise ValueError("inconsistent arrays")
        except (OSError, ValueError, KeyError, EOFError, TypeError, zipfile.BadZipFile) as exc:
            warnings.warn(f"the distance cache {self.path} is unreadable or corrupt ({exc}); "
                          "it is ignored and rebuilt", CacheWarning, stacklevel=3)
            self.rebuilt = True
            self._dirty = True
            return
        self._entries = {(bytes(o), bytes(s), bytes(t)): float(v)
                         for o, s, t, v in zip(opts, src, tgt, values, strict=True)}

    def get(self, source_key: str, target_key: str) -> float | None:
        """The stored distance of (source, target) under these settings, or None."""
        return self._entries.get((self.options_key, source_key.encode("ascii"),
                                  target_key.encode("ascii")))

    def put(self, source_key: str, target_key: str, distance: float) -> None:
        self._entries[(self.options_key, source_key.encode("ascii"),
                       target_key.encode("ascii"))] = float(distance)
        self._dirty = True

    def maybe_save(self) -> None:
        """Save if there is something new and ``SAVE_SECONDS`` passed since the last save."""
        if self._dirty and time.monotonic() - self._saved_at >= SAVE_SECONDS:
            self.save()

    def save(self) -> None:
        """Write every entry atomically (a crash leaves the old file or the new one)."""
        if not self._dirty and self.path.exists():
            return
        keys = list(self._entries)
        arrays = {
            "format": np.int64(CACHE_FORMAT),
            "options": np.array([k[0] for k in keys], dtype=_KEY),
            "source": np.array([k[1] for k in keys], dtype=_KEY),
            "target": np.array([k[2] for k in keys], dtype=_KEY),
            "distance": np.array([self._entries[k] for k in keys], dtype=float),
        }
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
        self._dirty = False
        self._saved_at = time.monotonic()
