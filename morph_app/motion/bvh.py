"""Read and write BVH motion files (Biovision hierarchy, the CMU database's common form).

Our own reader rather than pybvh's (checked against pybvh 0.9): pybvh requires exactly
three rotation channels per joint and six on the root (no one-axis knees, no position
channels below the root), reorders root channels on read, writes six decimals and snaps
a frame time near 1/N to 1/N, and raises bare ``ValueError`` without the line number.
This reader keeps every channel in file order, any subset and order of the six channel
kinds per joint, End Sites, and the exact frame time, so read → write → read gives
identical values; every error names the line. The hierarchy
is parsed with an explicit stack (no recursion) and bounded (``MAX_DEPTH``,
``MAX_JOINTS``), and ``Frames:`` is checked against the rows before anything is allocated.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .skeleton import (
    POSITION_CHANNELS,
    ROTATION_CHANNELS,
    Joint,
    Motion,
    PositionChannels,
    Skeleton,
)

__all__ = ["read_bvh", "parse_bvh", "write_bvh", "format_bvh", "detect_position_channels"]

AUTO = "auto"  # parse_bvh's position_channels: read the convention off the data

_CHANNEL_NAMES = {c.lower(): c for c in ROTATION_CHANNELS + POSITION_CHANNELS}


class _Tokens:
    """Whitespace tokens of the HIERARCHY part, each with its 1-based line number."""

    def __init__(self, lines: list[str], where: str):
        self.items: list[tuple[str, int]] = []
        self.where = where
        self.motion_line = None
        for k, line in enumerate(lines, start=1):
            parts = line.replace("{", " { ").replace("}", " } ").split()
            if parts and parts[0].upper() == "MOTION":
                self.motion_line = k
                break
            self.items.extend((p, k) for p in parts)
        self.pos = 0

    def error(self, msg: str, line: int | None = None) -> InputError:
        if line is None:
            line = self.items[min(self.pos, len(self.items) - 1)][1] if self.items else 1
        return InputError(f"{self.where}, line {line}: {msg}")

    def peek(self) -> tuple[str, int] | None:
        return self.items[self.pos] if self.pos < len(self.items) else None

    def next(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            last = self.items[-1][1] if self.items else 1
            raise self.error(f"file ends inside the HIERARCHY, expected {what}", last)
        tok = self.items[self.pos]
        self.pos += 1
        return tok

    def expect(self, word: str) -> int:
        tok, line = self.next(repr(word))
        if tok.upper() != word.upper():
            raise self.error(f"expected {word!r}, found {tok!r}", line)
        return line

    def number(self, what: str) -> float:
        tok, line = self.next(what)
        try:
            value = float(tok)
        except ValueError:
            raise self.error(f"{what} must be a number, found {tok!r}", line) from None
        if not np.isfinite(value):
            raise self.error(f"{what} must be finite, found {tok!r}", line)
        return value

    def rest_of_line(self, line: int) -> list[str]:
        out = []
        while (p := self.peek()) is not None and p[1] == line and p[0] not in "{}":
            out.append(p[0])
            self.pos += 1
        return out


MAX_DEPTH = 256        # joints nested deeper than this are refused (real rigs: < 40)
MAX_JOINTS = 10_000    # the largest hand/face rigs have a few hundred
MAX_BVH_BYTES = 256 * 2**20  # hours of a full-body capture; an endless device is refused
MIN_FRAME_TIME = 1e-5  # 100 kHz; capture runs at 24-1000 Hz
MAX_FRAME_TIME = 60.0  # a frame a minute


def _parse_hierarchy(tk: _Tokens, root_line: int) -> list[dict]:
    """All joints below ``ROOT``, parents first, parsed with an explicit stack.

    Iterative rather than recursive, so a file of thousands of nested joints is a clean
    ``InputError`` (``MAX_DEPTH``) instead of Python's ``RecursionError``.
    """
    joints: list[dict] = []
    stack: list[int] = []  # indices of the open joints, innermost last

    def open_joint(line: int) -> None:
        if len(stack) >= MAX_DEPTH:
            raise tk.error(f"the hierarchy nests joints more than {MAX_DEPTH} deep", line)
        if len(joints) >= MAX_JOINTS:
            raise tk.error(f"the hierarchy has more than {MAX_JOINTS} joints", line)
        name_parts = tk.rest_of_line(line)
        if not name_parts:
            raise tk.error("a joint needs a name", line)
        name = " ".join(name_parts)
        tk.expect("{")
        joints.append({"name": name, "parent": stack[-1] if stack else -1, "offset": None,
                       "channels": None, "end_site": None, "line": line})
        stack.append(len(joints) - 1)

    open_joint(root_line)
    while stack:
        joint = joints[stack[-1]]
        name = joint["name"]
        tok, tline = tk.next(f"'}}' closing joint {name!r}")
        key = tok.upper()
        if key == "OFFSET":
            joint["offset"] = np.array([tk.number("OFFSET value") for _ in range(3)])
        elif key == "CHANNELS":
            joint["channels"] = _channels(tk, name)
        elif key == "JOINT":
            open_joint(tline)
        elif key == "END":
            tk.expect("Site")
            tk.expect("{")
            tk.expect("OFFSET")
            joint["end_site"] = np.array([tk.number("End Site OFFSET value") for _ in range(3)])
            tk.expect("}")
        elif key == "}":
            if joint["offset"] is None:
                raise tk.error(f"joint {name!r} has no OFFSET", joint["line"])
            if joint["channels"] is None:
                joint["channels"] = ()
            stack.pop()
        else:
            raise tk.error(f"unexpected {tok!r} inside joint {name!r}", tline)
    return joints


def _channels(tk: _Tokens, name: str) -> tuple[str, ...]:
    count_tok, cline = tk.next("the channel count")
    try:
        count = int(count_tok)
    except ValueError:
        raise tk.error(f"CHANNELS count must be an integer, found {count_tok!r}", cline) \
            from None
    if not 0 <= count <= 6:
        raise tk.error(f"CHANNELS count must be 0 to 6, found {count}", cline)
    chans = []
    for _ in range(count):
        ctok, cl = tk.next("a channel name")
        if ctok.lower() not in _CHANNEL_NAMES:
            raise tk.error(f"unknown channel {ctok!r} (expected e.g. Zrotation, Xposition)", cl)
        chans.append(_CHANNEL_NAMES[ctok.lower()])
    if len(set(chans)) != len(chans):
        raise tk.error(f"joint {name!r} lists a channel twice", cline)
    return tuple(chans)


def detect_position_channels(skeleton: Skeleton, channels: np.ndarray) -> PositionChannels:
    """How a file's position channels below the root are meant, read off its data.

    A rig that writes the local translation into a joint's position channels (6 channels
    on every joint: Bandai-Namco, MotionBuilder exports) has channel values near the
    joint's OFFSET; a rig that writes displacements has values near zero. Over all joints
    below the root with position channels, the median distance of the values to the
    OFFSET is compared with their median distance to zero; the nearer reading wins (ties,
    e.g. a zero OFFSET, read as translation).

    Parameters
    ----------
    skeleton : Skeleton
    channels : (F, C) array

    Returns
    -------
    PositionChannels
    """
    to_offset, to_zero = [], []
    for k, j in enumerate(skeleton.joints):
        if j.parent < 0:
            continue
        for c, name in enumerate(j.channels):
            if name in POSITION_CHANNELS:
                v = channels[:, skeleton.channel_start[k] + c]
                to_offset.append(np.abs(v - j.offset["XYZ".index(name[0])]))
                to_zero.append(np.abs(v))
    if not to_offset:
        return PositionChannels.TRANSLATION
    if np.median(np.concatenate(to_offset)) <= np.median(np.concatenate(to_zero)):
        return PositionChannels.TRANSLATION
    return PositionChannels.ADDED


def parse_bvh(text: str, where: str = "BVH", position_channels: str = AUTO) -> Motion:
    """Parse BVH text into a :class:`Motion`.

    Parameters
    ----------
    text : str
        The whole file.
    where : str
        How to name the source in error messages (a file name).
    position_channels : {"auto", "translation", "added"}
        How position channels below the root are read (:class:`.skeleton.PositionChannels`);
        ``"auto"`` (default) reads it off the data (:func:`detect_position_channels`).

    Raises
    ------
    InputError
        With the line number: a malformed hierarchy, a missing MOTION section, a truncated
        file (fewer rows than ``Frames:``), a row with the wrong number of values, a
        non-numeric value.
    """
    lines = text.splitlines()
    tk = _Tokens(lines, where)
    first = tk.peek()
    if first is None or first[0].upper() != "HIERARCHY":
        raise tk.error("a BVH file starts with HIERARCHY", first[1] if first else 1)
    tk.pos += 1
    root_line = tk.expect("ROOT")
    joints = _parse_hierarchy(tk, root_line)
    if (extra := tk.peek()) is not None:
        raise tk.error(f"unexpected {extra[0]!r} after the root joint (one ROOT per file)",
                       extra[1])
    if tk.motion_line is None:
        last = tk.items[-1][1] if tk.items else 1
        raise tk.error("the file is truncated: no MOTION section", last)
    skeleton = Skeleton(tuple(
        Joint(j["name"], j["parent"], j["offset"], j["channels"], j["end_site"]) for j in joints
    ))

    # MOTION: "Frames: N", "Frame Time: t", then one row per line.
    k = tk.motion_line  # index of the line after MOTION (0-based == 1-based MOTION line)
    header = {}
    for key in ("frames:", "frame time:"):
        while k < len(lines) and not lines[k].strip():
            k += 1
        if k >= len(lines):
            raise InputError(f"{where}, line {k}: the file is truncated: "
                             f"missing {key[:-1].title()}")
        line = lines[k].strip()
        if not line.lower().startswith(key):
            raise InputError(f"{where}, line {k + 1}: expected '{key[:-1].title()}:', "
                             f"found {line[:40]!r}")
        value = line[len(key):].strip()
        try:
            header[key] = float(value) if key == "frame time:" else int(value)
        except ValueError:
            raise InputError(f"{where}, line {k + 1}: {key[:-1].title()} must be a number, "
                             f"found {value!r}") from None
        k += 1
    n_frames, frame_time = header["frames:"], header["frame time:"]
    if n_frames < 1:
        raise InputError(f"{where}: Frames must be at least 1, found {n_frames}")
    if not (np.isfinite(frame_time) and MIN_FRAME_TIME <= frame_time <= MAX_FRAME_TIME):
        raise InputError(f"{where}: Frame Time must be between {MIN_FRAME_TIME:g} and "
                         f"{MAX_FRAME_TIME:g} seconds, found {frame_time:g}")

    n_ch = skeleton.n_channels
    # check the claim against the data before allocating: "Frames: 999999999999" over a
    # few rows is a truncated file, not a request for terabytes
    available = sum(1 for line in lines[k:] if line.strip())
    if available < n_frames:
        raise InputError(f"{where}, line {len(lines)}: the file is truncated: Frames says "
                         f"{n_frames}, but only {available} rows follow")
    data = np.empty((int(n_frames), n_ch))
    row = 0
    while row < n_frames:
        if k >= len(lines):
            raise InputError(f"{where}, line {k}: the file is truncated: Frames says "
                             f"{n_frames}, but only {row} rows follow")
        parts = lines[k].split()
        k += 1
        if not parts:
            continue
        if len(parts) != n_ch:
            raise InputError(f"{where}, line {k}: frame {row} has {len(parts)} values, "
                             f"the hierarchy declares {n_ch} channels")
        try:
            data[row] = [float(p) for p in parts]
        except ValueError:
            bad = next(p for p in parts if not _is_float(p))
            raise InputError(f"{where}, line {k}: non-numeric value {bad!r} in frame {row}") \
                from None
        if not np.all(np.isfinite(data[row])):
            raise InputError(f"{where}, line {k}: frame {row} has a NaN or infinite value")
        row += 1
    for rest in range(k, len(lines)):
        if lines[rest].strip():
            raise InputError(f"{where}, line {rest + 1}: more rows than the {n_frames} "
                             "that Frames declares")
    if position_channels == AUTO:
        convention = detect_position_channels(skeleton, data)
    else:
        try:
            convention = PositionChannels(position_channels)
        except ValueError:
            raise InputError(f"position_channels must be {AUTO!r} or one of "
                             f"{[c.value for c in PositionChannels]}, got "
                             f"{position_channels!r}") from None
    return Motion(Skeleton(skeleton.joints, convention), data, frame_time)


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def read_bvh(path: str | os.PathLike, position_channels: str = AUTO) -> Motion:
    """Read a BVH file (see :func:`parse_bvh`); unreadable files are an ``InputError``."""
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            raw = fh.read(MAX_BVH_BYTES + 1)
    except OSError as exc:
        raise InputError(f"cannot read {p}: {exc.strerror or exc}") from None
    if len(raw) > MAX_BVH_BYTES:
        raise InputError(f"{p}: larger than {MAX_BVH_BYTES // 2**20} MiB, too large for a "
                         "BVH clip")
    text = raw.decode("utf-8", errors="replace")
    return parse_bvh(text, where=p.name, position_channels=position_channels)


def _fmt(value: float, decimals: int | None) -> str:
    if decimals is None:
        s = repr(float(value))  # shortest text that reads back to the same float
        return "0" if s in ("0.0", "-0.0") else (s[:-2] if s.endswith(".0") else s)
    s = f"{value:.{decimals}f}"
    return "0" if float(s) == 0 else s


def format_bvh(motion: Motion, decimals: int | None = None) -> str:
    """BVH text for ``motion``.

    Parameters
    ----------
    decimals : int, optional
        Round values to this many decimals; by default write each value's shortest exact
        form, so reading the text back gives identical floats.
    """
    sk = motion.skeleton
    children: dict[int, list[int]] = {k: [] for k in range(len(sk.joints))}
    for k, j in enumerate(sk.joints):
        if j.parent >= 0:
            children[j.parent].append(k)
    out = ["HIERARCHY"]

    def vec(v):
        return " ".join(_fmt(x, decimals) for x in v)

    def emit(k: int, depth: int) -> None:
        j = sk.joints[k]
        pad = "\t" * depth
        out.append(f"{pad}{'ROOT' if j.parent < 0 else 'JOINT'} {j.name}")
        out.append(f"{pad}{{")
        out.append(f"{pad}\tOFFSET {vec(j.offset)}")
        out.append(f"{pad}\tCHANNELS {len(j.channels)}" + "".join(f" {c}" for c in j.channels))
        for c in children[k]:
            emit(c, depth + 1)
        if j.end_site is not None:
            out.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {vec(j.end_site)}",
                        f"{pad}\t}}"])
        out.append(f"{pad}}}")

    emit(0, 0)
    out += ["MOTION", f"Frames: {motion.n_frames}", f"Frame Time: {repr(motion.frame_time)}"]
    out.extend(" ".join(_fmt(x, decimals) for x in row) for row in motion.channels.tolist())
    return "\n".join(out) + "\n"


def write_bvh(path: str | os.PathLike, motion: Motion, decimals: int | None = None) -> None:
    """Write ``motion`` to ``path`` atomically (temporary file, then rename; a device or
    FIFO is written in place), errors as ``InputError``."""
    from ..io.atomic import atomic_write_text, os_errors

    text = format_bvh(motion, decimals)
    with os_errors(path):
        atomic_write_text(path, text)
