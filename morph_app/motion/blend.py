"""Interpolating two motions at a blend weight t, on rotations (paper §4.2, on SO(3)).

An *alignment* φ (:mod:`.alignment`) pairs each instant s of clip A with φ(s) of clip B.
At every aligned pair the blend is the geodesic of SO(3) per joint, ``slerp(A(s), B(φ(s)),
t)`` — never a mix of Euler components, so 170° and −170° blend to 180°, not 0°, and Euler
flips near gimbal lock cannot reach the result. Because each pose depends only on the two
aligned poses (nothing is integrated), the blend cannot drift from inputs that agree.

The body's carrier (the root, or the hips below a static reference root:
:func:`.rig.find_carrier`) is blended as an animator would in MotionBuilder or Blender: its
*tilt* is
slerped like any joint; its *heading* and horizontal *root motion* are carried as the
per-step turn and displacement of each clip *in the character's own heading frame*,
interpolated and integrated on the output clock, so a blend walks as far as the inputs
walk (between them) and turns as they turn; the height is interpolated.

Durations interpolate: the aligned pair at s plays at ``τ(s) = (1 − t)(s − s₀)T_A +
t(φ(s) − φ(s₀))T_B``, resampled at the interpolated frame rate. The methods differ only in
φ: on rotations the pointwise geodesic is unique, so ``linear`` and ``elastic`` give the
same poses (the paper's difference between them was Euler components against SRV), and
``elastic`` additionally reports the elastic energy of its identity alignment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .alignment import (
    Alignment,
    BlendMethod,
    align_motions,
    check_compatible,
    parse_feature_spec,
    resolve_features,
)
from .contacts import Contacts, detect_contacts
from .pose import (
    PoseTrack,
    align_to,
    channels_from_pose,
    pose_track,
    root_rotation,
    sample_quats,
    sample_rows,
)
from .representation import srv_geodesic
from .rig import common_carrier
from .rotations import align_hemisphere, slerp
from .skeleton import Joint, Motion, Skeleton

__all__ = ["BlendMethod", "Alignment", "BlendResult", "align_motions", "blend_motions",
           "srv_geodesic", "check_compatible", "parse_feature_spec", "resolve_features"]


@dataclass(frozen=True, eq=False)
class BlendResult:
    """A blended motion and how it was made.

    Attributes
    ----------
    motion : Motion
        The blend, on a skeleton with interpolated bone offsets (A's joint names); writes
        back to BVH in each joint's own channel order.
    t : float
    alignment : Alignment
    grid_times : (n,) array
        τ at the alignment's grid: when the blended pose of grid point s plays (seconds).
    frames_a, frames_b : (F,) arrays
        For each output frame, the (fractional) frame of A and of B it blends (at A's and
        B's own frame rates; ``as_dict`` names them).
    contacts : Contacts or None
        Foot contacts detected on the blend (None where the rig's feet are not known).
    """

    motion: Motion
    t: float
    alignment: Alignment
    grid_times: np.ndarray
    frames_a: np.ndarray
    frames_b: np.ndarray
    contacts: Contacts | None = None

    @property
    def method(self) -> BlendMethod:
        return self.alignment.method

    def as_dict(self) -> dict:
        """JSON-ready summary: the time warp, feature times, contact intervals, energy."""
        m = self.motion
        out = {"method": self.method.value, "t": self.t, "frames": m.n_frames,
               "frame_time": m.frame_time, "fps": 1.0 / m.frame_time, "duration": m.duration,
               "energy": self.alignment.energy, "alignment": self.alignment.as_dict(),
               "output_frames": {"frames_a": self.frames_a.tolist(),
                                 "frames_b": self.frames_b.tolist()}}
        if self.contacts is not None:
            out["contacts"] = {side: [list(iv) for iv in ivs]
                               for side, ivs in self.contacts.intervals().items()}
            out["contact_fraction"] = self.contacts.fraction
        return out


def _blend_skeleton(a: Skeleton, b: Skeleton, t: float) -> Skeleton:
    def mix(x, y):
        return None if x is None or y is None else (1 - t) * x + t * y

    return a.with_joints(tuple(
        Joint(ja.name, ja.parent, mix(ja.offset, jb.offset), ja.channels,
              mix(ja.end_site, jb.end_site) if ja.end_site is not None else None)
        for ja, jb in zip(a.joints, b.joints, strict=True)))


def _fine_frames(al: Alignment) -> tuple[np.ndarray, np.ndarray]:
    """Fractional frames (x_a, x_b) fine enough for both clips: the alignment grid, every
    frame of A in the overlap and, where φ is steep, the preimage of every frame of B."""
    ga, gb = al.frames_a(), al.frames_b()
    a_frames = np.arange(np.ceil(ga[0] - 1e-9), np.floor(ga[-1] + 1e-9) + 1)
    keep = np.concatenate([[True], np.diff(gb) > 0])
    b_frames = np.arange(np.ceil(gb[0] - 1e-9), np.floor(gb[-1] + 1e-9) + 1)
    pre_b = np.interp(b_frames, gb[keep], ga[keep])
    xa = np.unique(np.concatenate([ga, a_frames, pre_b]))
    xa = xa[np.concatenate([[True], np.diff(xa) > 1e-9])]
    xa[0], xa[-1] = ga[0], ga[-1]
    return xa, np.interp(xa, ga, gb)


def _extend(values: np.ndarray, x: np.ndarray, n: int, cyclic: bool) -> np.ndarray:
    """``values`` (F, ...) at fractional frames ``x``; for a loop of ``n`` frames, values
    that accumulate (heading, horizontal position) continue by one period's change per
    lap, as the loop played back to back would."""
    if not cyclic:
        return sample_rows(values, x)
    base = sample_rows(values[:n], x, cyclic=True)
    # per-lap change: the closing duplicate frame if present, else extrapolated
    drift = values[n] - values[0] if len(values) > n else \
        (values[n - 1] - values[0]) * n / max(n - 1, 1)
    laps = np.floor(np.asarray(x, float) / n).reshape((-1,) + (1,) * (values.ndim - 1))
    return base + laps * drift


def _rotate_xz(v: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(N, 2) ground-plane vectors (x, z) turned by ``heading`` about the up axis."""
    c, s = np.cos(heading), np.sin(heading)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], axis=1)


@dataclass(frozen=True)
class _RootMotion:
    heading: np.ndarray   # (N,) radians
    position: np.ndarray  # (N, 3)


def _blend_root(ta: PoseTrack, tb: PoseTrack, xa, xb, t: float, al: Alignment
                ) -> _RootMotion:
    """Heading and root position on the fine grid, blended in the heading frame."""
    na, nb = al.frames
    cyc = al.cyclic
    ha = _extend(ta.heading, xa, na, cyc)
    hb = _extend(tb.heading, xb, nb, cyc)
    pa = _extend(ta.root_position, xa, na, cyc)
    pb = _extend(tb.root_position, xb, nb, cyc)
    hb0 = hb[0] + 2 * np.pi * np.round((ha[0] - hb[0]) / (2 * np.pi))
    # each clip's step, seen from the character: turn and displacement in its own frame
    la = _rotate_xz(np.diff(pa[:, [0, 2]], axis=0), -0.5 * (ha[1:] + ha[:-1]))
    lb = _rotate_xz(np.diff(pb[:, [0, 2]], axis=0), -0.5 * (hb[1:] + hb[:-1]))
    heading = ((1 - t) * ha[0] + t * hb0) + np.concatenate(
        [[0.0], np.cumsum((1 - t) * np.diff(ha) + t * np.diff(hb))])
    steps = _rotate_xz((1 - t) * la + t * lb, 0.5 * (heading[1:] + heading[:-1]))
    start = (1 - t) * pa[0, [0, 2]] + t * pb[0, [0, 2]]
    xz = start + np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)])
    pos = np.stack([xz[:, 0], (1 - t) * pa[:, 1] + t * pb[:, 1], xz[:, 1]], axis=1)
    return _RootMotion(heading, pos)


def blend_motions(a: Motion, b: Motion, t: float = 0.5, method: BlendMethod | str = "features",
                  features="auto", *, alignment: Alignment | None = None, feet=None,
                  lock_feet: bool = False, frame_time: float | None = None,
                  **align_kwargs) -> BlendResult:
    """Interpolate two motions at blend weight ``t`` (0 gives ``a``, 1 gives ``b``).

    Parameters
    ----------
    a, b : Motion
        Same rig (joint names compared without namespace prefixes).
    t : float
        Blend weight in [0, 1].
    method : BlendMethod or str
        ``linear``, ``elastic``, ``reparam`` or ``features``.
    features : "auto", "T,T:T,T" or (times_a, times_b)
        Feature times (seconds) for the ``features`` method.
    alignment : Alignment, optional
        Reuse an alignment from :func:`align_motions` (e.g. while a slider moves t).
    feet : (left, right) or "LEFT,RIGHT", optional
        Ankle joints, for rigs whose feet are not recognised by name.
    lock_feet : bool
        Hold each foot the blend plants (its own contacts) still on the ground, by
        two-bone IK of the leg (:mod:`.locking`).
    frame_time : float, optional
        Seconds per output frame; default clip A's (a 30 fps and a 24 fps clip blend to
        30 fps). The blend's duration interpolates whatever the rate.
    **align_kwargs
        ``lam``, ``landmark_mode``, ``n_samples``, ``neighborhood``, ``cancel``,
        ``free_ends``, ``min_overlap``, ``cyclic`` (see :func:`align_motions`).

    Returns
    -------
    BlendResult
    """
    if not (np.isfinite(t) and 0.0 <= t <= 1.0):
        raise InputError(f"blend weight t must be in [0, 1], got {t}")
    check_compatible(a, b)
    frame_time = a.frame_time if frame_time is None else float(frame_time)
    if not (np.isfinite(frame_time) and 1e-4 <= frame_time <= 10.0):
        raise InputError(f"the output frame time must be in [0.0001, 10] s, got {frame_time}")
    if alignment is None:
        alignment = align_motions(a, b, method, features, feet=feet, **align_kwargs)
    al = alignment
    cyc = al.cyclic
    carrier = common_carrier(a, b, feet)
    ta, tb = pose_track(a, carrier), pose_track(b, carrier)
    frame = (ta if t <= 0.5 else tb).carrier
    na, nb = al.frames
    xa, xb = _fine_frames(al)

    # joints: the geodesic of SO(3) between the aligned poses
    qa = sample_quats(ta.rotations[:na] if cyc else ta.rotations, xa, cyc)
    qb_track = align_to(tb.rotations, ta.rotations)
    qb = sample_quats(qb_track[:nb] if cyc else qb_track, xb, cyc)
    rot = slerp(qa, qb, t)
    tilt_a = sample_quats(ta.tilt[:na] if cyc else ta.tilt, xa, cyc)
    tilt_b = align_hemisphere(sample_quats(tb.tilt[:nb] if cyc else tb.tilt, xb, cyc), tilt_a)
    root = _blend_root(ta, tb, xa, xb, t, al)
    rot[:, carrier] = frame.local_rotation(root_rotation(root.heading, slerp(tilt_a, tilt_b, t)))
    rows = (1 - t) * sample_rows(a.channels[:na] if cyc else a.channels, xa, cyc) \
        + t * sample_rows(b.channels[:nb] if cyc else b.channels, xb, cyc)

    # the output clock: durations interpolate, to the nearest whole frame at the output
    # rate, which is kept exactly (the last frame shows the last aligned pose; a loop's
    # period is played at most half a frame faster or slower)
    tau = (1 - t) * (xa - xa[0]) * a.frame_time + t * (xb - xb[0]) * b.frame_time
    tau = np.maximum.accumulate(tau) + 1e-12 * np.arange(len(tau))
    if cyc:
        n_steps = max(1, int(round(tau[-1] / frame_time)))
        u = np.arange(n_steps) * (tau[-1] / n_steps)
    else:
        u = np.arange(int(round(tau[-1] / frame_time)) + 1) * frame_time
    idx = np.interp(np.minimum(u, tau[-1]), tau, np.arange(len(tau)))
    rot_out = sample_quats(rot, idx)
    pos_out = sample_rows(root.position, idx)
    rows_out = sample_rows(rows, idx)

    skeleton = _blend_skeleton(a.skeleton, b.skeleton, t)
    ref_motion, ref_x = (a, xa[0]) if t <= 0.5 else (b, xb[0])
    ref_row = ref_motion.channels[int(round(ref_x)) % ref_motion.n_frames]
    channels = channels_from_pose(skeleton, rot_out, pos_out, rows_out, reference=ref_row,
                                  carrier=frame)
    motion = Motion(skeleton, channels, frame_time)
    frames_a = np.interp(idx, np.arange(len(xa)), xa)
    frames_b = np.interp(idx, np.arange(len(xb)), xb)
    if lock_feet:
        from .locking import lock_feet as _lock

        # the feet the blend itself plants (low and slow), so that none of them slides
        motion = _lock(motion, detect_contacts(motion, feet=feet), feet=feet)
    try:
        contacts = detect_contacts(motion, feet=feet) if motion.n_frames >= 2 else None
    except InputError:
        contacts = None  # a rig without recognisable feet blends fine; it has no report
    grid_times = np.interp(al.frames_a(), xa, tau)
    return BlendResult(motion, float(t), al, grid_times, frames_a, frames_b, contacts)

