"""Build the bundled example projects (``*.morph.json``) deterministically.

Run ``python resources/examples/make_examples.py`` from anywhere; it rewrites the files
beside itself. Every shape is constructed from a few geometric parameters (no randomness),
resampled uniformly in arc length, and stored with its reference parameters, so the
landmarks ``(s0, s1)`` are reference parameters of the curves exactly as stored.

Examples
--------
- ``fig3-*``: the paper's Fig. 3, an open curve with three extrema against one with two,
  with no landmarks (``fig3-elastic``) and with three landmark sets (``fig3-merge-last``,
  ``fig3-first-to-middle``, ``fig3-first-and-last``).
- ``hands-*``: the paper's Fig. 4, two closed hand outlines (fingers together, fingers
  spread with the little finger bent), without landmarks, with the right fingertip
  landmarks and with wrong ones (thumb sent between index and middle finger).
- ``blob-seed-rotation``: a closed pair where the target is the source rotated by 70°,
  slightly deformed, and started 30 % of the way round (needs a seed shift and a rotation).
- ``glyphs-T-Y``: the letters T and Y as closed outlines, arm ends as landmarks; upright
  (rotation off): with the rotation search the purely elastic match turns the Y so that
  the arm ends land elsewhere, and the audit rightly calls the pairs contradictory.

Each description says what the landmark audit finds (tests/model/curves/test_example_verdicts.py
checks it): a flagged pair is named, "the right landmarks" are never flagged.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
N_POINTS = 200
FORMAT = "morph_app project"  # the tag morph_app.io.project writes
VERSION = 1


# -- curve helpers (no morph_app import: the generator stands alone) ----------------------
def resample_arclength(points: np.ndarray, n: int, closed: bool) -> np.ndarray:
    """``n`` points evenly spaced in arc length along the polyline ``points``."""
    pts = np.vstack([points, points[:1]]) if closed else points
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-12])
    pts = pts[keep]
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    s = np.arange(n) / (n if closed else n - 1) * cum[-1]
    return np.stack([np.interp(s, cum, pts[:, k]) for k in range(pts.shape[1])], axis=1)


def smooth_closed(points: np.ndarray, passes: int = 2) -> np.ndarray:
    """A few passes of (1/4, 1/2, 1/4) averaging on a closed polygon (rounds sharp joins)."""
    p = points.copy()
    for _ in range(passes):
        p = 0.25 * np.roll(p, 1, axis=0) + 0.5 * p + 0.25 * np.roll(p, -1, axis=0)
    return p


def arc(center, radius, a0, a1, n=24) -> np.ndarray:
    """Points on a circular arc from angle ``a0`` to ``a1`` (radians), endpoints included."""
    a = np.linspace(a0, a1, n)
    return np.stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)], axis=1)


def nearest_param(points: np.ndarray, closed: bool, p) -> float:
    """Reference parameter (uniform, DESIGN §2) of the stored point nearest to ``p``."""
    k = int(np.argmin(np.linalg.norm(points - np.asarray(p, dtype=float), axis=1)))
    return k / (len(points) if closed else len(points) - 1)


def curve_json(points: np.ndarray, closed: bool) -> dict:
    n = len(points)
    params = np.arange(n) / (n if closed else n - 1)
    return {
        "points": np.round(points, 6).tolist(),
        "closed": closed,
        "params": np.round(params, 12).tolist(),
    }


# -- Fig. 3: open curves --------------------------------------------------------------------
def fig3_curves():
    """Three extrema (max, min, max) against two (max, min), as in the paper's Fig. 3."""
    x = np.linspace(0.0, 1.0, 600)
    src = np.stack([x, 0.35 * np.sin(3 * np.pi * x) * np.sin(np.pi * x) ** 0.3], axis=1)
    tgt = np.stack([x, 0.35 * np.sin(2 * np.pi * x) * np.sin(np.pi * x) ** 0.3], axis=1)
    src = resample_arclength(src, N_POINTS, closed=False)
    tgt = resample_arclength(tgt, N_POINTS, closed=False)
    return src, tgt


def extrema_params(points: np.ndarray) -> list[float]:
    """Parameters of the interior local extrema of y along an open curve, in order."""
    y = points[:, 1]
    idx = [k for k in range(1, len(y) - 1)
           if (y[k] - y[k - 1]) * (y[k + 1] - y[k]) < 0]
    return [k / (len(points) - 1) for k in idx]


# -- Fig. 4: hands -------------------------------------------------------------------------
def finger(base, angle_deg, length, width, n_side=14):
    """A finger as a capsule: left side up, rounded tip, right side down.

    Returns the outline points (left side, tip, right side) and the tip point.
    """
    d = np.array([np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))])
    nrm = np.array([-d[1], d[0]])  # left of the direction
    r = width / 2.0
    base = np.asarray(base, dtype=float)
    tip_c = base + d * (length - r)
    u = np.linspace(0.0, 1.0, n_side)[:, None]
    left = base + r * nrm + u * (tip_c - base)
    a0 = np.arctan2(nrm[1], nrm[0])
    tip = arc(tip_c, r, a0, a0 - np.pi, n=20)
    right = (tip_c - r * nrm) + u * (base - tip_c)
    return np.vstack([left, tip[1:-1], right]), tip_c + r * d


def hand(pose: str):
    """A right hand (palm towards the viewer, thumb on the left) as a closed outline.

    ``pose="together"``: fingers straight and close. ``pose="spread"``: fingers fanned
    out, thumb further out, little finger bent. Returns (points, tips) with the five
    fingertips thumb..little.
    """
    if pose == "together":
        thumb = dict(base=(-0.52, -0.30), angle=128.0, length=0.72, width=0.26)
        fingers = [  # base x, base y, angle, length, width (index .. little)
            (-0.33, 0.32, 96.0, 0.92, 0.205),
            (-0.11, 0.36, 91.0, 1.02, 0.215),
            (0.11, 0.34, 86.0, 0.95, 0.205),
            (0.32, 0.26, 80.0, 0.74, 0.185),
        ]
    elif pose == "spread":
        thumb = dict(base=(-0.52, -0.38), angle=158.0, length=0.78, width=0.26)
        fingers = [
            (-0.33, 0.30, 118.0, 0.90, 0.205),
            (-0.11, 0.36, 97.0, 1.00, 0.215),
            (0.11, 0.33, 74.0, 0.93, 0.205),
            (0.32, 0.22, 38.0, 0.55, 0.185),  # little finger bent down and out
        ]
    else:
        raise ValueError(pose)
    parts = []
    tips = []
    # wrist, bottom left, up the left side of the palm to the thumb
    parts.append(np.array([[-0.40, -1.25], [-0.44, -0.95], [-0.50, -0.62]]))
    t_pts, t_tip = finger(thumb["base"], thumb["angle"], thumb["length"], thumb["width"])
    # the capsule's left side is the thumb's lower side: out along it, back along the top
    parts.append(t_pts)
    tips.append(t_tip)
    # crotch between thumb and index
    parts.append(np.array([[-0.43, 0.02]]))
    prev_right = None
    for bx, by, ang, length, width in fingers:
        f_pts, f_tip = finger((bx, by), ang, length, width)
        if prev_right is not None:
            # rounded valley between neighbouring fingers
            mid = 0.5 * (prev_right + f_pts[0])
            parts.append((mid + np.array([0.0, -0.035]))[None, :])
        parts.append(f_pts)
        tips.append(f_tip)
        prev_right = f_pts[-1]
    # down the right side of the palm to the wrist
    parts.append(np.array([[0.47, 0.05], [0.50, -0.45], [0.46, -0.90], [0.40, -1.25]]))
    outline = np.vstack(parts)
    # clockwise outline -> make it counter-clockwise (positive area), the usual orientation
    area = 0.5 * np.sum(outline[:, 0] * np.roll(outline[:, 1], -1)
                        - np.roll(outline[:, 0], -1) * outline[:, 1])
    if area < 0:
        outline = outline[::-1]
    dense = resample_arclength(outline, 1200, closed=True)
    dense = smooth_closed(dense, passes=6)
    # start the stored curve at the middle of the wrist edge
    pts = resample_arclength(dense, N_POINTS, closed=True)
    start = int(np.argmin(np.linalg.norm(pts - np.array([0.0, -1.25]), axis=1)))
    pts = np.roll(pts, -start, axis=0)
    return pts, [np.asarray(t) for t in tips]


# -- closed pair needing a seed shift and a rotation ---------------------------------------
def blob(deform: float) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, 800, endpoint=False)
    r = 1.0 + 0.30 * np.cos(3 * a) + 0.12 * np.sin(5 * a + 0.4) + deform * np.cos(2 * a + 1.0)
    return np.stack([r * np.cos(a) * 1.25, r * np.sin(a)], axis=1)


# -- glyphs --------------------------------------------------------------------------------
def letter_t() -> np.ndarray:
    return np.array([[-0.15, -1.0], [0.15, -1.0], [0.15, 0.62], [0.75, 0.62], [0.75, 1.0],
                     [-0.75, 1.0], [-0.75, 0.62], [-0.15, 0.62]])


def letter_y() -> np.ndarray:
    return np.array([[-0.15, -1.0], [0.15, -1.0], [0.15, 0.05], [0.80, 0.85], [0.55, 1.05],
                     [0.0, 0.38], [-0.55, 1.05], [-0.80, 0.85], [-0.15, 0.05]])


def glyph(poly: np.ndarray) -> np.ndarray:
    dense = resample_arclength(poly, 1600, closed=True)
    dense = smooth_closed(dense, passes=10)  # round the corners a little, like a font
    pts = resample_arclength(dense, N_POINTS, closed=True)
    start = int(np.argmin(np.linalg.norm(pts - np.array([0.0, -1.0]), axis=1)))
    return np.roll(pts, -start, axis=0)


# -- assembling projects -------------------------------------------------------------------
def project(name, description, src, tgt, closed, landmarks, **settings) -> dict:
    base = {
        "method": "dp",
        "lam": 0.0,
        "landmark_mode": "soft",
        "n_samples": 100 if closed else 200,
        "neighborhood": 7,
        "rotation": True if closed else None,
        "allow_reversal": False,
        "max_iter": 200,
        "tol": 1e-6,
    }
    base.update(settings)
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": name,
        "description": description,
        "source": curve_json(src, closed),
        "target": curve_json(tgt, closed),
        "landmarks": [[round(float(a), 9), round(float(b), 9)] for a, b in landmarks],
        "settings": base,
    }


def build() -> list[dict]:
    out = []
    src, tgt = fig3_curves()
    es, et = extrema_params(src), extrema_params(tgt)
    assert len(es) == 3 and len(et) == 2, (es, et)
    out.append(project(
        "fig3-elastic", "Fig. 3: three extrema vs two, purely elastic (no landmarks)",
        src, tgt, False, []))
    out.append(project(
        "fig3-merge-last",
        "Fig. 3: the last two extrema of the first curve sent to the last of the second; "
        "pair b, the merge, costs far more (the shapes resist it)",
        src, tgt, False, [(es[1], et[1]), (es[2], et[1] + 0.02)], lam=200.0))
    out.append(project(
        "fig3-first-to-middle",
        "Fig. 3: first extremum kept, middle extremum of the first sent to the second's last "
        "(as the elastic match does anyway: neither pair costs anything)",
        src, tgt, False, [(es[0], et[0]), (es[1], et[1])], lam=200.0))
    out.append(project(
        "fig3-first-and-last",
        "Fig. 3: first and last extrema paired with the second curve's two; the middle "
        "vanishes, so pair b costs far more",
        src, tgt, False, [(es[0], et[0]), (es[2], et[1])], lam=200.0))

    h1, tips1 = hand("together")
    h2, tips2 = hand("spread")
    s_tips1 = [nearest_param(h1, True, p) for p in tips1]
    s_tips2 = [nearest_param(h2, True, p) for p in tips2]
    out.append(project(
        "hands-elastic", "Fig. 4: two hand poses, purely elastic (no landmarks)",
        h1, h2, True, []))
    out.append(project(
        "hands-fingertips",
        "Fig. 4: two hand poses, index and ring fingertips matched (the right landmarks)",
        h1, h2, True, [(s_tips1[1], s_tips2[1]), (s_tips1[3], s_tips2[3])], lam=100.0))
    # wrong: thumb tip sent to the valley between index and middle finger, index to ring
    valley2 = 0.5 * (s_tips2[1] + s_tips2[2])
    out.append(project(
        "hands-wrong",
        "Fig. 4: wrong landmarks: the thumb sent between index and middle finger, index to "
        "ring (both contradict the shapes; pair b costs far more)",
        h1, h2, True, [(s_tips1[0], valley2), (s_tips1[1], s_tips2[3])], lam=100.0))

    a = blob(0.0)
    b = blob(0.12)
    ang = np.radians(70.0)
    rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    b = b @ rot.T * 0.8 + np.array([0.4, -0.2])
    src_b = resample_arclength(a, N_POINTS, closed=True)
    tgt_b = resample_arclength(b, N_POINTS, closed=True)
    tgt_b = np.roll(tgt_b, -int(0.3 * N_POINTS), axis=0)  # the seed moves 30 % round
    out.append(project(
        "blob-seed-rotation",
        "Closed pair: target rotated 70 degrees and started 30 % of the way round",
        src_b, tgt_b, True, []))

    t_pts = glyph(letter_t())
    y_pts = glyph(letter_y())
    t_ends = [(0.0, -1.0), (-0.75, 0.81), (0.75, 0.81)]
    y_ends = [(0.0, -1.0), (-0.675, 0.95), (0.675, 0.95)]
    lms = [(nearest_param(t_pts, True, p), nearest_param(y_pts, True, q))
           for p, q in zip(t_ends[1:], y_ends[1:], strict=True)]
    out.append(project(
        "glyphs-T-Y", "Glyphs: the letter T into the letter Y, upright (letters keep "
        "their orientation: rotation off), arm ends as landmarks (the right ones)",
        t_pts, y_pts, True, lms, lam=100.0, rotation=False))
    return out


def write(projects: list[dict], folder: Path = HERE) -> list[Path]:
    paths = []
    for proj in projects:
        path = folder / f"{proj['name']}.morph.json"
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(proj, indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, path)
        paths.append(path)
    return paths


if __name__ == "__main__":
    for p in write(build()):
        print(p.name)
