"""Where the in-between shapes of a morph sit: the anchor option of the morph view.

The shape-space geodesic fixes each in-between's shape; its placement is a choice. The
geodesic frames interpolate the centroid, so open curves whose keys share end points
drift at the ends in between. An animator usually wants pinned ends instead; each anchor
moves every frame by a similarity (translation, or rotation + scale + translation) that
puts the chosen points on the straight line between their places in the two keys. The
shape of each frame is unchanged, and frame 0 and the last frame stay where they are.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from ...core.errors import InputError

__all__ = ["Anchor", "ANCHOR_WORDS", "anchor_frames"]


class Anchor(StrEnum):
    CENTROID = "centroid"   # the geodesic as computed: the centroid moves on a line
    FIRST = "first"         # translate each frame: the first point moves on a line
    ENDS = "ends"           # similarity per frame: first and last points on their lines


ANCHOR_WORDS = {
    Anchor.CENTROID: "Centroid",
    Anchor.FIRST: "First point",
    Anchor.ENDS: "Both ends",
}


def _times(k: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, k) if k > 1 else np.zeros(1)


def anchor_frames(frames, anchor, closed: bool, times=None) -> np.ndarray:
    """``frames`` placed by ``anchor``.

    Parameters
    ----------
    frames : (K, n, d) array
        A geodesic, frame ``k`` at time ``times[k]`` (frame 0 the source, the last the
        target as matched).
    anchor : Anchor or str
        ``"centroid"`` returns the frames as they are; ``"first"`` translates frame ``k`` so
        that its first point lies at ``(1 - t) p0 + t p1`` (``p0``, ``p1`` the first points
        of the keys); ``"ends"`` (open planar curves) maps the first and the last point of
        each frame onto their interpolated places by a rotation, a uniform scale and a
        translation. A closed curve has one end, so ``"ends"`` is ``"first"`` for it; a
        frame whose two ends coincide is only translated.
    times : (K,) array, optional
        The geodesic time of each frame (an eased schedule); default ``k / (K - 1)``.

    Returns
    -------
    (K, n, d) array
        A new array (the input is not changed).
    """
    try:
        anchor = Anchor(anchor)
    except ValueError:
        allowed = ", ".join(repr(a.value) for a in Anchor)
        raise InputError(f"anchor must be one of {allowed}, got {anchor!r}") from None
    arr = np.array(frames, dtype=float)
    if arr.ndim != 3 or arr.shape[1] < 1:
        raise InputError(f"frames must be a (K, n, d) array, got shape {arr.shape}")
    if anchor is Anchor.CENTROID:
        return arr
    if times is None:
        t = _times(arr.shape[0])[:, None]
    else:
        t = np.asarray(times, dtype=float).reshape(-1, 1)
        if len(t) != arr.shape[0] or not np.all(np.isfinite(t)):
            raise InputError(f"times must be {arr.shape[0]} finite numbers, one per frame")
    first = (1.0 - t) * arr[0, 0] + t * arr[-1, 0]  # (K, d)
    if anchor is Anchor.FIRST or closed or arr.shape[1] < 2:
        return arr + (first - arr[:, 0])[:, None, :]
    if arr.shape[2] != 2:
        raise InputError("pinning both ends needs planar curves (d = 2); use 'first' or "
                         "'centroid' for curves in 3-D")
    last = (1.0 - t) * arr[0, -1] + t * arr[-1, -1]
    z = arr[..., 0] + 1j * arr[..., 1]              # (K, n) complex points
    a0, a1 = z[:, 0], z[:, -1]
    b0 = first[:, 0] + 1j * first[:, 1]
    b1 = last[:, 0] + 1j * last[:, 1]
    span = a1 - a0
    scale = np.ones_like(span)
    tiny = 1e-12 * max(1.0, float(np.max(np.abs(z))))
    ok = (np.abs(span) > tiny) & (np.abs(b1 - b0) > tiny)
    scale[ok] = (b1[ok] - b0[ok]) / span[ok]        # rotation and scale as one complex
    w = b0[:, None] + scale[:, None] * (z - a0[:, None])
    return np.stack([w.real, w.imag], axis=-1)
