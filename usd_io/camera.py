"""UsdGeom.Camera -> tracer.scene.Camera, and the choice of camera when none is named.

The camera looks down its -Z axis with +Y up (whatever the stage's upAxis).
Its world transform gives the eye and the basis; a transform with scale or
shear is reduced to a rotation with Gf.Matrix4d.Orthonormalize, as Gf.Frustum
does (a non-uniform scale or shear is warned), so the basis is unit length and
the film window keeps its authored aperture/focal ratio. Lens and filmback are in tenths of a
scene unit (Gf.Camera's units), for orthographic cameras too; the window is
conformed to the image aspect with the expandAperture policy (or the RenderSettings'
aspectRatioConformPolicy the caller passes), offsets unscaled.

Depth of field: fStop and focusDistance are read at the frame's time code (so
animated values work); fStop <= 0 or focusDistance <= 0 means a pinhole (a negative
value is warned, naming the camera: 0 is how USD says "no depth of field", below 0 is a mistake). The
stage's RenderSettings prim (`usd_io.render_settings.settings_prim`, passed in
by the caller) turns it off with `disableDepthOfField` (f_stop becomes 0, noted).

Choice: a named camera must exist and be a Camera (else `UsdLoadError` listing
the stage's cameras); with none named, the stage's only camera, else the first
camera in traversal order (warned), else a default camera framing the stage's
bounds as usdview's free camera does (warned): `framing_camera`.
"""

from __future__ import annotations

import math

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdRender

from tracer import scene as S
from tracer.camera import conform_aperture
from usd_io.report import Report, UsdLoadError, stage_file
from usd_io.stage_cache import StageCache, fact, reuse
from usd_io.values import finite_number
from usd_io.xforms import Transforms, to_column, to_row

CONFORM_POLICY = "expandAperture"
DEFAULT_CAMERA_NAME = "<default camera>"
# usdview's free camera (usdviewq/viewSettingsDataModel.py, freeCamera.py, stageView.py): a 60 degree
# vertical field of view on a square window, and "frame all" fits the bounds with frameFit 1.1.
FREE_CAMERA_FOV = 60.0   # degrees, vertical
FRAME_FIT = 1.1          # the window is this much larger than the bounds' projection


def stage_cameras(stage: Usd.Stage) -> list[Usd.Prim]:
    """Every Camera prim of the stage, in traversal order."""
    return [prim for prim in stage.Traverse() if prim.IsA(UsdGeom.Camera)]


def choose_camera(stage: Usd.Stage, requested: str | None, time: Usd.TimeCode, transforms: Transforms,
                  width: int, height: int, bounds: Gf.Range3d, report: Report,
                  conform: str = CONFORM_POLICY, settings: Usd.Prim | None = None,
                  cache: StageCache | None = None) -> tuple[S.Camera, str | None]:
    """The scene camera and its prim path (None for the default framing camera); `conform` is the
    aspectRatioConformPolicy (UsdRender) fitting the film window to the image; `settings` the stage's
    RenderSettings prim (its disableDepthOfField). With a `usd_io.stage_cache.StageCache`, a camera
    prim that cannot change with time (`fixed_camera`) is converted once."""
    cameras = fact(cache, "cameras", lambda: stage_cameras(stage))
    listed = ", ".join(str(c.GetPath()) for c in cameras) or "none"
    if requested is not None:
        prim = stage.GetPrimAtPath(requested) if Sdf.Path.IsValidPathString(requested) else None
        if not prim or not Sdf.Path(requested).IsAbsolutePath():
            raise UsdLoadError(f"camera {requested} does not exist (the stage's cameras: {listed})",
                               file=stage_file(stage))
        if not prim.IsA(UsdGeom.Camera):
            raise UsdLoadError(f"camera {requested} is a {prim.GetTypeName() or 'typeless prim'}, not a Camera "
                               f"(the stage's cameras: {listed})", file=stage_file(stage))
    elif cameras:
        prim = cameras[0]
        if len(cameras) > 1:
            report.warn(f"{len(cameras)} cameras in the stage and none chosen: using the first in traversal "
                        f"order, {prim.GetPath()} (the others: "
                        f"{', '.join(str(c.GetPath()) for c in cameras[1:])})")
    else:
        try:
            camera = framing_camera(bounds, UsdGeom.GetStageUpAxis(stage), width, height, conform)
        except UsdLoadError as exc:
            raise UsdLoadError(exc.problem, file=stage_file(stage)) from None
        report.warn(f"no camera in the stage: using usdview's free camera framing the bounds (from "
                    f"{'-Y' if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z else '+Z'}, "
                    f"{FREE_CAMERA_FOV:g} degree field of view, frame fit {FRAME_FIT:g})")
        return camera, None

    def make(recording):
        return usd_camera(prim, time, transforms, width, height, recording, conform, settings, cache)
    key = ("camera", str(prim.GetPath()), width, height, conform, str(settings.GetPath()) if settings else None)
    return reuse(cache, key, prim, report, make,
                 keep=lambda _: cache.transform_fixed(prim) and fixed_settings(settings)), str(prim.GetPath())


def fixed_settings(settings: Usd.Prim | None) -> bool:
    """Whether the RenderSettings' disableDepthOfField (the one input of a camera outside it) cannot vary."""
    dof = UsdRender.Settings(settings).GetDisableDepthOfFieldAttr() if settings is not None else None
    return not (dof and dof.ValueMightBeTimeVarying())


def usd_camera(prim: Usd.Prim, time: Usd.TimeCode, transforms: Transforms, width: int, height: int,
               report: Report, conform: str = CONFORM_POLICY, settings: Usd.Prim | None = None,
               cache: StageCache | None = None) -> S.Camera:
    """The scene camera for a UsdGeom.Camera prim, its window conformed to width x height; depth of field
    off if the RenderSettings prim `settings` sets disableDepthOfField. With a `cache`, the lens of a
    camera whose attributes other than its transform cannot vary is read once (`lens`)."""
    world = transforms.world(prim)
    rotation = _camera_rotation(prim, world, report)
    key = ("lens", str(prim.GetPath()), width, height, conform, str(settings.GetPath()) if settings else None)
    lens = reuse(cache, key, prim, report, lambda recording: _lens(prim, time, width, height, recording, conform,
                                                                    settings),
                 keep=lambda _: fixed_settings(settings), but_transform=True)
    return S.Camera(eye=world[:3, 3], right=rotation[:, 0], up=rotation[:, 1], forward=-rotation[:, 2], **lens,
                    name=str(prim.GetPath()))


def _lens(prim: Usd.Prim, time: Usd.TimeCode, width: int, height: int, report: Report, conform: str,
          settings: Usd.Prim | None) -> dict:
    """The camera's projection, film window (conformed to width x height) and depth of field, as
    `tracer.scene.Camera` keywords: what its attributes other than the transform give."""
    cam = UsdGeom.Camera(prim)
    values = {}
    for key, attr in (("focal", cam.GetFocalLengthAttr()), ("h", cam.GetHorizontalApertureAttr()),
                      ("v", cam.GetVerticalApertureAttr()), ("h_off", cam.GetHorizontalApertureOffsetAttr()),
                      ("v_off", cam.GetVerticalApertureOffsetAttr()), ("f_stop", cam.GetFStopAttr()),
                      ("focus", cam.GetFocusDistanceAttr())):
        values[key] = finite_number(prim, attr, time)
    orthographic = cam.GetProjectionAttr().Get(time) == UsdGeom.Tokens.orthographic
    if values["h"] <= 0 or values["v"] <= 0 or (values["focal"] <= 0 and not orthographic):
        raise UsdLoadError.at(prim, "focalLength and the apertures must be positive")
    for key, attr in (("f_stop", "fStop"), ("focus", "focusDistance")):
        if values[key] < 0:
            report.note(f"negative camera {attr}: depth of field off (a pinhole camera)", str(prim.GetPath()),
                        noun="camera")
    if cam.ComputeLinearExposureScale(time) != 1.0:
        report.note("camera exposure is not applied (the image is not scaled)", str(prim.GetPath()))
    if values["f_stop"] > 0 and values["focus"] > 0:
        if settings is not None and UsdRender.Settings(settings).GetDisableDepthOfFieldAttr().Get(time):
            values["f_stop"] = 0.0
            report.note(f"depth of field turned off by {settings.GetPath()} disableDepthOfField",
                        str(prim.GetPath()), noun="camera")
    unit = Gf.Camera.APERTURE_UNIT
    h, v = conform_aperture(values["h"] * unit, values["v"] * unit, width / height, conform)
    return dict(projection=S.ORTHOGRAPHIC if orthographic else S.PERSPECTIVE,
                focal_length=values["focal"] * Gf.Camera.FOCAL_LENGTH_UNIT, h_aperture=h, v_aperture=v,
                h_offset=values["h_off"] * unit, v_offset=values["v_off"] * unit,
                f_stop=values["f_stop"], focus_distance=values["focus"])


def _camera_rotation(prim: Usd.Prim, world: np.ndarray, report: Report) -> np.ndarray:
    """The camera's rotation (columns: its X, Y, Z axes in world) by Gf's Orthonormalize, as Gf.Frustum does."""
    linear = world[:3, :3]
    s = np.linalg.svd(linear, compute_uv=False)
    if s[-1] <= 1e-12 * s[0]:
        raise UsdLoadError.at(prim, "the camera transform is singular (zero scale)")
    if s[0] - s[-1] > 1e-6 * s[0]:
        report.note("camera transform with a non-uniform scale or shear: reduced to a rotation "
                    "(Gf.Matrix4d.Orthonormalize, as Gf.Frustum does)", str(prim.GetPath()))
    g = to_row(world)
    g.Orthonormalize(False)
    rotation = to_column(g)[:3, :3]
    return rotation / np.linalg.norm(rotation, axis=0)


def framing_camera(bounds: Gf.Range3d, up_axis: str, width: int, height: int,
                   conform: str = CONFORM_POLICY) -> S.Camera:
    """usdview's free camera after "frame all": the bounds' every corner inside the window shrunk by FRAME_FIT.

    Direction as usdview's (rotations 0): Y-up stages seen from +Z looking down -Z, Z-up stages from -Y
    looking down +Y (Gf.Camera's Y-up-to-Z-up rotation), aimed at the bounds' centre. Lens: a square
    window of the schema's fallback aperture with a FREE_CAMERA_FOV vertical field of view (what
    Gf.Camera.SetPerspectiveFromAspectRatioAndFieldOfView(1, 60, FOVVertical) gives), conformed to the
    image by `conform`. Distance: the nearest at which every corner of the box projects inside the window
    scaled by 1/FRAME_FIT (usdview's frameSelection approximates this from the box's largest side and
    ignores its depth, so a near face can spill out of its view). Empty bounds: the box [-1, 1]^3.
    """
    if bounds.IsEmpty():
        lo, hi = -np.ones(3), np.ones(3)
    else:
        lo, hi = np.array(bounds.GetMin(), dtype=np.float64), np.array(bounds.GetMax(), dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):   # bounds near float64's limit: checked below
        centre, half = 0.5 * lo + 0.5 * hi, 0.5 * hi - 0.5 * lo
    if not np.any(half > 0):
        half = np.ones(3)                                  # a single point: frame a unit box around it
    unit = Gf.Camera.APERTURE_UNIT
    side = Usd.SchemaRegistry().FindConcretePrimDefinition("Camera").GetAttributeFallbackValue(
        "horizontalAperture") * unit
    focal = 0.5 * side / math.tan(math.radians(0.5 * FREE_CAMERA_FOV))
    h, v = conform_aperture(side, side, width / height, conform)
    if up_axis == UsdGeom.Tokens.z:
        up, forward = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    else:
        up, forward = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0])
    right = np.cross(forward, up)
    with np.errstate(over="ignore", invalid="ignore"):
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        fit_h, fit_v = 0.5 * h / (focal * FRAME_FIT), 0.5 * v / (focal * FRAME_FIT)   # tan of the half-angles
        depth = corners @ forward
        lateral = np.maximum(np.abs(corners @ right) / fit_h, np.abs(corners @ up) / fit_v)
        if not lateral.max() > 0:   # a segment along the view axis: frame it as if it were as wide as long
            lateral[:] = float(half.max()) / min(fit_h, fit_v)
        distance = float((lateral - depth).max())
        diagonal = 2 * float(np.linalg.norm(half))
        eye = centre - distance * forward
    if not (math.isfinite(distance) and math.isfinite(diagonal) and np.all(np.isfinite(eye))):
        raise UsdLoadError(f"no camera in the stage, and its bounds (diagonal {diagonal:.3g}) are too "
                           "large for a default camera to frame in double precision: add a camera")
    return S.Camera(eye=eye, right=right, up=up, forward=forward, focal_length=focal, h_aperture=h, v_aperture=v,
                    name=DEFAULT_CAMERA_NAME)
