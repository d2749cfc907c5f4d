"""The frames of a morph, not the matching's mathematics: their timing and their check.

:mod:`.timing` is the frame schedule (easing of the geodesic's time, held frames);
:mod:`.crossings` finds the self-crossings of a frame (the app's and the audit's warnings).
Above :mod:`morph_app.core`, below everything else (docs/design.md, "Layers").
"""
