"""Skeletal motion (paper §4.2): BVH files, rotations, alignment, blends, contacts.

Qt-free. ``from morph_app import motion`` then e.g.
``motion.blend_motions(motion.read_bvh(a), motion.read_bvh(b), 0.5, "features")``.

Names load on first use (PEP 562), so ``morph-app motion --help`` and reading a BVH file
import neither the solver (numba) nor scipy.
"""

from __future__ import annotations

from .._lazy import LazyExports

_EXPORTS = {
    "skeleton": ("Joint", "Skeleton", "Motion", "strip_namespace"),
    "bvh": ("read_bvh", "parse_bvh", "write_bvh", "format_bvh"),
    "kinematics": ("Kinematics", "forward_kinematics"),
    "rotations": ("euler_to_quat", "quat_to_euler", "slerp", "quat_angle",
                  "hemisphere_continuous"),
    "pose": ("PoseTrack", "pose_track"),
    "rig": ("Leg", "Legs", "find_legs", "parse_feet_spec"),
    "representation": ("JointSpaceCurve", "to_joint_space", "from_joint_space",
                       "unwrap_degrees", "srv_geodesic"),
    "features": ("FeatureTimes", "detect_knee_crossings", "knee_signal", "feature_times"),
    "contacts": ("FootContact", "Contacts", "detect_contacts", "contact_fraction"),
    "metrics": ("angular_speed", "angular_acceleration", "max_angular_acceleration",
                "net_displacement", "pose_difference", "AccelerationReport",
                "acceleration_report"),
    "analysis": ("FootTrack", "GaitAnalysis", "analyze_gait", "foot_tracks"),
    "alignment": ("BlendMethod", "Alignment", "align_motions", "check_compatible",
                  "parse_feature_spec", "resolve_features"),
    "blend": ("BlendResult", "blend_motions"),
    "locking": ("lock_feet",),
    "walkgen": ("GeneratedWalk", "WalkParams", "WalkTruth", "generate_walk", "walk_skeleton"),
}
_WHERE = {name: f".{module}" for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_WHERE)


_LAZY = LazyExports(__name__, globals(), _WHERE)
__getattr__ = _LAZY.getattr
__dir__ = _LAZY.dir
