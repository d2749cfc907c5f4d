"""Which landmark pairs cannot be hard landmarks, in the core's own words.

The rule is the core's (:func:`morph_app.core.landmarks.crossing_pairs`, the function
``match`` refuses hard landmarks with): the app flags exactly the pairs it names and
explains them with the sentence ``match`` raises, so the landmark list and a hard solve
never disagree.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.landmarks import crossing_pairs

__all__ = ["Crossings", "find_crossings"]


@dataclass(frozen=True)
class Crossings:
    """Landmark pairs that no increasing warp honours together.

    Attributes
    ----------
    pairs : tuple of (int, int)
        Index pairs ``(i, j)``, ``i < j``, into the list given to :func:`find_crossings`.
    indices : frozenset of int
        Every index that takes part in a crossing (the rows to flag).
    message : str or None
        Why, as ``match(..., landmark_mode="hard")`` says it; None when nothing crosses.
    """

    pairs: tuple[tuple[int, int], ...] = ()
    indices: frozenset[int] = frozenset()
    message: str | None = None

    def __bool__(self) -> bool:
        return bool(self.pairs)


def find_crossings(pairs, closed: bool) -> Crossings:
    """The crossing landmark pairs of ``pairs`` (a sequence of ``(s0, s1)``).

    Examples
    --------
    >>> find_crossings([(0.2, 0.5), (0.2, 0.6)], closed=False).message
    'hard landmarks cannot cross: pairs 1 and 2 are out of order'
    >>> bool(find_crossings([(0.1, 0.3), (0.5, 0.6), (0.9, 0.1)], closed=True))
    False
    """
    pairs = [(float(a), float(b)) for a, b in pairs]
    if len(pairs) < 2:
        return Crossings()
    found = tuple((int(i), int(j)) for i, j in crossing_pairs(pairs, closed=closed))
    if not found:
        return Crossings()
    # the sentence of core/match.py's refusal, pair numbers counted from 1
    names = ", ".join(f"{i + 1} and {j + 1}" for i, j in found)
    message = f"hard landmarks cannot cross: pairs {names} are out of order"
    return Crossings(pairs=found, indices=frozenset(k for p in found for k in p),
                     message=message)
