"""Skeletal motion (paper §4.2): BVH files, kinematics, joint-space curves, blends.

Qt-free; imports ``morph_app.core``. ``from morph_app import motion`` then e.g.
``motion.blend_motions(motion.read_bvh(a), motion.read_bvh(b), 0.5, "features")``.
"""

from .analysis import FootTrack, GaitAnalysis, analyze_gait, foot_tracks
from .blend import (
    Alignment,
    BlendMethod,
    BlendResult,
    align_motions,
    blend_motions,
    check_compatible,
    parse_feature_spec,
    resolve_features,
    srv_geodesic,
)
from .bvh import format_bvh, parse_bvh, read_bvh, write_bvh
from .features import FeatureTimes, detect_knee_crossings, knee_signal
from .kinematics import Kinematics, forward_kinematics
from .representation import JointSpaceCurve, from_joint_space, to_joint_space, unwrap_degrees
from .skeleton import Joint, Motion, Skeleton
from .walkgen import GeneratedWalk, WalkParams, WalkTruth, generate_walk, walk_skeleton

__all__ = [
    "Joint", "Skeleton", "Motion",
    "read_bvh", "parse_bvh", "write_bvh", "format_bvh",
    "Kinematics", "forward_kinematics",
    "JointSpaceCurve", "to_joint_space", "from_joint_space", "unwrap_degrees",
    "FeatureTimes", "detect_knee_crossings", "knee_signal",
    "FootTrack", "GaitAnalysis", "analyze_gait", "foot_tracks",
    "BlendMethod", "Alignment", "BlendResult", "align_motions", "blend_motions",
    "check_compatible", "parse_feature_spec", "resolve_features", "srv_geodesic",
    "WalkParams", "WalkTruth", "GeneratedWalk", "generate_walk", "walk_skeleton",
]
