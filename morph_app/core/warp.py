"""Piecewise-linear reparametrizations (warps) of [0, 1] or of the circle."""

from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = ["Warp"]


class Warp:
    """A piecewise-linear nondecreasing map φ given by its nodes.

    Parameters
    ----------
    t : (M,) array_like
        Strictly increasing breakpoints from 0 to 1.
    values : (M,) array_like
        φ at the breakpoints, nondecreasing. For an open warp ``values[0] = 0`` and
        ``values[-1] = 1`` are expected (not enforced, so partial maps can be expressed);
        for a circle map (``closed=True``) ``values[-1] = values[0] + 1`` and φ extends
        by ``φ(t + 1) = φ(t) + 1`` (docs/design.md §2: stored unwrapped).
    closed : bool
        Whether φ is a circle map.

    Examples
    --------
    >>> w = Warp([0, 0.5, 1], [0, 0.25, 1])
    >>> float(w(0.75))
    0.625
    >>> float(w.inverse()(0.625))
    0.75
    """

    __slots__ = ("_t", "_values", "_closed")

    def __init__(self, t, values, closed: bool = False):
        t = np.array(t, dtype=float).reshape(-1)
        v = np.array(values, dtype=float).reshape(-1)
        if t.shape != v.shape or len(t) < 2:
            raise InputError("a warp needs matching t and values with at least 2 nodes")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise InputError("warp nodes must be finite")
        if np.any(np.diff(t) <= 0):
            raise InputError("warp breakpoints t must increase strictly")
        if np.any(np.diff(v) < -1e-12):
            raise InputError("warp values must be nondecreasing")
        self._t = t
        self._values = np.maximum.accumulate(v)
        self._closed = bool(closed)
        self._t.setflags(write=False)
        self._values.setflags(write=False)

    @classmethod
    def identity(cls, closed: bool = False) -> Warp:
        return cls([0.0, 1.0], [0.0, 1.0], closed=closed)

    @property
    def t(self) -> np.ndarray:
        return self._t

    @property
    def values(self) -> np.ndarray:
        return self._values

    @property
    def closed(self) -> bool:
        return self._closed

    def __repr__(self) -> str:
        return f"Warp({len(self._t)} nodes, {'circle' if self._closed else 'interval'})"

    def __call__(self, s):
        s = np.asarray(s, dtype=float)
        if self._closed:
            base = np.floor(s)
            return np.interp(s - base, self._t, self._values) + base
        return np.interp(s, self._t, self._values)

    def derivative(self) -> np.ndarray:
        """Slope on each piece, (M - 1,) array."""
        return np.diff(self._values) / np.diff(self._t)

    def inverse(self) -> Warp:
        """The generalized inverse: flat pieces become jumps, jumps become flat pieces.

        A circle map's inverse is again expressed on [0, 1] with its own seed.
        """
        t, v = self._t, self._values
        if not self._closed:
            lo, hi = v[0], v[-1]
            if hi <= lo:
                raise InputError("a constant warp has no inverse")
            # values may repeat (flat pieces): nudge to strictly increasing breakpoints
            vv, tt = _jump_nodes(v, t)
            return Warp((vv - lo) / (hi - lo), tt)
        # circle map: u = φ(t) on one turn; extend periodically and read off u in [0, 1]
        k = np.floor(v[0])
        vv, tt = v - k, t
        ext_u = np.concatenate([vv[:-1] - 1.0, vv[:-1], vv[:-1] + 1.0, [vv[-1] + 1.0]])
        ext_t = np.concatenate([tt[:-1] - 1.0, tt[:-1], tt[:-1] + 1.0, [tt[-1] + 1.0]])
        # flat pieces (also one across the seam) become jumps of the inverse
        ext_u, ext_t = _jump_nodes(ext_u, ext_t)
        inner = ext_u[(ext_u > 0.0) & (ext_u < 1.0)]
        grid = np.concatenate([[0.0], inner, [1.0]])
        vals = np.interp(grid, ext_u, ext_t)
        vals -= np.floor(vals[0])  # seed in [0, 1), as for every circle map we hand out
        return Warp(grid, vals, closed=True)

    def compose(self, inner: Warp) -> Warp:
        """``self ∘ inner``: ``(self.compose(inner))(t) == self(inner(t))``."""
        if self._closed != inner._closed:
            raise InputError("cannot compose a circle map with an interval map")
        # breakpoints: inner's nodes plus preimages under inner of self's nodes
        pre = []
        vi = inner.values
        if self._closed:
            for shift in range(int(np.floor(vi[0])) - 1, int(np.ceil(vi[-1])) + 1):
                pre.append(_preimages(inner, self._t + shift))
        else:
            pre.append(_preimages(inner, self._t))
        grid = np.unique(np.concatenate([inner.t, *pre]))
        grid = grid[(grid >= 0.0) & (grid <= 1.0)]
        return Warp(grid, self(inner(grid)), closed=self._closed)

    def as_dict(self) -> dict:
        return {"t": self._t.tolist(), "values": self._values.tolist(), "closed": self._closed}


def _preimages(w: Warp, targets: np.ndarray) -> np.ndarray:
    """Parameters where a nondecreasing piecewise-linear ``w`` takes the given values."""
    targets = targets[(targets >= w.values[0]) & (targets <= w.values[-1])]
    vv, tt = _strictly_increasing(w.values, w.t)
    return np.interp(targets, vv, tt)


def _jump_nodes(v: np.ndarray, t: np.ndarray, eps: float = 1e-12):
    """Nodes of the inverse graph ``(v, t)`` with every node kept.

    A flat piece of φ is a jump of φ⁻¹: the repeated value is nudged up by ``eps`` per
    repeat so the inverse takes the run's first node at the value and its last just above.
    """
    vv = v.astype(float).copy()
    for i in range(1, len(vv)):
        if vv[i] <= vv[i - 1]:
            vv[i] = vv[i - 1] + eps
    return vv, t


def _strictly_increasing(v: np.ndarray, t: np.ndarray):
    """Drop repeated values of a nondecreasing sequence, keeping the first occurrence."""
    keep = np.concatenate([[True], np.diff(v) > 0])
    return v[keep], t[keep]
