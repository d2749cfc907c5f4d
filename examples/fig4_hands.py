"""Fig. 4: two hand poses, purely elastic, with the right and with the wrong fingertips.

Closed curves: the seed (start point) and rotation are searched, the geodesic is computed by
path straightening, and colours show the parametrization carried along. The wrong landmarks
(the thumb sent between two fingers) make a finger grow out of the palm, as in the paper.
Run: ``python examples/fig4_hands.py`` (writes ``examples/figures/fig4.png``;
  a folder given as the first argument replaces `examples/figures`).
"""

import sys
from pathlib import Path

import numpy as np
from PIL import Image

import morph_app as ma
from morph_app.examples import load_example
from morph_app.gui.render import render_frames

NAMES = ["hands-elastic", "hands-fingertips", "hands-wrong"]
N_SHAPES = 6

rows = []
for name in NAMES:
    project = load_example(name)
    res = ma.match(project.source, project.target, landmarks=project.landmarks,
                   lam=float(project.settings.get("lam", 100.0)),
                   n_samples=int(project.settings.get("n_samples", 200)))
    print(f"{name:17s} energy {res.energy:.4f} (elastic {res.elastic_energy:.4f}, landmark "
          f"{res.landmark_energy:.4f}), distance {res.distance:.4f}, "
          f"{res.seconds * 1000:.0f} ms")
    frames = res.path(N_SHAPES)
    s0 = [s for s, _ in project.landmarks]
    images = render_frames(frames, params=res.frame_params, closed=True, landmark_params=s0,
                           size=(220, 240), overlay_source=False, overlay_target=False,
                           line_width=2.5)
    rows.append(np.hstack(images))

# an output folder may be given (the test suite runs every example into a temporary one)
folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent / "figures"
out = folder / "fig4.png"
out.parent.mkdir(parents=True, exist_ok=True)
Image.fromarray(np.vstack(rows)).save(out)
print(f"wrote {out}")
