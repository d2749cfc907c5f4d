"""Collection mode's model: a folder of shapes, their growing distance matrix, its map,
a selection of two, the Karcher mean with its principal modes, and once the matrix is
complete the elastic depth of every shape (its outliers marked) and, when asked, clusters.

Qt-free, like the curves :class:`~morph_app.model.curves.document.Document`: the Collection
panel observes a :class:`CollectionModel` through its events and changes it through its
methods. Beside it: the shapes read from a folder (:mod:`.shapes`), the map's geometry
(:mod:`.map`) and the job bodies the app's worker runs (:mod:`.jobs`: ``run_distances``,
``run_mean``).

Distances follow ``ma.distance_matrix``'s default rule (``"one-way"``): for ``i < j``,
``D[i, j] = D[j, i] = match(curves[i], curves[j]).distance``, with the labels both curves
carry as landmarks. Pairs are solved row by row (row ``k`` = the pairs ``(i, k)``, ``i < k``),
so shapes join the map one at a time.

Progressive map, the stated rule: a shape is *placed* once its distances to every placed
shape before it are known (in row order: once its row is done); unknown entries are never
guessed. The map is the classical MDS of the placed shapes' matrix, turned and shifted
(never scaled) onto the previous map so the points do not jump or flip as shapes join.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...core.curve import Curve
from ...core.errors import InputError, InternalError
from ...core.options import SolveOptions
from ..events import Emitter
from .jobs import DistanceRequest, MeanOutput, MeanRequest, row_pairs
from .map import align_coords, classical_mds
from .shapes import COLLECTION_SAMPLES, Shape, collection_options, load_folder

if TYPE_CHECKING:  # the collections package loads numba: only where a job runs
    from ...collections.clustering import Clustering
    from ...collections.depth import ElasticDepth

__all__ = ["MODE_SIGMA", "MAX_CLUSTERS", "CLUSTER_METHODS", "ShapeView", "CollectionEvents",
           "CollectionModel"]

#: the mode slider runs from -MODE_SIGMA to +MODE_SIGMA standard deviations
MODE_SIGMA = 2.0
#: most clusters the map colours (one colour each)
MAX_CLUSTERS = 8
#: the clustering methods offered, as ``ma.cluster`` names them (the first is the default)
CLUSTER_METHODS = ("kmedoids", "average", "complete")


# -- what the views draw ----------------------------------------------------------------------
@dataclass(frozen=True)
class ShapeView:
    """The shape the mean view shows: the mean, or a shape along a mode.

    Attributes
    ----------
    curve : Curve
    labels : tuple of str
    landmarks : (L, d) array
        Points of ``curve`` at the mean's label parameters.
    caption : str
    """

    curve: Curve
    labels: tuple
    landmarks: np.ndarray
    caption: str


# -- the model ------------------------------------------------------------------------------
class CollectionEvents:
    """``loaded`` (folder), ``distances`` (entries added), ``map`` (coords changed),
    ``selection`` (tuple of indices), ``mean`` (MeanOutput or None), ``mode`` (ShapeView),
    ``groups`` (the model, after its depth or clusters changed)."""

    def __init__(self):
        self.groups = Emitter()
        self.loaded = Emitter()
        self.distances = Emitter()
        self.map = Emitter()
        self.selection = Emitter()
        self.mean = Emitter()
        self.mode = Emitter()


class CollectionModel:
    """The collection, its distance matrix as far as it is known, and what is shown.

    Attributes
    ----------
    shapes : list of Shape
    folder : Path or None
    options : SolveOptions
    distances : (n, n) array
        Known entries; NaN where a pair is not solved yet (the diagonal is 0).
    coords : (n, 2) array
        Map positions; NaN rows for shapes not placed yet.
    selection : tuple of int
        At most two shape indices, the newest last.
    result : MeanOutput or None
    mode, sigma : int, float
        The mode shown and how far along it (standard deviations).
    depth : ElasticDepth or None
        Every shape's elastic depth and the outliers, once the matrix is complete.
    clusters : Clustering or None
        The clusters the map is coloured by (``set_clusters``), once the matrix is complete.
    n_clusters : int
        Clusters asked for (0: none); ``cluster_method`` how.
    """

    def __init__(self):
        self.events = CollectionEvents()
        self.shapes: list[Shape] = []
        self.folder: Path | None = None
        self.options = SolveOptions(n_samples=COLLECTION_SAMPLES)
        self.distances = np.zeros((0, 0))
        self.coords = np.zeros((0, 2))
        self.selection: tuple[int, ...] = ()
        self.result: MeanOutput | None = None
        self.mode = 0
        self.sigma = 0.0
        self.depth: ElasticDepth | None = None
        self.clusters: Clustering | None = None
        self.n_clusters = 0
        self.cluster_method = CLUSTER_METHODS[0]

    # -- loading ----------------------------------------------------------------------
    def open_folder(self, folder, **settings) -> None:
        """Load ``folder``'s shapes (see :func:`load_folder`); the matrix starts empty."""
        shapes = load_folder(folder)
        self.set_shapes(shapes, folder=Path(folder), **settings)

    def set_shapes(self, shapes, folder: Path | None = None, **settings) -> None:
        """Replace the collection (at least two shapes); ``settings`` as for
        :func:`collection_options`."""
        shapes = list(shapes)
        if len(shapes) < 2:
            raise InputError(f"a collection needs at least two shapes, got {len(shapes)}")
        options = collection_options(shapes, **settings)
        n = len(shapes)
        self.shapes, self.folder, self.options = shapes, folder, options
        self.distances = np.full((n, n), np.nan)
        np.fill_diagonal(self.distances, 0.0)
        self.coords = np.full((n, 2), np.nan)
        self.selection = ()
        self.result = None
        self.mode, self.sigma = 0, 0.0
        self.depth, self.clusters = None, None
        self._place()
        self.events.loaded.emit(self.folder)
        self.events.map.emit(self.coords)
        self.events.selection.emit(self.selection)
        self.events.mean.emit(None)

    def __len__(self) -> int:
        return len(self.shapes)

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.shapes]

    # -- distances --------------------------------------------------------------------
    @property
    def n_pairs(self) -> int:
        n = len(self.shapes)
        return n * (n - 1) // 2

    @property
    def n_known(self) -> int:
        iu = np.triu_indices(len(self.shapes), 1)
        return int(np.isfinite(self.distances[iu]).sum())

    @property
    def complete(self) -> bool:
        return bool(self.shapes) and self.n_known == self.n_pairs

    def distance_request(self) -> DistanceRequest:
        """The pairs not solved yet, in row order."""
        todo = tuple(p for row in row_pairs(len(self.shapes)) for p in row
                     if not np.isfinite(self.distances[p]))
        return DistanceRequest(curves=self._items(),
                               labels=tuple(s.labels for s in self.shapes),
                               options=self.options, pairs=todo)

    @property
    def has_parts(self) -> bool:
        """Whether a shape has several parts (then every pair is a shape match)."""
        return any(s.several for s in self.shapes)

    def _items(self) -> tuple:
        if not self.has_parts:
            return tuple(s.curve for s in self.shapes)
        from ...collections.inputs import PartsItem

        return tuple(PartsItem(parts=s.parts or (s.curve,)) for s in self.shapes)

    def add_distances(self, items) -> None:
        """Enter solved pairs (:class:`PairDistance`); the map follows when shapes join."""
        items = list(items)
        n = len(self.shapes)
        for it in items:
            if not (0 <= it.i < it.j < n):
                raise InternalError(f"pair ({it.i}, {it.j}) is not of this collection "
                                    f"({n} shapes)")
            self.distances[it.i, it.j] = self.distances[it.j, it.i] = it.distance
        if items:
            self.events.distances.emit(self.n_known)
            if self._place():
                self.events.map.emit(self.coords)
            if self.complete and self.depth is None:
                self._analyse()

    # -- depth and clusters (from the complete matrix, in the calling thread: numpy only)
    def _analyse(self) -> None:
        from ...collections.depth import depth_from_distances

        if len(self.shapes) >= 3:
            self.depth = depth_from_distances(self.labelled_distances())
        self.clusters = self._clustering()
        self.events.groups.emit(self)

    def labelled_distances(self):
        """The complete matrix as a :class:`~morph_app.collections.DistanceMatrix` named
        by the files."""
        from ...collections.labelled import DistanceMatrix

        if not self.complete:
            raise InputError(f"the distances are not all known yet ({self.n_known} of "
                             f"{self.n_pairs})")
        return DistanceMatrix(self.distances, self.names)

    def _clustering(self):
        if self.n_clusters < 2 or not self.complete:
            return None
        from ...collections.clustering import cluster

        return cluster(self.labelled_distances(), min(self.n_clusters, len(self.shapes)),
                       method=self.cluster_method)

    def set_clusters(self, k: int, method: str | None = None) -> None:
        """Colour the map by ``k`` clusters (0 or 1: no clusters), computed once the matrix
        is complete (at once if it is).

        Raises
        ------
        InputError
            ``k`` outside ``0 … MAX_CLUSTERS``, an unknown method, or a hierarchy with no
            cut into ``k`` clusters (the clusters are then left off).
        """
        method = self.cluster_method if method is None else str(method)
        if method not in CLUSTER_METHODS:
            raise InputError(f"unknown clustering method {method!r}; choose one of "
                             f"{', '.join(CLUSTER_METHODS)}")
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or not (
                0 <= k <= MAX_CLUSTERS):
            raise InputError(f"the number of clusters must be a whole number in 0 … "
                             f"{MAX_CLUSTERS}, got {k!r}")
        self.n_clusters, self.cluster_method = int(k), method
        try:
            self.clusters = self._clustering()
        except InputError:
            self.clusters = None
            self.events.groups.emit(self)
            raise
        self.events.groups.emit(self)

    def duplicates(self) -> list[tuple[str, ...]]:
        """Names of shapes that are the same curve (their distances are 0), in groups."""
        from ...collections.inputs import as_collection, duplicate_groups

        if not self.shapes:
            return []
        coll = as_collection([s.curve for s in self.shapes], names=self.names, min_size=1)
        return duplicate_groups(coll)

    def outliers(self) -> list[int]:
        """Shapes flagged by their elastic depth (least deep first; empty until known)."""
        return [] if self.depth is None else [int(i) for i in self.depth.outliers]

    def placed(self) -> list[int]:
        """Shapes on the map: each has known distances to every placed shape before it."""
        out: list[int] = []
        for k in range(len(self.shapes)):
            if all(np.isfinite(self.distances[k, s]) for s in out):
                out.append(k)
            else:
                break  # in row order a later shape cannot be complete before this one
        return out

    def _place(self) -> bool:
        """Recompute the map from the placed shapes; True if it changed."""
        members = self.placed()
        placed_before = np.all(np.isfinite(self.coords), axis=1)
        if placed_before.sum() == len(members) and len(members) != 1:
            return False
        new = np.full_like(self.coords, np.nan)
        if len(members) == 1:
            new[members[0]] = 0.0
        elif members:
            sub = self.distances[np.ix_(members, members)]
            xy = classical_mds(sub).coords
            xy = align_coords(self.coords[members], xy)
            new[members] = xy
        changed = not np.array_equal(np.isfinite(new), np.isfinite(self.coords)) or (
            not np.allclose(np.nan_to_num(new), np.nan_to_num(self.coords)))
        self.coords = new
        return changed

    # -- selection --------------------------------------------------------------------
    def toggle(self, index: int) -> tuple[int, ...]:
        """Select shape ``index`` (the oldest of two is dropped) or deselect it."""
        if not 0 <= index < len(self.shapes):
            raise InputError(f"no shape {index}: the collection has {len(self.shapes)}")
        if index in self.selection:
            sel = tuple(i for i in self.selection if i != index)
        else:
            sel = (self.selection + (index,))[-2:]
        self.selection = sel
        self.events.selection.emit(sel)
        return sel

    def selected_pair(self) -> tuple[Shape, Shape]:
        """The two selected shapes, first picked first (source, target)."""
        if len(self.selection) != 2:
            raise InputError("pick two shapes on the map (click one, then another)")
        a, b = self.selection
        return self.shapes[a], self.shapes[b]

    # -- mean and modes ---------------------------------------------------------------
    def mean_request(self) -> MeanRequest:
        if not self.shapes:
            raise InputError("open a folder of shapes first")
        if self.has_parts:
            several = next(s.name for s in self.shapes if s.several)
            raise InputError(f"{several} is a shape of several parts: the map and the "
                             "distances hold, the mean and its modes are for single curves")
        return MeanRequest(curves=tuple(s.curve for s in self.shapes),
                           labels=tuple(s.labels for s in self.shapes), options=self.options)

    def set_result(self, result: MeanOutput | None) -> None:
        self.result = result
        self.mode = 0
        self.sigma = 0.0
        self.events.mean.emit(result)
        if result is not None:
            self.events.mode.emit(self.view())

    @property
    def n_modes(self) -> int:
        return 0 if self.result is None else len(self.result.modes.variances)

    def set_mode(self, mode: int, sigma: float | None = None) -> ShapeView:
        """Show ``sigma`` standard deviations (default: the current) along ``mode``."""
        if self.result is None:
            raise InputError("the mean is not computed yet")
        if not 0 <= int(mode) < self.n_modes:
            raise InputError(f"mode {mode} is not one of the {self.n_modes} modes")
        sigma = self.sigma if sigma is None else float(sigma)
        if not np.isfinite(sigma) or abs(sigma) > MODE_SIGMA:
            raise InputError(f"sigma must lie in [-{MODE_SIGMA:g}, {MODE_SIGMA:g}], "
                             f"got {sigma!r}")
        self.mode, self.sigma = int(mode), sigma
        view = self.view()
        self.events.mode.emit(view)
        return view

    def set_sigma(self, sigma: float) -> ShapeView:
        return self.set_mode(self.mode, sigma)

    def view(self) -> ShapeView:
        """The mean (``sigma`` = 0) or the shape ``sigma`` σ along ``mode``, landmarks on it."""
        if self.result is None:
            raise InputError("the mean is not computed yet")
        mean, modes = self.result.mean, self.result.modes
        if self.sigma == 0.0:
            curve = mean.mean
            caption = f"mean of {len(self.shapes)} shapes"
        else:
            curve = modes.along(self.mode, self.sigma)
            caption = (f"mode {self.mode + 1} ({100 * modes.explained[self.mode]:.0f}% of "
                       f"variance): {self.sigma:+.1f} σ")
        labels = tuple(sorted(mean.landmarks, key=lambda k: mean.landmarks[k]))
        params = [mean.landmarks[k] for k in labels]
        pts = curve.sample(params) if labels else np.zeros((0, curve.dim))
        return ShapeView(curve=curve, labels=labels, landmarks=pts, caption=caption)

    def explained(self) -> list[float]:
        return [] if self.result is None else [float(x) for x in
                                               self.result.modes.explained]
