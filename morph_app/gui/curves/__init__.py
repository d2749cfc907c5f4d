"""Curves mode: the canvas, the landmark list, the morph view, the warp plot, the solver panel.

And their controllers: when to solve, the solve worker, suggestions, the landmark audit, export.
"""
