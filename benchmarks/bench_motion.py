"""Figs. 5–6 made quantitative: blend quality and solve time for the four methods.

For the bundled clip pairs (Fig. 5: two walks with different step counts, rhythm and a
delayed start; Fig. 6: walks over a low and a high obstacle) and each method, blends at
t = 0.1 … 0.9 are analysed: foot-strike alternation errors (one foot striking twice while
the other stands), foot sliding (mean horizontal ankle speed while a foot is in contact) and
the solve time (median of several runs). Prints a markdown table and saves the
foot-trajectory figures to ``benchmarks/out/``.

Run: ``python benchmarks/bench_motion.py``
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from morph_app.motion import align_motions, analyze_gait, blend_motions, foot_tracks  # noqa: E402
from morph_app.motion.bvh import read_bvh  # noqa: E402
from morph_app.motion.make_clips import FIG5, FIG6, clip_path  # noqa: E402

METHODS = ["linear", "elastic", "reparam", "features"]
TS = np.round(np.linspace(0.1, 0.9, 9), 2)
OUT = Path(__file__).resolve().parent / "out"
COLORS = {"L": "tab:blue", "R": "tab:orange"}


def measure(pair, repeats=5):
    a, b = (read_bvh(clip_path(n)) for n in pair)
    rows = []
    blends = {}
    for m in METHODS:
        secs = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            al = align_motions(a, b, m)
            secs.append(time.perf_counter() - t0)
        gaits = []
        for t in TS:
            res = blend_motions(a, b, float(t), alignment=al)
            gaits.append(analyze_gait(res.motion))
            if t == 0.5:
                blends[m] = res.motion
        mid = gaits[list(TS).index(0.5)]
        rows.append({
            "method": m,
            "errors_mid": mid.alternation_errors,
            "seq_mid": mid.sequence,
            "errors_sweep": sum(g.alternation_errors for g in gaits),
            "bad_blends": sum(g.alternation_errors > 0 for g in gaits),
            "sliding": float(np.mean([g.sliding for g in gaits])),
            "solve": statistics.median(secs),
        })
    return a, b, rows, blends


def table(title, a, b, rows) -> str:
    ga, gb = analyze_gait(a), analyze_gait(b)
    lines = [f"**{title}** — inputs: A {ga.sequence} ({a.n_frames} frames), "
             f"B {gb.sequence} ({b.n_frames} frames); input sliding "
             f"{ga.sliding:.1f} / {gb.sliding:.1f} cm/s", "",
             "| method | strikes at t=0.5 | alternation errors at t=0.5 | "
             "errors over t=0.1…0.9 (blends with any) | foot sliding (cm/s, mean) | "
             "solve (s, median) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['seq_mid']} | {r['errors_mid']} | "
                     f"{r['errors_sweep']} ({r['bad_blends']}/{len(TS)}) | "
                     f"{r['sliding']:.1f} | {r['solve']:.3f} |")
    return "\n".join(lines)


def figure(title, a, b, blends, path):
    panels = [("A (t = 0)", a), ("B (t = 1)", b)] + [(f"{m}, t = 0.5", blends[m])
                                                      for m in METHODS]
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True, sharey=True)
    for ax, (name, motion) in zip(axes.flat, panels, strict=True):
        tracks = foot_tracks(motion, floor="clip")
        gait = analyze_gait(motion)
        for foot, tr in tracks.items():
            ax.plot(tr.ankle[:, 2], tr.ankle[:, 1], color=COLORS[foot],
                    label="left foot" if foot == "L" else "right foot")
        for tsec, foot in gait.strikes:
            k = min(int(round(tsec / motion.frame_time)), motion.n_frames - 1)
            ax.plot(tracks[foot].ankle[k, 2], tracks[foot].ankle[k, 1], "v",
                    color=COLORS[foot], ms=5)
        ax.set_title(f"{name}: strikes {gait.sequence}, {gait.alternation_errors} "
                     f"alternation errors", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper left")
    for ax in axes[-1]:
        ax.set_xlabel("forward (cm)")
    for ax in axes[:, 0]:
        ax.set_ylabel("ankle height (cm)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    texts = []
    for title, pair, name in (("Fig. 5: walks with different step counts and a delay", FIG5,
                               "motion_fig5.png"),
                              ("Fig. 6: stepping over a low and a high obstacle", FIG6,
                               "motion_fig6.png")):
        a, b, rows, blends = measure(pair)
        texts.append(table(title, a, b, rows))
        figure(title, a, b, blends, OUT / name)
    print("\n\n".join(texts))
    print(f"\nfigures: {OUT / 'motion_fig5.png'}, {OUT / 'motion_fig6.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
