"""A procedural walk generator on a CMU-like skeleton, with its ground truth.

No motion database is reachable from here, so the bundled clips are made by this module.
The walk is built feet first, as animators block a walk: a step schedule places each foot
(planted while it stands, a swing arc when it steps, higher over an obstacle), the pelvis
glides forward over the feet (monotone cubic through the mid-feet at every heel strike) and
sinks where the legs could not reach (a smooth minimum), and two-bone inverse kinematics
turns hip and ankle positions into hip, knee and ankle angles. Inputs therefore have planted
feet without sliding, and the generator knows exactly when each foot strikes and when the
left knee passes the right one (from its own continuous-time knee positions, independent of
the BVH rows and the forward kinematics a detector reads).

Units are centimetres, Y is up, the character faces and walks along +Z, left is +X.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..core.errors import InputError
from .skeleton import Joint, Motion, Skeleton

__all__ = ["WalkParams", "Step", "WalkTruth", "GeneratedWalk", "walk_skeleton", "generate_walk",
           "THIGH", "SHIN", "ANKLE_HEIGHT"]

THIGH = 44.0          # hip to knee
SHIN = 42.0           # knee to ankle
ANKLE_HEIGHT = 8.0    # ankle above the ground with the foot flat
HIP_HALF_WIDTH = 9.0
HIP_DROP = 4.0        # hip joints below the Hips root
_ZYX = ("Zrotation", "Yrotation", "Xrotation")
_REACH = 0.985 * (THIGH + SHIN)


def walk_skeleton() -> Skeleton:
    """The generator's skeleton: CMU joint names, every joint ``Zrotation Yrotation Xrotation``.

    Hips (root, 6 channels); legs UpLeg/Leg/Foot/ToeBase; Spine/Spine1/Neck/Head;
    arms Shoulder/Arm/ForeArm/Hand, in a T-pose rest. 21 joints, 66 channels.
    """
    j: list[Joint] = []

    def add(name, parent, offset, end=None, channels=_ZYX):
        j.append(Joint(name, parent, np.array(offset, float), channels,
                       None if end is None else np.array(end, float)))
        return len(j) - 1

    hips = add("Hips", -1, [0, 0, 0],
               channels=("Xposition", "Yposition", "Zposition") + _ZYX)
    for side, sx in (("Left", 1.0), ("Right", -1.0)):
        up = add(f"{side}UpLeg", hips, [sx * HIP_HALF_WIDTH, -HIP_DROP, 0])
        leg = add(f"{side}Leg", up, [0, -THIGH, 0])
        foot = add(f"{side}Foot", leg, [0, -SHIN, 0])
        add(f"{side}ToeBase", foot, [0, -ANKLE_HEIGHT, 13.0], end=[0, 0, 5.0])
    spine = add("Spine", hips, [0, 6, 0])
    spine1 = add("Spine1", spine, [0, 14, 0])
    neck = add("Neck", spine1, [0, 18, 0])
    add("Head", neck, [0, 9, 0], end=[0, 12, 0])
    for side, sx in (("Left", 1.0), ("Right", -1.0)):
        sh = add(f"{side}Shoulder", spine1, [sx * 4, 15, 0])
        arm = add(f"{side}Arm", sh, [sx * 13, 0, 0])
        fore = add(f"{side}ForeArm", arm, [sx * 28, 0, 0])
        add(f"{side}Hand", fore, [sx * 25, 0, 0], end=[sx * 10, 0, 0])
    return Skeleton(tuple(j))


@dataclass(frozen=True)
class WalkParams:
    """What the generator makes.

    Attributes
    ----------
    n_steps : int
        Steps in all, the right foot first; the first is a half step from standing and
        the last closes the feet side by side. At least 2.
    cadence : float
        Steps per minute.
    step_length : float
        Distance between the feet at heel strike (cm).
    arm_swing : float
        Peak forward arm swing (degrees).
    delay : float
        Extra seconds standing still before the first step.
    lead_in, lead_out : float
        Seconds standing at the start (before ``delay``) and at the end.
    swing_height : float
        Peak lift of the ankle in a normal step (cm).
    obstacle_height : float
        Height of an obstacle to step over (cm); 0 for none.
    obstacle_step : int
        Index of the step whose foot goes over the obstacle first (the next step's foot
        follows); the obstacle sits midway between the feet before that step.
    rhythm : float
        Alternate step durations by ``1 ± rhythm`` (0: even; a limp-like beat otherwise).
    fps : float
        Frames per second.
    seed : int
        Seed for the idle sway (deterministic).
    """

    n_steps: int = 8
    cadence: float = 110.0
    step_length: float = 62.0
    arm_swing: float = 20.0
    delay: float = 0.0
    lead_in: float = 0.3
    lead_out: float = 0.5
    swing_height: float = 10.0
    obstacle_height: float = 0.0
    obstacle_step: int = 3
    rhythm: float = 0.0
    fps: float = 30.0
    seed: int = 0

    def validate(self) -> None:
        if self.n_steps < 2:
            raise InputError("a walk needs at least 2 steps")
        if not 30 <= self.cadence <= 200:
            raise InputError(f"cadence must be 30–200 steps per minute, got {self.cadence}")
        if not 5 <= self.step_length <= 1.6 * _REACH:
            raise InputError(f"step length must be 5–{1.6 * _REACH:.0f} cm")
        if self.obstacle_height < 0 or self.obstacle_height > 50:
            raise InputError("obstacle height must be 0–50 cm")
        if self.obstacle_height > 0 and not 1 <= self.obstacle_step < self.n_steps - 1:
            raise InputError("the obstacle step must leave a step before and after it")
        if not 0 <= self.rhythm < 0.5:
            raise InputError("rhythm must be in [0, 0.5)")
        if min(self.delay, self.lead_in, self.lead_out) < 0 or self.fps <= 0:
            raise InputError("delay, lead-in, lead-out must be >= 0 and fps > 0")


@dataclass(frozen=True)
class Step:
    """One step of the schedule: ``foot`` ("L"/"R") lifts at ``t0`` and lands at ``t1``."""

    foot: str
    t0: float
    t1: float
    z0: float
    z1: float
    height: float


@dataclass(frozen=True)
class WalkTruth:
    """What the generator knows about its walk.

    Attributes
    ----------
    steps : list of Step
    knee_crossings : (n,) array
        Seconds at which the left knee passes the right knee going forward (one per left
        step, except a closing step that only brings the feet together), from the
        continuous-time knee positions.
    strikes : list of (time, foot)
        Heel strikes in order.
    obstacle_z, obstacle_height : float
        Where the obstacle stands (NaN/0 without one).
    """

    steps: list[Step]
    knee_crossings: np.ndarray
    strikes: list[tuple[float, str]]
    obstacle_z: float = float("nan")
    obstacle_height: float = 0.0


@dataclass(frozen=True)
class GeneratedWalk:
    motion: Motion
    truth: WalkTruth
    params: WalkParams = field(repr=False)


def _schedule(p: WalkParams) -> tuple[list[Step], float, float]:
    period = 60.0 / p.cadence
    swing = 0.8 * period
    L = p.step_length
    # landing positions: R at L/2, L at 3L/2, ...; the last step closes beside the other foot
    land = [L / 2 + k * L for k in range(p.n_steps - 1)]
    land.append(land[-1])  # beside the foot that landed last
    start = {"R": 0.0, "L": 0.0}
    obstacle_z = float("nan")
    if p.obstacle_height > 0:
        k = p.obstacle_step
        prev = land[k - 1]
        obstacle_z = 0.5 * (prev + land[k])
    steps, t = [], p.lead_in + p.delay
    for k in range(p.n_steps):
        foot = "R" if k % 2 == 0 else "L"
        z0, z1 = start[foot], land[k]
        dur = swing * (1 + p.rhythm * (1 if k % 2 else -1))
        height = p.swing_height
        over = p.obstacle_height > 0 and z0 < obstacle_z < z1
        if over:
            height = p.obstacle_height + p.swing_height + 4.0
            dur *= 1.0 + 1.2 * p.obstacle_height / (THIGH + SHIN)
        steps.append(Step(foot, t, t + dur, z0, z1, height))
        start[foot] = z1
        t += dur + 0.2 * period * (1 + p.rhythm * (1 if k % 2 else -1))
    end = steps[-1].t1 + p.lead_out
    return steps, end, obstacle_z


def _smoothstep(u):
    return u * u * u * (10 - 15 * u + 6 * u * u)


def _foot_track(steps: list[Step], foot: str, t: np.ndarray):
    """Ankle height and forward position of one foot, (T,) arrays each."""
    z = np.zeros_like(t)
    y = np.full_like(t, ANKLE_HEIGHT)
    for s in steps:
        if s.foot != foot:
            continue
        z = np.where(t >= s.t1, s.z1, z)
        m = (t > s.t0) & (t < s.t1)
        u = (t[m] - s.t0) / (s.t1 - s.t0)
        z[m] = s.z0 + (s.z1 - s.z0) * _smoothstep(u)
        bump = np.sin(np.pi * u)
        # over an obstacle the arc rises early and stays high (flatter top)
        shape = 1 - (1 - bump) ** 2.5 if s.height > 20 else bump ** 1.5
        y[m] = ANKLE_HEIGHT + s.height * shape
    return y, z


def _soft_min(*arrays, tau=1.0):
    a = np.stack(arrays)
    m = a.min(axis=0)
    return m - tau * np.log(np.exp(-(a - m) / tau).sum(axis=0))


def _leg_ik(hip_y, hip_z, ank_y, ank_z):
    """Two-bone IK in the sagittal plane: thigh forward angle and knee flexion (radians)."""
    vy, vz = ank_y - hip_y, ank_z - hip_z
    d = np.clip(np.hypot(vy, vz), abs(THIGH - SHIN) + 1e-6, THIGH + SHIN - 1e-6)
    alpha = np.arctan2(vz, -vy)
    beta = np.arccos(np.clip((THIGH**2 + d**2 - SHIN**2) / (2 * THIGH * d), -1, 1))
    knee = np.pi - np.arccos(np.clip((THIGH**2 + SHIN**2 - d**2) / (2 * THIGH * SHIN), -1, 1))
    return alpha + beta, knee


def generate_walk(params: WalkParams | None = None, **kwargs) -> GeneratedWalk:
    """Make a walk (see :class:`WalkParams`; keyword arguments override its fields).

    Returns
    -------
    GeneratedWalk
        ``.motion`` (channels rounded to 1e-4, as written to BVH) and ``.truth``.
    """
    p = params or WalkParams()
    if kwargs:
        p = WalkParams(**{**p.__dict__, **kwargs})
    p.validate()
    steps, end, obstacle_z = _schedule(p)
    over = 20
    n_frames = int(np.floor(end * p.fps)) + 1
    t = np.arange((n_frames - 1) * over + 1) / (p.fps * over)
    rng = np.random.default_rng(p.seed)

    yl, zl = _foot_track(steps, "L", t)
    yr, zr = _foot_track(steps, "R", t)
    # pelvis forward: mid-feet at every heel strike, monotone cubic in between
    knots_t, knots_z = [0.0, steps[0].t0], [0.0, 0.0]
    pos = {"L": 0.0, "R": 0.0}
    for s in steps:
        pos[s.foot] = s.z1
        knots_t.append(s.t1)
        knots_z.append(0.5 * (pos["L"] + pos["R"]))
    knots_t.append(max(end, knots_t[-1] + 1e-3))
    knots_z.append(knots_z[-1])
    pelvis_z = PchipInterpolator(knots_t, knots_z)(t)
    # pelvis height: standing height, lowered smoothly wherever a leg would over-reach
    stand = HIP_DROP + ANKLE_HEIGHT + 0.97 * (THIGH + SHIN)
    sway = 0.25 * np.sin(2 * np.pi * 0.27 * t + rng.uniform(0, 6.28))

    def reach(ay, az):
        dz = np.minimum(np.abs(az - pelvis_z), 0.999 * _REACH)
        return ay + np.sqrt(_REACH**2 - dz**2) + HIP_DROP

    pelvis_y = _soft_min(stand + sway, reach(yl, zl), reach(yr, zr), tau=0.8)
    hip_y = pelvis_y - HIP_DROP
    thl, knl = _leg_ik(hip_y, pelvis_z, yl, zl)
    thr, knr = _leg_ik(hip_y, pelvis_z, yr, zr)

    # ground truth: left knee ahead of right knee (hips share z: no pelvis yaw)
    sig = THIGH * (np.sin(thl) - np.sin(thr))
    crossings = []
    for s in steps[:-1]:  # the closing step ends with the knees side by side: no passing
        if s.foot != "L":
            continue
        m = np.nonzero((t >= s.t0) & (t <= s.t1))[0]
        seg = sig[m]
        up = np.nonzero((seg[:-1] < 0) & (seg[1:] >= 0))[0]
        if len(up):
            k = m[up[-1]]
            crossings.append(t[k] + (t[k + 1] - t[k]) * sig[k] / (sig[k] - sig[k + 1]))

    ch = _channels(p, t, rng, pelvis_y, pelvis_z, thl, knl, thr, knr)
    frames = ch[::over]
    sk = walk_skeleton()
    motion = Motion(sk, np.round(frames, 4), 1.0 / p.fps)
    strikes = sorted((s.t1, s.foot) for s in steps)
    truth = WalkTruth(steps, np.array(crossings), strikes, obstacle_z,
                      float(p.obstacle_height))
    return GeneratedWalk(motion, truth, p)


def _channels(p, t, rng, pelvis_y, pelvis_z, thl, knl, thr, knr) -> np.ndarray:
    sk = walk_skeleton()
    ch = np.zeros((len(t), sk.n_channels))

    def setc(joint, name, values):
        k = sk.index(joint)
        ch[:, sk.channel_start[k] + sk.joints[k].channels.index(name)] = values

    setc("Hips", "Yposition", pelvis_y)
    setc("Hips", "Zposition", pelvis_z)
    for side, th, kn in (("Left", thl, knl), ("Right", thr, knr)):
        setc(f"{side}UpLeg", "Xrotation", -np.rad2deg(th))
        setc(f"{side}Leg", "Xrotation", np.rad2deg(kn))
        setc(f"{side}Foot", "Xrotation", np.rad2deg(th - kn))  # keeps the foot flat
    # arms swing against the legs; the elbow bends more on the forward swing
    diff = thr - thl
    peak = max(float(np.max(np.abs(diff))), 1e-9)
    swing = p.arm_swing * diff / peak
    breathe = np.sin(2 * np.pi * 0.25 * t + rng.uniform(0, 6.28))
    for side, sgn, sw in (("Left", 1.0, swing), ("Right", -1.0, -swing)):
        setc(f"{side}Arm", "Zrotation", -sgn * (76.0 + 0.6 * breathe))
        setc(f"{side}Arm", "Yrotation", -sgn * sw)
        setc(f"{side}ForeArm", "Yrotation", -sgn * (12.0 + 0.5 * np.maximum(sw, 0)))
    twist = 0.25 * p.arm_swing * diff / peak
    setc("Spine", "Xrotation", 3.0 + 0.4 * breathe)
    setc("Spine1", "Yrotation", twist)
    setc("Neck", "Xrotation", -2.0 + 0.3 * breathe)
    setc("Head", "Yrotation", -0.5 * twist)
    return ch
