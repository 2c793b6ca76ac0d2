"""The scene camera -> a POV-Ray camera with explicit vectors (reference mapping section 1.4).

POV-Ray's ray through film point (x0, y0) is ``direction + x0 right + y0 up``
(perspective) or starts at ``location + x0 right + y0 up`` along ``direction``
(orthographic): exactly `tracer.scene.Camera`'s formula, with no handedness of
its own (handedness only enters through ``look_at``/``angle``/defaults, which
are never written). The film offsets go into ``direction`` (perspective) or
``location`` (orthographic); with offsets POV-Ray prints a harmless "camera
vectors are not perpendicular" warning.
"""

from __future__ import annotations

from pov_export.literals import vec
from pov_export.names import comment
from tracer.scene import ORTHOGRAPHIC, Camera


def camera_sdl(camera: Camera) -> str:
    right = camera.right * camera.h_aperture
    up = camera.up * camera.v_aperture
    head = f"// camera {comment(camera.name)}"
    if camera.projection == ORTHOGRAPHIC:
        location = camera.eye + camera.right * camera.h_offset + camera.up * camera.v_offset
        return (f"{head}\ncamera {{ orthographic location {vec(location)} direction {vec(camera.forward)}\n"
                f"  right {vec(right)} up {vec(up)} }}")
    direction = camera.forward * camera.focal_length + camera.right * camera.h_offset + camera.up * camera.v_offset
    return (f"{head}\ncamera {{ perspective location {vec(camera.eye)} direction {vec(direction)}\n"
            f"  right {vec(right)} up {vec(up)} }}")


def camera_warnings(camera: Camera) -> list[str]:
    if camera.f_stop > 0 and camera.focus_distance > 0:
        return [f"{camera.name}: depth of field (f-stop {camera.f_stop}) is not exported to POV-Ray "
                f"(its focal blur is stochastic); the POV-Ray camera is a pinhole"]
    return []
