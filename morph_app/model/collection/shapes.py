"""Collection mode's shapes: a folder read (through :mod:`morph_app.io.collection_files`)
into :class:`Shape` values, the labels two of them share, and the collection's solver
settings (Qt-free).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...core.curve import Curve
from ...core.errors import InputError
from ...core.options import SolveOptions
from ...io.collection_files import LANDMARKS_FILE

__all__ = ["COLLECTION_SAMPLES", "LANDMARK_LAM", "LANDMARKS_FILE", "Shape", "load_folder",
           "shared_landmarks", "collection_options"]

#: grid size of the collection's matches: n² / 2 pairs must finish while the user watches
COLLECTION_SAMPLES = 64
#: landmark weight when the folder has landmarks (as ``morph-app distances --landmarks``)
LANDMARK_LAM = 10.0


# -- loading ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Shape:
    """One member of the collection.

    Attributes
    ----------
    name : str
        The file name (what the map and messages call it).
    path : Path or None
        Where it was read from (None for shapes made in code).
    curve : Curve
        The shape's curve; for a shape of several parts, its first part (the outline).
    labels : dict
        Label → reference parameter of ``curve`` (possibly empty).
    parts : tuple of Curve
        Every part of a shape of several parts (a multi-part SVG); empty for a curve.
    """

    name: str
    path: Path | None
    curve: Curve
    labels: dict = field(default_factory=dict)
    parts: tuple = ()

    @property
    def several(self) -> bool:
        """Whether the shape has several parts."""
        return len(self.parts) > 1


def load_folder(folder) -> list[Shape]:
    """The curve files of ``folder`` (by name), with ``landmarks.json`` if it has one.

    Raises
    ------
    InputError
        Not a folder, fewer than two curve files, a file that does not read, mixed open
        and closed curves or dimensions, bad landmarks — naming the file.
    """
    from ...collections.inputs import as_collection
    from ...io import CURVE_SUFFIXES
    from ...io.collection_files import folder_files, load_item, read_landmarks

    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder")
    files = folder_files(folder, skip=(LANDMARKS_FILE,))
    if len(files) < 2:
        raise InputError(f"{folder}: a collection needs at least two curve files "
                         f"({', '.join(CURVE_SUFFIXES)}), found {len(files)}")
    items = []
    for f in files:
        try:
            items.append(load_item(f))
        except InputError as exc:
            raise InputError(f"{f.name}: {exc}") from None
    names = [f.name for f in files]
    lm_file = folder / LANDMARKS_FILE
    labels = (read_landmarks(lm_file, files, member="a shape of this folder")
              if lm_file.is_file() else [{} for _ in files])
    # one validation with the library's words (mixed kinds, dimensions, label ranges)
    coll = as_collection(items, landmarks=labels, min_size=2, names=names,
                         what=f"collection {folder.name}", allow_parts=True)
    if coll.parts:  # shapes of several parts: every pair by match_shapes
        return [Shape(name=n, path=f, curve=c.parts[0], parts=tuple(c.parts))
                for n, f, c in zip(names, files, coll.curves, strict=True)]
    return [Shape(name=n, path=f, curve=c, labels=dict(lab))
            for n, f, c, lab in zip(names, files, coll.curves, coll.labels, strict=True)]


def shared_landmarks(source: Shape, target: Shape) -> np.ndarray:
    """``(L, 2)`` pairs ``(s_source, s_target)`` of the labels both shapes carry, by
    ``s_source`` (what the distance of the pair used)."""
    from ...collections.inputs import pair_landmarks

    return pair_landmarks(source.labels, target.labels)


def collection_options(shapes, **settings) -> SolveOptions:
    """The collection's solver settings: ``COLLECTION_SAMPLES``, λ = 10 with landmarks.

    ``settings`` (any of :class:`SolveOptions`) override the defaults.
    """
    has_labels = any(s.labels for s in shapes)
    base = {"n_samples": COLLECTION_SAMPLES, "lam": LANDMARK_LAM if has_labels else 0.0}
    base.update(settings)
    return SolveOptions.from_mapping(base, strict=True)
