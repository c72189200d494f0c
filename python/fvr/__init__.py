"""fvr: Fourier volume rendering of numpy volumes.

Volumes are 3-D float32 or float64 arrays in [z, y, x] order (numpy's C order, as SimpleITK's
GetArrayFromImage gives them); spacing, origin and grid sizes are (x, y, z) as ITK reports
them; images are (H, W) arrays with row 0 the top row, stacks (V, H, W). Usage errors raise
ValueError, other failures RuntimeError. See docs/python.md.
"""

from ._fvr import (  # noqa: F401
    Ctf,
    PoseProjection,
    Projector,
    Spectrum,
    View,
    backproject,
    orbit_views,
    phantom,
    phase_flip,
    random_views,
    read_views,
    read_volume,
    reconstruct,
    views_from_json,
    views_to_json,
    write_views,
    write_volume,
)

__all__ = [
    "Ctf",
    "PoseProjection",
    "Projector",
    "Spectrum",
    "View",
    "backproject",
    "orbit_views",
    "phantom",
    "phase_flip",
    "random_views",
    "read_views",
    "read_volume",
    "reconstruct",
    "views_from_json",
    "views_to_json",
    "write_views",
    "write_volume",
]
