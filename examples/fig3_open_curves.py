"""Fig. 3: landmarks change how an open curve with three extrema morphs into one with two.

Each row is one landmark set from the bundled ``fig3-*`` examples: the geodesic (eq. 9) at
five times, coloured by parametrization, with the landmarks carried along. The top row is
purely elastic; in the others the landmark pairs decide which extrema merge.
Run: ``python examples/fig3_open_curves.py`` (writes ``examples/figures/fig3.png``;
  a folder given as the first argument replaces `examples/figures`).
"""

import sys
from pathlib import Path

import numpy as np
from PIL import Image

import morph_app as ma
from morph_app.examples import load_example
from morph_app.gui.render import render_frames

NAMES = ["fig3-elastic", "fig3-merge-last", "fig3-first-to-middle", "fig3-first-and-last"]
N_SHAPES = 5

rows = []
for name in NAMES:
    project = load_example(name)
    res = ma.match(project.source, project.target, landmarks=project.landmarks,
                   lam=float(project.settings.get("lam", 10.0)))
    print(f"{name:22s} energy {res.energy:.4f} (elastic {res.elastic_energy:.4f}, "
          f"landmark {res.landmark_energy:.4f}), {res.seconds * 1000:.0f} ms")
    frames = res.path(N_SHAPES)
    s0 = [s for s, _ in project.landmarks]
    images = render_frames(frames, params=res.frame_params, closed=False, landmark_params=s0,
                           size=(260, 200), overlay_source=False, overlay_target=False)
    rows.append(np.hstack(images))

# an output folder may be given (the test suite runs every example into a temporary one)
folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent / "figures"
out = folder / "fig3.png"
out.parent.mkdir(parents=True, exist_ok=True)
Image.fromarray(np.vstack(rows)).save(out)
print(f"wrote {out}")
