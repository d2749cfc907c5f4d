"""Clustering a collection from its elastic distance matrix (issue 35).

``cluster(D, k, method=...)`` takes any ``(n, n)`` distance matrix (a
:class:`~morph_app.collections.labelled.DistanceMatrix` from ``distance_matrix`` keeps its
names) and returns a :class:`Clustering`: a label per item, the medoid of every cluster,
the total distance of the items to their medoids and the silhouette of every item.

Methods:

- ``"kmedoids"``: PAM (Kaufman & Rousseeuw, *Finding Groups in Data*, ch. 2): the greedy
  BUILD start, then SWAP: the swap of a medoid with a non-medoid that lowers the total
  distance most, until none does. The result is a local optimum for single swaps (no swap
  lowers the cost); fdasrvf clusters elastic shapes this way. Only the distances are
  needed, so it works with the (non-Euclidean) elastic distance as it is.
- ``"average"``, ``"complete"``, ``"single"``, ``"weighted"``: agglomerative clustering
  by :func:`scipy.cluster.hierarchy.linkage` on the condensed matrix, cut into ``k``
  clusters (``fcluster(..., "maxclust")``); the medoid of a cluster is its member with the
  least total distance to the others. (``ward``, ``centroid`` and ``median`` assume
  Euclidean distances and are not offered.)

(The module is ``clustering``, not ``cluster``: a submodule of that name would shadow the
function ``morph_app.collections.cluster`` once imported.)

Cluster numbers are canonical: cluster 0 holds item 0, cluster 1 the first item not in
cluster 0, and so on, so equal partitions give equal labels whatever the method.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..core.errors import InputError
from ..core.options import check_int, choose
from .labelled import check_distance_matrix, names_of

__all__ = ["ClusterMethod", "Clustering", "cluster", "pam", "silhouette", "medoid_of",
           "MAX_SWAPS"]

#: most PAM swap passes (each lowers the cost strictly, so this bound is never reached
#: on real data; it guards against rounding ping-pong)
MAX_SWAPS = 10_000


class ClusterMethod(StrEnum):
    """How :func:`cluster` groups the items."""

    KMEDOIDS = "kmedoids"
    AVERAGE = "average"
    COMPLETE = "complete"
    SINGLE = "single"
    WEIGHTED = "weighted"


@dataclass(frozen=True)
class Clustering:
    """``k`` clusters of a collection.

    Attributes
    ----------
    labels : (n,) int array
        Cluster of every item, ``0 … k − 1`` in order of first appearance.
    medoids : (k,) int array
        ``medoids[c]``: the item of cluster ``c`` with the least total distance to the
        other members.
    method : str
    cost : float
        Total distance of the items to the medoids of their clusters.
    silhouette : (n,) array
        ``(b − a) / max(a, b)`` per item: ``a`` its mean distance to its own cluster, ``b``
        to the nearest other cluster (0 for an item alone in its cluster).
    names : tuple of str or None
        Item names when ``D`` was a labelled :class:`DistanceMatrix`.
    linkage : (n − 1, 4) array or None
        SciPy's linkage matrix for the hierarchical methods (``dendrogram`` draws it).
    swaps : int
        PAM swaps made (0 for the hierarchical methods).
    """

    labels: np.ndarray
    medoids: np.ndarray
    method: str
    cost: float
    silhouette: np.ndarray = field(repr=False)
    names: tuple | None = field(default=None, repr=False)
    linkage: np.ndarray | None = field(default=None, repr=False)
    swaps: int = 0

    @property
    def k(self) -> int:
        return len(self.medoids)

    @property
    def sizes(self) -> np.ndarray:
        """``(k,)`` number of items in every cluster."""
        return np.bincount(self.labels, minlength=self.k)

    @property
    def mean_silhouette(self) -> float:
        """The average silhouette (higher is better separated; for choosing ``k``)."""
        return float(np.mean(self.silhouette))

    def members(self, c: int) -> np.ndarray:
        """Indices of the items of cluster ``c``."""
        c = check_int("cluster", c, 0, self.k - 1)
        return np.flatnonzero(self.labels == c)

    def member_names(self, c: int) -> list[str]:
        """Names of the items of cluster ``c`` (``"curve i"`` without a labelled matrix)."""
        names = self.names or tuple(f"curve {i}" for i in range(len(self.labels)))
        return [names[i] for i in self.members(c)]


def canonical_labels(labels) -> np.ndarray:
    """Renumber clusters ``0, 1, …`` in order of their first item."""
    labels = np.asarray(labels)
    _, first = np.unique(labels, return_index=True)
    order = labels[np.sort(first)]
    remap = {int(v): c for c, v in enumerate(order)}
    return np.array([remap[int(v)] for v in labels], dtype=int)


def medoid_of(D: np.ndarray, members: np.ndarray) -> int:
    """The member with the least total distance to the others (lowest index on ties)."""
    sub = D[np.ix_(members, members)]
    return int(members[int(np.argmin(sub.sum(axis=1)))])


def silhouette(D: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Silhouette of every item (Rousseeuw 1987) from a distance matrix, ``(n,)``."""
    labels = np.asarray(labels)
    n = len(labels)
    clusters = np.unique(labels)
    out = np.zeros(n)
    if len(clusters) < 2:
        return out
    # mean distance of every item to every cluster (itself left out of its own)
    sums = np.stack([D[:, labels == c].sum(axis=1) for c in clusters], axis=1)
    sizes = np.array([(labels == c).sum() for c in clusters], dtype=float)
    own = np.searchsorted(clusters, labels)
    own_size = sizes[own] - 1
    a = np.where(own_size > 0, sums[np.arange(n), own] / np.maximum(own_size, 1), 0.0)
    means = sums / sizes
    means[np.arange(n), own] = np.inf
    b = means.min(axis=1)
    denom = np.maximum(a, b)
    s = np.where(denom > 0, (b - a) / np.where(denom > 0, denom, 1.0), 0.0)
    out[:] = np.where(own_size > 0, s, 0.0)
    return out


def _nearest_two(D: np.ndarray, medoids: np.ndarray):
    """For every item: index (into ``medoids``) of its nearest medoid, that distance and
    the distance to the second nearest (inf when k = 1)."""
    dm = D[:, medoids]
    order = np.argsort(dm, axis=1, kind="stable")
    rows = np.arange(len(D))
    near = order[:, 0]
    d1 = dm[rows, near]
    d2 = dm[rows, order[:, 1]] if len(medoids) > 1 else np.full(len(D), np.inf)
    return near, d1, d2


def pam(D: np.ndarray, k: int) -> tuple[np.ndarray, int]:
    """Medoids of ``k`` clusters by PAM (BUILD, then SWAP to a local optimum).

    Parameters
    ----------
    D : (n, n) array
        A checked distance matrix.
    k : int
        ``1 ≤ k ≤ n``.

    Returns
    -------
    medoids : (k,) int array
        In the order BUILD and SWAP left them.
    swaps : int
        How many swaps SWAP made.
    """
    n = len(D)
    # BUILD: the item with the least total distance, then each time the item that lowers
    # the total distance to the nearest medoid most
    built = [int(np.argmin(D.sum(axis=1)))]
    nearest = D[:, built[0]].copy()
    while len(built) < k:
        gain = np.maximum(nearest[:, None] - D, 0.0).sum(axis=0)
        gain[built] = -np.inf
        best = int(np.argmax(gain))
        built.append(best)
        nearest = np.minimum(nearest, D[:, best])
    medoids = np.array(built, dtype=int)
    swaps = 0
    cost = float(D[:, medoids].min(axis=1).sum())
    scale = max(cost, 1e-300)
    while swaps < MAX_SWAPS:
        near, d1, d2 = _nearest_two(D, medoids)
        best_cost, best_swap = cost, None
        is_medoid = np.zeros(n, dtype=bool)
        is_medoid[medoids] = True
        for m in range(k):
            # each item's distance once medoid m is gone, then with candidate x added
            without = np.where(near == m, d2, d1)
            costs = np.minimum(D, without[:, None]).sum(axis=0)  # (n,) over candidates x
            costs[is_medoid] = np.inf
            x = int(np.argmin(costs))
            if costs[x] < best_cost - 1e-12 * scale:
                best_cost, best_swap = float(costs[x]), (m, x)
        if best_swap is None:
            break
        m, x = best_swap
        medoids[m] = x
        cost = best_cost
        swaps += 1
    return medoids, swaps


def cluster(D, k: int, method: str | ClusterMethod = "kmedoids") -> Clustering:
    """Group the items of a distance matrix into ``k`` clusters.

    Parameters
    ----------
    D : (n, n) array_like or DistanceMatrix
        Symmetric, zero diagonal, finite, non-negative (e.g. from
        :func:`~morph_app.collections.distance_matrix`, whose names the result keeps).
    k : int
        Number of clusters, ``1 ≤ k ≤ n``.
    method : {"kmedoids", "average", "complete", "single", "weighted"}
        PAM k-medoids, or SciPy's agglomerative linkage of that name cut into ``k``.

    Returns
    -------
    Clustering
        ``labels``, ``medoids``, ``cost``, ``silhouette`` (and ``linkage`` for the
        hierarchical methods).

    Raises
    ------
    InputError
        A matrix that is not a distance matrix, ``k`` out of range, an unknown method, or a
        hierarchy that cannot be cut into exactly ``k`` clusters (tied merge heights).

    Examples
    --------
    >>> import numpy as np
    >>> from morph_app.collections import cluster
    >>> x = np.array([0.0, 0.1, 0.2, 5.0, 5.1])
    >>> res = cluster(np.abs(x[:, None] - x[None]), 2)
    >>> res.labels.tolist(), res.medoids.tolist()
    ([0, 0, 0, 1, 1], [1, 3])
    """
    names = names_of(D)
    arr = check_distance_matrix(D)
    n = len(arr)
    if n == 0:
        raise InputError("cannot cluster an empty distance matrix")
    k = check_int("k", k, 1, n)
    method = choose(ClusterMethod, method, "clustering method")
    link = None
    swaps = 0
    if method is ClusterMethod.KMEDOIDS:
        medoids, swaps = pam(arr, k)
        near = np.argmin(arr[:, medoids], axis=1)
        near[medoids] = np.arange(k)  # a medoid belongs to its own cluster even on ties
        labels = canonical_labels(near)
    else:
        if n == 1:
            labels = np.zeros(1, dtype=int)
        else:
            from scipy.cluster.hierarchy import fcluster, linkage

            iu = np.triu_indices(n, 1)
            link = linkage(arr[iu], method=method.value)
            cut = fcluster(link, t=k, criterion="maxclust")
            labels = canonical_labels(cut)
            if labels.max() + 1 != k:
                raise InputError(f"the {method.value} hierarchy has no cut into exactly {k} "
                                 f"clusters (tied merge heights give {labels.max() + 1}); "
                                 "try another k or method='kmedoids'")
    medoids = np.array([medoid_of(arr, np.flatnonzero(labels == c)) for c in range(k)],
                       dtype=int)
    cost = float(arr[np.arange(n), medoids[labels]].sum())
    return Clustering(labels=labels, medoids=medoids, method=method.value, cost=cost,
                      silhouette=silhouette(arr, labels), names=names, linkage=link,
                      swaps=swaps)
