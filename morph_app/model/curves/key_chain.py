"""A keyframe chain being built in the app: its keys and the landmarks of each pair.

:class:`KeyChain` is immutable: every change returns a new chain, so an undo step is the
chain before. The landmarks belong to a pair of *neighbouring* keys: ``landmarks(k)`` are
key ``k`` to key ``k + 1``'s, in those keys' own reference parameters. They are kept by
the two keys' identities, so reordering keeps the landmarks of every pair that stays
neighbours (a pair that turns round has its landmarks turned round, ``(s0, s1) → (s1,
s0)``), a pair parted by a move gets its landmarks back when a later move makes the two
neighbours again, and a pair that first becomes neighbours starts without landmarks.
Removing a key drops the landmarks it had. :meth:`KeyChain.solve` is
:func:`~morph_app.core.chain.match_chain` on the chain.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import count

import numpy as np

from ...core.curve import Curve
from ...core.errors import InputError
from ...core.landmarks import as_landmark_array
from ...io.project import MAX_CHAIN_KEYS, ProjectChain

__all__ = ["KeyChain", "MAX_KEYS"]

#: most keys a chain holds (each pair is one solve), as many as a project keeps
MAX_KEYS = MAX_CHAIN_KEYS

_ids = count(1)


@dataclass(frozen=True, eq=False)  # compared by identity: a change is a new chain
class KeyChain:
    """Keys in chain order and the landmarks of each neighbouring pair.

    Attributes
    ----------
    keys : tuple of Curve
    ids : tuple of int
        A stable identity per key (so a pair's landmarks follow its keys through moves).
    pair_landmarks : dict of (int, int) to (L, 2) array
        Landmarks by the ids of the pair's keys, in that order.
    """

    keys: tuple = ()
    ids: tuple = ()
    pair_landmarks: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.keys)

    # -- reading ---------------------------------------------------------------------------
    def landmarks(self, k: int) -> np.ndarray:
        """The ``(L, 2)`` landmarks of key ``k`` to key ``k + 1`` (empty when none)."""
        self._check_pair(k)
        a, b = self.ids[k], self.ids[k + 1]
        if (a, b) in self.pair_landmarks:
            return self.pair_landmarks[(a, b)].copy()
        if (b, a) in self.pair_landmarks:
            return self.pair_landmarks[(b, a)][:, ::-1].copy()
        return np.zeros((0, 2))

    def all_landmarks(self) -> list:
        """One ``(L, 2)`` array (or None when empty) per neighbouring pair, as
        :func:`~morph_app.core.chain.match_chain` takes them."""
        out = []
        for k in range(len(self.keys) - 1):
            lm = self.landmarks(k)
            out.append(lm if len(lm) else None)
        return out

    def landmark_counts(self) -> list[int]:
        """How many landmarks each neighbouring pair has."""
        return [len(self.landmarks(k)) for k in range(len(self.keys) - 1)]

    # -- changing --------------------------------------------------------------------------
    def added(self, curve: Curve, landmarks=None) -> KeyChain:
        """The chain with ``curve`` appended; ``landmarks`` are from the last key to it.

        Raises
        ------
        InputError
            Not a Curve, open and closed keys mixed, dimensions mixed, too many keys, or
            landmarks without a key before this one.
        """
        if not isinstance(curve, Curve):
            raise InputError(f"a key must be a Curve, got {type(curve).__name__}")
        if len(self.keys) >= MAX_KEYS:
            raise InputError(f"a chain holds at most {MAX_KEYS} keys")
        if self.keys:
            first = self.keys[0]
            if curve.closed != first.closed:
                raise InputError(f"the chain's keys are {'closed' if first.closed else 'open'}"
                                 f"; this curve is {'closed' if curve.closed else 'open'}")
            if curve.dim != first.dim:
                raise InputError(f"the chain's keys are {first.dim}-D; this curve is "
                                 f"{curve.dim}-D")
        lm = as_landmark_array(landmarks) if landmarks is not None else np.zeros((0, 2))
        if len(lm) and not self.keys:
            raise InputError("the first key has no key before it to take landmarks to")
        new_id = next(_ids)
        pairs = dict(self.pair_landmarks)
        if len(lm):
            pairs[(self.ids[-1], new_id)] = np.array(lm, dtype=float)
        return KeyChain(keys=self.keys + (curve,), ids=self.ids + (new_id,),
                        pair_landmarks=pairs)._pruned()

    def removed(self, k: int) -> KeyChain:
        """The chain without key ``k`` (its pairs' landmarks go with it)."""
        self._check_key(k)
        return KeyChain(keys=self.keys[:k] + self.keys[k + 1:],
                        ids=self.ids[:k] + self.ids[k + 1:],
                        pair_landmarks=dict(self.pair_landmarks))._pruned()

    def moved(self, k: int, to: int) -> KeyChain:
        """The chain with key ``k`` moved to position ``to``."""
        self._check_key(k)
        self._check_key(to)
        keys, ids = list(self.keys), list(self.ids)
        keys.insert(to, keys.pop(k))
        ids.insert(to, ids.pop(k))
        return KeyChain(keys=tuple(keys), ids=tuple(ids),
                        pair_landmarks=dict(self.pair_landmarks))._pruned()

    def with_landmarks(self, k: int, landmarks) -> KeyChain:
        """The chain with pair ``k``'s (key ``k`` to ``k + 1``) landmarks replaced."""
        self._check_pair(k)
        lm = as_landmark_array(landmarks)
        a, b = self.ids[k], self.ids[k + 1]
        pairs = {key: v for key, v in self.pair_landmarks.items() if key not in ((a, b), (b, a))}
        if len(lm):
            pairs[(a, b)] = np.array(lm, dtype=float)
        return KeyChain(keys=self.keys, ids=self.ids, pair_landmarks=pairs)

    def replaced(self, k: int, curve: Curve) -> KeyChain:
        """The chain with key ``k``'s curve replaced (its landmarks kept)."""
        self._check_key(k)
        if not isinstance(curve, Curve) or curve.closed != self.keys[k].closed \
                or curve.dim != self.keys[k].dim:
            raise InputError("a key is replaced by a Curve of the same kind (open or closed, "
                             "dimension)")
        return KeyChain(keys=self.keys[:k] + (curve,) + self.keys[k + 1:], ids=self.ids,
                        pair_landmarks=dict(self.pair_landmarks))

    # -- projects --------------------------------------------------------------------------
    def to_project(self) -> ProjectChain | None:
        """The chain as a project keeps it (None when it has no keys)."""
        if not self.keys:
            return None
        return ProjectChain(keys=list(self.keys),
                            landmarks=[[(float(a), float(b)) for a, b in self.landmarks(k)]
                                       for k in range(len(self.keys) - 1)])

    @classmethod
    def from_project(cls, chain: ProjectChain | None) -> KeyChain:
        """A chain from a project's (empty for None)."""
        out = cls()
        if chain is None:
            return out
        for k, curve in enumerate(chain.keys):
            out = out.added(curve, chain.landmarks[k - 1] if k and chain.landmarks[k - 1]
                            else None)
        return out

    # -- solving ---------------------------------------------------------------------------
    def solve(self, *, key_times=None, cancel=None, **options):
        """:func:`~morph_app.core.chain.match_chain` through the keys with each pair's
        landmarks (at least two keys)."""
        from ...core.chain import match_chain

        if len(self.keys) < 2:
            raise InputError(f"a chain needs at least 2 keys, got {len(self.keys)}")
        return match_chain(list(self.keys), self.all_landmarks(), key_times=key_times,
                           cancel=cancel, **options)

    # -- helpers ---------------------------------------------------------------------------
    def _pruned(self) -> KeyChain:
        """Only the landmarks of pairs whose two keys are both in the chain."""
        present = set(self.ids)
        keep = {key: v for key, v in self.pair_landmarks.items()
                if key[0] in present and key[1] in present}
        return KeyChain(keys=self.keys, ids=self.ids, pair_landmarks=keep)

    def _check_key(self, k) -> None:
        if isinstance(k, bool) or not isinstance(k, int | np.integer) \
                or not 0 <= k < len(self.keys):
            raise InputError(f"key {k!r} is not one of 0..{len(self.keys) - 1}")

    def _check_pair(self, k) -> None:
        if isinstance(k, bool) or not isinstance(k, int | np.integer) \
                or not 0 <= k < len(self.keys) - 1:
            raise InputError(f"pair {k!r} is not one of 0..{len(self.keys) - 2} (key k to "
                             "key k + 1)")
