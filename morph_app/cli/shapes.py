"""``morph-app match`` for drawings of several parts and for keyframe chains.

``morph-app match b.svg 8.svg`` where a file holds several parts (subpaths or paths: an
outline and its holes, an icon's pieces) pairs the parts and morphs them all
(:func:`~morph_app.core.parts.match_shapes`); ``morph-app match a.svg b.svg c.svg ...``
morphs through every file in turn with one correspondence
(:func:`~morph_app.core.chain.match_chain`; files of several parts:
:func:`~morph_app.core.shape_chain.match_shape_chain`). Frames (``--frames``) draw every
part, holes as holes. ``cli.match.run_match`` hands over here when :func:`is_shape_match` says so.
"""

from __future__ import annotations

import sys

from ..core.errors import InputError

__all__ = ["is_shape_match", "run_shape_match"]


def is_shape_match(source: str, targets: list[str]) -> bool:
    """Whether the files call for a shape match: more than two, or an SVG of several parts."""
    if len(targets) > 1:
        return True
    from ..io.shape_files import load_shape

    return any(str(p).lower().endswith(".svg") and len(load_shape(p)) > 1
               for p in (source, *targets))


def _refuse_curve_only_options(args, landmarks) -> None:
    """Settings that name points of one curve pair have no meaning across parts or keys."""
    if landmarks:
        raise InputError("--landmark pairs one curve with another; shapes of several parts "
                         "and chains take landmarks in the library (ma.match_shapes, "
                         "ma.match_chain)")
    if args.audit:
        raise InputError("--audit needs one curve pair with landmarks")
    if args.lines:
        raise InputError("--lines draws one curve's correspondence; not for several parts")


def run_shape_match(args, landmarks, options, timing, check_outputs) -> int:
    """Load every file's parts, check the outputs, solve, report and export.

    ``check_outputs(args, inputs)`` is the match command's output check.
    """
    from ..core.curve import Curve
    from ..io.shape_files import load_shape
    from ..io.shape_frames import SHAPE_FORMATS

    _refuse_curve_only_options(args, landmarks)
    files = [args.source, *args.target]
    shapes = [load_shape(p) for p in files]
    several = any(len(s) > 1 for s in shapes)
    if args.frames and several and args.format.lower() not in SHAPE_FORMATS:
        raise InputError(f"--format {args.format}: a morph of several parts exports as "
                         f"{', '.join(SHAPE_FORMATS)}")
    check_outputs(args, inputs=files)
    parts = [[Curve(c.points, closed=True) if args.closed and not c.closed else c
              for c in s.parts] for s in shapes]

    if len(files) == 2:
        from ..core.parts import match_shapes

        res = match_shapes(parts[0], parts[1], options=options)
        closed = [(parts[0][i] if i is not None else parts[1][j]).closed for i, j in res.pairs]
        words = ", ".join(_pair_words(p) for p in res.pairs)
        line = f"{len(res.pairs)} pairs ({words}), energy {res.energy:.6g}"
    elif several:
        from ..core.shape_chain import match_shape_chain

        res = match_shape_chain(parts, options=options)
        closed = res.track_closed
        line = (f"chain of {len(files)} keys, {len(res.tracks)} part tracks, "
                f"energy {res.energy:.6g}")
    else:
        from ..core.chain import match_chain

        res = match_chain([p[0] for p in parts], options=options)
        closed = [res.keys[0].closed]
        line = f"chain of {len(files)} keys, energy {res.energy:.6g}"
    _report(args, res.as_dict(), line)
    if args.frames:
        schedule = timing.schedule(args.n_frames, args.fps)
        written = _export(args, res, closed, schedule.t, several)
        print(f"wrote {len(written)} file(s) to {args.frames}",
              file=sys.stderr if args.json == "-" else sys.stdout)
    return 0


def _pair_words(pair) -> str:
    i, j = pair
    if j is None:
        return f"{i} vanishes"
    if i is None:
        return f"{j} appears"
    return f"{i}->{j}"


def _report(args, summary: dict, line: str) -> None:
    from ..io.strict_json import strict_json_text

    if args.json == "-":
        sys.stdout.write(strict_json_text(summary))
        return
    if args.json:
        from ..io.atomic import atomic_write_text

        atomic_write_text(args.json, strict_json_text(summary))
    print(line)


def _export(args, res, closed, times, several: bool) -> list:
    frames = res.path_at(times)
    if several:
        from ..io.shape_frames import export_shapes

        return export_shapes(frames, args.frames, fmt=args.format, closed=closed,
                             fps=args.fps, size=args.size, transparent=args.transparent,
                             pingpong=args.pingpong, overwrite=args.overwrite, times=times)
    from ..gui.export import export_geodesic

    return export_geodesic(frames, args.frames, fmt=args.format, params=res.frame_params,
                           closed=closed[0], fps=args.fps, size=args.size,
                           transparent=args.transparent, pingpong=args.pingpong,
                           overwrite=args.overwrite, times=times, loop=args.loop)
