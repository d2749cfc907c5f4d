"""Which landmark pairs cannot be hard landmarks, in the core's own words.

The rule is the core's (:func:`morph_app.core.landmarks.crossing_pairs`, the function
``match`` refuses hard landmarks with): the app flags pairs exactly when it names some and
explains them with the sentence ``match`` raises, so the landmark list and a hard solve
never disagree. Which pairs it flags are the ones to move
(:func:`morph_app.core.landmarks.pairs_to_move`): a pair dragged past twenty others is
flagged alone, not with the twenty it crosses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.landmarks import crossing_pairs, pairs_to_move

__all__ = ["Crossings", "find_crossings"]


@dataclass(frozen=True)
class Crossings:
    """Landmark pairs that no increasing warp honours together.

    Attributes
    ----------
    pairs : tuple of (int, int)
        Index pairs ``(i, j)``, ``i < j``, into the list given to :func:`find_crossings`.
    indices : frozenset of int
        The pairs to move (the rows to flag): each is left out by some largest set of pairs
        that do not cross (:func:`~morph_app.core.landmarks.pairs_to_move`).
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
    to_move = np.flatnonzero(pairs_to_move(pairs, closed=closed)).tolist()
    return Crossings(pairs=found, indices=frozenset(to_move), message=message)
