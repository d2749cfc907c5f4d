"""The app's Qt-free layer: the document, edits, interactions, solve requests, Motion mode.

Nothing here imports Qt, pyqtgraph, superqt or :mod:`morph_app.gui` (an import-linter
contract says so), so every rule of the app is tested without a ``QApplication``. The
widgets in :mod:`morph_app.gui` observe these models and push edits on an undo stack.

Modules
-------
events             a minimal signal (:class:`Emitter`)
palette            colours shared by the views, the renderer and SVG export
labels             label placement that covers no marker and no other label
words              human words for settings and methods (Edit menu, status bar)
recovery           which autosave to offer when a project is opened
solver_process     the warm solver processes every mode uses
curves.document    :class:`Document`: two curves, landmark pairs, solver options, the last result
curves.edits       undoable changes of the document as values (:class:`Edit`)
curves.mouse       interaction generators: drawing, placing and dragging landmarks, transforms
curves.stroke      a drawn stroke as a curve (:func:`stroke_to_curve`)
curves.crossing    which landmark pairs the core refuses as hard landmarks, and why
curves.solve       solve requests, what a solve hands the views, the comparison cache
curves.anchor      where the in-betweens of a morph sit (centroid, first point, both ends)
motion.state       Motion mode: two clips, feature times, blend settings, playhead, result
collection.state   Collection mode: a folder of shapes, its distance matrix, map and mean
"""
