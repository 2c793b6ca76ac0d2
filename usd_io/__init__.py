"""USD stage -> tracer scene. Knows USD; knows nothing of kernels or POV-Ray.

`load_scene(path, ...)` returns a `Conversion` (the frozen `tracer.scene.Scene`,
the warnings, the time code read, the camera used) or raises `UsdLoadError`.
What each USD prim and attribute becomes is tabled in docs/usd_mapping.md.
"""

from usd_io.convert import Conversion, load_scene
from usd_io.report import UsdLoadError

__all__ = ["Conversion", "UsdLoadError", "load_scene"]
