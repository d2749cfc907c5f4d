"""The app's Qt-free layer: the document, edits, interactions, solve requests, Motion mode.

Nothing here imports Qt, pyqtgraph, superqt or :mod:`morph_app.gui` (an import-linter
contract says so), so every rule of the app is tested without a ``QApplication``. The
widgets in :mod:`morph_app.gui` observe these models and push edits on an undo stack.

Modules
-------
events       a minimal signal (:class:`Emitter`)
document     :class:`Document`: two curves, landmark pairs, solver options, the last result
edits        undoable changes of the document as values (:class:`Edit`)
mouse        interaction generators: drawing, placing and dragging landmarks, transforms
stroke       a drawn stroke as a curve (:func:`stroke_to_curve`)
crossing     which landmark pairs the core refuses as hard landmarks, and why
solve        solve requests, what a solve hands the views, the comparison cache
palette      colours shared by the views, the renderer and SVG export
anchor       where the in-betweens of a morph sit (centroid, first point, both ends)
labels       label placement that covers no marker and no other label
words        human words for settings and methods (Edit menu, status bar)
motion       Motion mode: two clips, feature times, blend settings, playhead, result
"""
