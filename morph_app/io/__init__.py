"""Files in and out: curve formats, project files and the Qt-free export encoders.

Never imports Qt (an import-linter contract): the offscreen renderer lives in
``morph_app.gui.render`` and hands plain image arrays to the encoders here.
"""

from .curve_files import CURVE_SUFFIXES, load_curve, save_curve
from .encoders import (
    save_path_data,
    write_animated_svg,
    write_gif,
    write_lottie,
    write_mp4,
    write_png_sequence,
    write_svg_frames,
)
from .project import (
    FORMAT_VERSION,
    Project,
    ProjectChain,
    ProjectShapes,
    load_project,
    recovery_path,
    save_autosave,
    save_project,
)
from .shape_files import load_shape

__all__ = [
    "CURVE_SUFFIXES",
    "FORMAT_VERSION",
    "Project",
    "ProjectChain",
    "ProjectShapes",
    "load_curve",
    "load_project",
    "load_shape",
    "recovery_path",
    "save_curve",
    "save_path_data",
    "save_autosave",
    "save_project",
    "write_animated_svg",
    "write_gif",
    "write_lottie",
    "write_mp4",
    "write_png_sequence",
    "write_svg_frames",
]
