"""Letters and icons of several parts: outlines, holes and open strokes, paired and morphed.

Each drawing is an SVG file as a type designer or an icon artist would write it: one path
with ``fill-rule="evenodd"`` holding an outline and its holes, or several paths (a face: the
head with its eyes cut out, the mouth an open stroke). ``ma.io.load_shape`` reads every
subpath as a part; ``ma.match_shapes`` pairs the parts by elastic distance and placement
(the 8's file lists its lower hole first; the holes still pair upper with upper), and each
row shows the morph at five times, holes drawn as holes, each part in its pair's colour:

* B -> 8: outline to outline, hole to hole;
* 8 -> O: one hole too many: the upper hole closes up where it was;
* a smiling face -> a surprised one: the smile (an open stroke) becomes a frown, the eyes
  pair by place, and the surprised mouth (a new hole) grows from where it will be.

Run: ``python examples/letters.py`` (writes ``examples/figures/letters.png``; a folder given as
the first argument replaces `examples/figures`).
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

import morph_app as ma
from morph_app.io.shape_frames import render_shape_images

EVENODD = '<path fill="black" fill-rule="evenodd" d="{}"/>'
STROKE = '<path fill="none" stroke="black" stroke-width="4" d="{}"/>'

DRAWINGS = {
    "B": [EVENODD.format(
        "M 10 0 L 55 0 C 80 0 90 12 90 25 C 90 36 83 44 72 47 C 86 50 95 60 95 73 "
        "C 95 90 82 100 58 100 L 10 100 Z "
        "M 26 14 L 26 41 L 52 41 C 66 41 73 35 73 27 C 73 19 66 14 52 14 Z "
        "M 26 55 L 26 86 L 56 86 C 71 86 78 80 78 70 C 78 61 71 55 56 55 Z")],
    # the lower hole is written first
    "8": [EVENODD.format(
        "M 50 0 C 75 0 88 12 88 26 C 88 38 80 45 70 49 C 84 54 93 64 93 76 "
        "C 93 92 77 100 50 100 C 23 100 7 92 7 76 C 7 64 16 54 30 49 "
        "C 20 45 12 38 12 26 C 12 12 25 0 50 0 Z "
        "M 26 75 A 24 15 0 1 0 74 75 A 24 15 0 1 0 26 75 Z "
        "M 31 26 A 19 13 0 1 0 69 26 A 19 13 0 1 0 31 26 Z")],
    "O": [EVENODD.format(
        "M 50 0 C 78 0 95 22 95 50 C 95 78 78 100 50 100 C 22 100 5 78 5 50 "
        "C 5 22 22 0 50 0 Z "
        "M 50 16 C 33 16 24 30 24 50 C 24 70 33 84 50 84 C 67 84 76 70 76 50 "
        "C 76 30 67 16 50 16 Z")],
    "smile": [EVENODD.format(
        "M 50 0 A 50 50 0 1 0 50 100 A 50 50 0 1 0 50 0 Z "
        "M 28 35 A 7 9 0 1 0 42 35 A 7 9 0 1 0 28 35 Z "
        "M 58 35 A 7 9 0 1 0 72 35 A 7 9 0 1 0 58 35 Z"),
        STROKE.format("M 25 62 C 35 80 65 80 75 62")],
    # the eyes written right first; the mouth a round hole, the brows open strokes
    "surprised": [EVENODD.format(
        "M 50 0 A 50 50 0 1 0 50 100 A 50 50 0 1 0 50 0 Z "
        "M 58 33 A 8 11 0 1 0 74 33 A 8 11 0 1 0 58 33 Z "
        "M 26 33 A 8 11 0 1 0 42 33 A 8 11 0 1 0 26 33 Z "
        "M 42 72 A 8 10 0 1 0 58 72 A 8 10 0 1 0 42 72 Z"),
        STROKE.format("M 24 16 C 30 10 38 10 44 14")],
}
ROWS = [("B", "8"), ("8", "O"), ("smile", "surprised")]
N_SHAPES = 5
CELL = (200, 200)

folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent / "figures"
folder.mkdir(parents=True, exist_ok=True)
drawings = Path(tempfile.mkdtemp(prefix="letters-"))
files = {}
for name, paths in DRAWINGS.items():
    files[name] = drawings / f"{name}.svg"
    files[name].write_text('<svg xmlns="http://www.w3.org/2000/svg" viewBox="-5 -5 110 110">'
                           + "".join(paths) + "</svg>\n")

rows = []
for source, target in ROWS:
    src, tgt = ma.io.load_shape(files[source]), ma.io.load_shape(files[target])
    res = ma.match_shapes(src.parts, tgt.parts, n_samples=120)
    words = ", ".join(f"{i}->{j}" for i, j in res.pairs)
    print(f"{source:>6s} -> {target:<9s} {len(src)} and {len(tgt)} parts, pairs {words}, "
          f"energy {res.energy:.4f}")
    closed = [(src.parts[i] if i is not None else tgt.parts[j]).closed for i, j in res.pairs]
    frames = res.path(N_SHAPES)
    # one view box for the row's frames, side by side
    rows.append(np.hstack(render_shape_images(frames, closed=closed, size=CELL)))
for path in files.values():
    path.unlink()
drawings.rmdir()

out = folder / "letters.png"
Image.fromarray(np.vstack(rows)).save(out)
print(f"wrote {out}")
