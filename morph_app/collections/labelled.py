"""A distance matrix that keeps the names of its items (issue 35).

:func:`~morph_app.collections.distance_matrix` returns a :class:`DistanceMatrix`: a plain
``(n, n)`` float array (every NumPy and SciPy function takes it as it is) that also knows
what its rows are called, file names for a folder, ``"curve 3"`` otherwise. It offers the
condensed form that :mod:`scipy.cluster.hierarchy` and :func:`scipy.spatial.distance.squareform`
use, and a pandas DataFrame when pandas is installed.

Names follow the matrix only while it stays the same ``n × n`` matrix: arithmetic
(``D / D.max()``, ``D.T``) keeps them; indexing and reductions (``D[:3]``, ``D.sum(0)``)
give plain arrays, so no row is ever shown under another item's name. :meth:`subset`
takes labelled sub-matrices.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..core.errors import InputError, InternalError

__all__ = ["DistanceMatrix", "check_distance_matrix", "names_of", "read_distance_matrix"]


class DistanceMatrix(np.ndarray):
    """A symmetric ``(n, n)`` distance matrix with the names of its ``n`` items.

    Parameters
    ----------
    values : (n, n) array_like
        Symmetric, zero diagonal, finite, non-negative.
    names : sequence of str, optional
        One name per row (default ``"curve 0"``, ``"curve 1"``, …); a repeated name
        cannot be looked up by name.

    Attributes
    ----------
    names : tuple of str

    Examples
    --------
    >>> from morph_app.collections.labelled import DistanceMatrix
    >>> D = DistanceMatrix([[0, 1, 2], [1, 0, 3], [2, 3, 0]], names=["a", "b", "c"])
    >>> D.condensed().tolist()
    [1.0, 2.0, 3.0]
    >>> D.distance("c", "b")
    3.0
    >>> D.subset(["c", "a"]).names
    ('c', 'a')
    """

    names: tuple | None  # None on a view that is not the n × n matrix

    def __new__(cls, values, names: Sequence[str] | None = None) -> DistanceMatrix:
        arr = check_distance_matrix(values)
        n = arr.shape[0]
        names = tuple(f"curve {i}" for i in range(n)) if names is None else tuple(names)
        if len(names) != n:
            raise InputError(f"{len(names)} names given for a {n} × {n} distance matrix")
        if not all(isinstance(s, str) for s in names):
            raise InputError("names must be strings")
        obj = arr.view(cls)
        obj.names = names
        return obj

    @classmethod
    def of_symmetric(cls, values: np.ndarray, names: Sequence[str]) -> DistanceMatrix:
        """A view of ``values``, an ``(n, n)`` float array built exactly symmetric with a
        zero diagonal (``distance_matrix``'s own), without the copies the checks of the
        constructor make (three ``n × n`` temporaries: 2.4 GB at 10 000 shapes)."""
        arr = np.asarray(values, dtype=float)
        n = arr.shape[0]
        if arr.shape != (n, n) or len(names) != n or not np.isfinite(arr.sum()):
            raise InternalError("of_symmetric: not a finished square distance matrix")
        obj = arr.view(cls)
        obj.names = tuple(names)
        return obj

    # -- NumPy plumbing: names survive only on the same n × n matrix -----------------------
    def __array_finalize__(self, obj) -> None:
        names = getattr(obj, "names", None)
        n = self.shape[0] if self.ndim == 2 else -1
        self.names = names if names is not None and self.shape == (n, n) == (
            len(names), len(names)) else None

    def __array_wrap__(self, arr, context=None, return_scalar=False):
        out = super().__array_wrap__(arr, context, return_scalar)
        if isinstance(out, DistanceMatrix) and out.names is None:
            plain = out.view(np.ndarray)
            return plain[()] if plain.ndim == 0 else plain
        return out

    def __getitem__(self, key):
        out = super().__getitem__(key)
        return out.view(np.ndarray) if isinstance(out, np.ndarray) else out

    def __reduce__(self):  # pickle (worker processes, joblib) keeps the names
        return (_rebuild, (np.asarray(self), self.names))

    def __repr__(self) -> str:
        body = np.array2string(np.asarray(self), precision=4, separator=", ", prefix="  ")
        return f"DistanceMatrix(names={list(self.names or ())!r},\n  {body})"

    # -- the labelled views -----------------------------------------------------------
    def index(self, name: str) -> int:
        """The row of the item called ``name``."""
        names = self.names or ()
        count = names.count(name)
        if count == 0:
            raise InputError(f"no item named {name!r} in this distance matrix")
        if count > 1:
            raise InputError(f"{count} items are named {name!r}; use row indices")
        return names.index(name)

    def distance(self, a: str, b: str) -> float:
        """The distance between the items called ``a`` and ``b``."""
        return float(np.asarray(self)[self.index(a), self.index(b)])

    def subset(self, items: Sequence[str | int]) -> DistanceMatrix:
        """The labelled sub-matrix of ``items`` (names or row indices), in that order."""
        rows = [self.index(it) if isinstance(it, str) else int(it) for it in items]
        n = self.shape[0]
        if any(not 0 <= r < n for r in rows):
            raise InputError(f"row indices must lie in [0, {n}), got {rows}")
        sub = np.asarray(self)[np.ix_(rows, rows)]
        return DistanceMatrix(sub, None if self.names is None else [self.names[r] for r in rows])

    def condensed(self) -> np.ndarray:
        """The ``(n (n − 1) / 2,)`` upper triangle row by row (``scipy``'s condensed form).

        ``scipy.cluster.hierarchy.linkage(D.condensed(), "average")`` clusters it.
        """
        i, j = np.triu_indices(self.shape[0], 1)
        return np.asarray(self)[i, j].copy()

    def frame(self):
        """The matrix as a ``pandas.DataFrame`` indexed and labelled by the names.

        Raises
        ------
        ImportError
            pandas is not installed (it is optional: ``pip install pandas``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("DistanceMatrix.frame() needs pandas, which is optional: "
                              "pip install pandas") from None
        return pd.DataFrame(np.asarray(self).copy(), index=list(self.names),
                            columns=list(self.names))


def _rebuild(values, names):
    return DistanceMatrix(values, names)


def check_distance_matrix(D, what: str = "distance matrix") -> np.ndarray:
    """``D`` as a float ``(n, n)`` array, checked: square, finite, symmetric, non-negative,
    zero diagonal (an :class:`InputError` otherwise)."""
    try:
        arr = np.array(D, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"a {what} must be an (n, n) array of numbers") from None
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise InputError(f"a {what} must be square, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"the {what} has unknown (NaN) or infinite entries")
    scale = float(np.max(np.abs(arr))) if arr.size else 0.0
    tol = 1e-9 * max(scale, 1.0)
    if np.any(np.abs(arr - arr.T) > tol):
        raise InputError(f"the {what} is not symmetric")
    if np.any(arr < 0):
        raise InputError(f"the {what} has negative entries")
    if np.any(np.abs(np.diag(arr)) > tol):
        raise InputError(f"the {what} has a non-zero diagonal")
    return 0.5 * (arr + arr.T)


def names_of(D) -> tuple | None:
    """The item names of a :class:`DistanceMatrix` (None for a plain array)."""
    return getattr(D, "names", None) if isinstance(D, DistanceMatrix) else None


def read_distance_matrix(path) -> DistanceMatrix:
    """A distance matrix saved by ``morph-app distances``: the labelled ``.csv`` (the
    names as header and first column) or an ``.npy`` (names ``"curve i"``).

    Raises
    ------
    InputError
        Not such a file, or not a valid distance matrix (square, symmetric, finite, zero
        diagonal), with the file and the row named.
    """
    import csv

    path = Path(path)
    if path.suffix.lower() == ".npy":
        try:
            values = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise InputError(f"{path}: not a readable .npy matrix ({exc})") from None
        try:
            return DistanceMatrix(values)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
    if path.suffix.lower() != ".csv":
        raise InputError(f"{path}: a saved distance matrix is a .csv or .npy file")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = csv.reader(fh)
            header = next(rows, None)
            if not header or header[0] != "name" or len(header) < 2:
                raise InputError(f"{path}: not a distance matrix of morph-app distances "
                                 "(its header is 'name' and the item names)")
            names = header[1:]
            n = len(names)
            values = np.empty((n, n))
            count = 0
            for i, row in enumerate(rows):
                if i >= n or len(row) != n + 1 or row[0] != names[i]:
                    raise InputError(f"{path}: row {i + 2} is not the row of "
                                     f"{names[min(i, n - 1)]!r} ({n} values after its name)")
                try:
                    values[i] = [float(v) for v in row[1:]]
                except ValueError:
                    raise InputError(f"{path}: row {i + 2} holds something that is not a "
                                     "number") from None
                count += 1
            if count != n:
                raise InputError(f"{path}: {count} rows for {n} names")
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text (CSV) file") from None
    try:
        return DistanceMatrix(values, names)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
