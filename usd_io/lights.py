"""UsdLux lights -> the scene's lights (docs/shading.md, section Lights).

Every light carries its emitted radiance

    L = intensity * 2^exposure * color * (enableColorTemperature ? blackbody(colorTemperature) : 1)

with every input read at the conversion's time (unauthored inputs take the
schema's fallback, e.g. a DistantLight's intensity of 50000); `normalize` is
copied and applied later by `tracer.light_terms`, with the light's size.

- SphereLight: a sphere of radius inputs:radius times the transform's scale (a
  non-uniform scale is warned and its geometric mean used) at the light's origin,
  an area light (soft shadows); treatAsPoint = true keeps it a point, its radius
  then only sets its power.
- RectLight: inputs:width x inputs:height in the light's XY plane (scaled by the
  transform's X and Y), one-sided, emitting along its -Z. DiskLight: a disc of
  inputs:radius (scaled by the mean of the X and Y scales, warned when they differ),
  one-sided, -Z. Both are area lights.
- DistantLight: travels along the light's -Z axis in world; angle in radians
  (soft shadows when > 0).
- DomeLight / DomeLight_1: the scene's environment (`tracer.scene.Environment`):
  radiance L as above (normalize is ignored for domes, as UsdLux says), an
  optional latlong texture (inputs:texture:file, resolved relative to the layer
  that authors it, decoded once through `tracer.image.read_image`), and the
  dome's orientation: the rotation part of its world transform (scale dropped)
  times the pole alignment (DomeLight: top pole +Y; DomeLight_1 poleAxis Y: +Y,
  Z: +Z by a +90 degree rotation about X, scene: the stage's upAxis). Formats other
  than latlong/automatic, and a missing or unreadable file, are warned (naming
  the prim and the file) and the dome keeps only its colour. A second dome is
  warned, naming both prims, and skipped. A stage lit by a dome alone gets no
  default light.
- ShapingAPI (Sphere/Rect/Disk lights): shaping:cone:angle (half-angle, degrees),
  shaping:cone:softness, shaping:focus, read when the schema is applied or the
  inputs are authored. focusTint and IES profiles are warned and ignored.
- A negative radius, or a zero or negative width, height or disc radius, is an
  error naming the prim. So is negative light (inputs:intensity or a channel of
  inputs:color below 0: it would give negative pixels), an intensity * 2^exposure
  beyond float64, and an enabled colorTemperature that is not positive or too cold
  to give visible light in float64 (about 1 K), all before any NumPy warning.
- Other light types are warned once per type and skipped; so are the UsdLux
  features the shading contract does not honour (diffuse/specular multipliers,
  shadow controls, light filters and linking) when a light authors them.
- No supported light at all: a headlight, as usdview's default camera light: a point at the camera's
  eye, C = 1 at the bounds' centre (docs/shading.md).
"""

from __future__ import annotations

import math
import os
from functools import cache

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdLux

from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.colour_science import import_colour
from tracer.image import ImageError, read_image
from usd_io.assets import asset_file
from usd_io.report import Report, UsdLoadError
from usd_io.stage_cache import StageCache, reuse
from usd_io.values import finite_number
from usd_io.xforms import Transforms

DEFAULT_LIGHT_NAME = "<default light>"
# Light inputs the shading contract does not honour; warned when authored with another value.
UNSUPPORTED_INPUTS = ("inputs:diffuse", "inputs:specular", "inputs:shaping:focusTint", "inputs:shaping:ies:file",
                      "inputs:shadow:enable", "inputs:shadow:color", "inputs:shadow:distance",
                      "inputs:shadow:falloff", "collection:lightLink:includeRoot",
                      "collection:shadowLink:includeRoot")
UNSUPPORTED_TARGETS = ("light:filters", "collection:lightLink:includes", "collection:lightLink:excludes",
                       "collection:shadowLink:includes", "collection:shadowLink:excludes")
_UNIFORM_SCALE_TOLERANCE = 1e-6


def add_lights(prims, time: Usd.TimeCode, transforms: Transforms, builder: SceneBuilder,
               fade_distance: float, report: Report, stage_cache: StageCache | None = None) -> None:
    """Add the supported lights among `prims` (prims with UsdLux.LightAPI) to the builder. With a
    `usd_io.stage_cache.StageCache`, a light that cannot change with time (nothing under it might vary,
    its transform cannot, and it is not a dome with a texture file) is read once for the batch; a dome's
    texture file is read once per version of the file."""
    dome = None
    for prim in prims:
        path = str(prim.GetPath())
        if _is_dome(prim) and dome is not None:
            _warn_unsupported_inputs(prim, time, report)
            report.warn(f"{path}: a second DomeLight (the scene already has {dome}): only one dome "
                        "is supported, skipped")
            continue
        dome = path if _is_dome(prim) else dome
        calls, reads_file = reuse(stage_cache, ("light", path), prim, report,
                                  lambda recording: _light_calls(prim, time, transforms, recording, stage_cache),
                                  keep=lambda result: not result[1] and stage_cache.transform_fixed(prim))
        for call in calls:
            call(builder, fade_distance)


def _light_calls(prim: Usd.Prim, time: Usd.TimeCode, transforms: Transforms, report: Report,
                 stage_cache: StageCache | None) -> tuple[list, bool]:
    """The builder calls that add the light `prim` (none if it is skipped), each call(builder, fade
    distance), and whether a texture file is read for it (a dome's)."""
    path = str(prim.GetPath())
    supported = (prim.IsA(UsdLux.SphereLight) or prim.IsA(UsdLux.DistantLight) or prim.IsA(UsdLux.RectLight)
                 or prim.IsA(UsdLux.DiskLight) or _is_dome(prim))
    if not supported:
        report.note(f"{_light_type(prim)} lights are not supported yet", path, noun="light", tail="skipped")
        return [], False
    _warn_unsupported_inputs(prim, time, report)
    if _is_dome(prim):
        return dome_calls(prim, time, transforms, report, stage_cache)
    world = transforms.world(prim)
    common = dict(normalize=bool(UsdLux.LightAPI(prim).GetNormalizeAttr().Get(time)), name=path)

    def call(method: str, *args, **kw):
        return lambda builder, fade: getattr(builder, method)(*args, fade_distance=fade, **kw, **common)
    if prim.IsA(UsdLux.DistantLight):
        direction = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
        largest = float(np.abs(direction).max())
        if not 0 < largest < math.inf:
            report.note("DistantLight with a zero-scale (or overflowing) transform", path, noun="light",
                        tail="skipped")
            return [], False
        direction = direction / largest   # unit length is the builder's job; this keeps its norm finite
        angle = finite_number(prim, UsdLux.DistantLight(prim).GetAngleAttr(), time)
        if angle < 0:
            raise UsdLoadError.at(prim, f"DistantLight inputs:angle {angle} is negative")
        if angle >= 360:
            raise UsdLoadError.at(prim, f"DistantLight inputs:angle {angle} must be below 360 degrees")
        return [call("distant_light", direction, radiance(prim, time), angle=math.radians(angle))], False
    frame = _light_frame(world)
    if frame is None:
        report.note(f"{prim.GetTypeName()} with a zero-scale (or overflowing) transform", path, noun="light",
                    tail="skipped")
        return [], False
    (u, su), (v, sv), (_, sz) = frame
    emit = -np.cross(u, v)
    shaping = _shaping(prim, time, report)
    if prim.IsA(UsdLux.SphereLight):
        scale = _uniform_scale(world, path, report)
        radius = finite_number(prim, UsdLux.SphereLight(prim).GetRadiusAttr(), time)
        if radius < 0:
            raise UsdLoadError.at(prim, f"SphereLight inputs:radius {radius} is negative")
        treat = bool(UsdLux.SphereLight(prim).GetTreatAsPointAttr().Get(time))
        return [call("point_light", world[:3, 3], radiance(prim, time), radius=radius * scale, direction=emit,
                     treat_as_point=treat, **shaping)], False
    if prim.IsA(UsdLux.RectLight):
        rect = UsdLux.RectLight(prim)
        width = finite_number(prim, rect.GetWidthAttr(), time)
        height = finite_number(prim, rect.GetHeightAttr(), time)
        if not (width > 0 and height > 0):
            raise UsdLoadError.at(prim, f"RectLight size inputs:width {width} x inputs:height {height} "
                                        "must be positive")
        if rect.GetTextureFileAttr().HasAuthoredValue():
            report.note("RectLight inputs:texture:file is not supported (ignored)", path, noun="light")
        return [call("rect_light", world[:3, 3], width * su, height * sv, radiance(prim, time), u_axis=u,
                     v_axis=v, **shaping)], False
    radius = finite_number(prim, UsdLux.DiskLight(prim).GetRadiusAttr(), time)
    if not radius > 0:
        raise UsdLoadError.at(prim, f"DiskLight inputs:radius {radius} must be positive")
    if abs(su - sv) > _UNIFORM_SCALE_TOLERANCE * max(su, sv):
        report.note("DiskLight under a non-uniform X/Y scale: radius scaled by their geometric mean",
                    path, noun="light")
    return [call("disk_light", world[:3, 3], radius * math.sqrt(su * sv), radiance(prim, time), u_axis=u,
                 v_axis=v, **shaping)], False


def _is_dome(prim: Usd.Prim) -> bool:
    return prim.IsA(UsdLux.DomeLight) or prim.IsA(UsdLux.DomeLight_1)


#: Rotation taking the dome's +Y top pole to +Z (a right-handed +90 degrees about X).
POLE_Z = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
SUPPORTED_DOME_FORMATS = ("automatic", "latlong")


def dome_rotation(prim: Usd.Prim, transforms: Transforms) -> np.ndarray:
    """Dome frame -> world: the pole alignment, then the rotation part of the world transform."""
    linear = transforms.world(prim)[:3, :3]
    u, _, vt = np.linalg.svd(linear)
    rotation = u @ vt if np.linalg.matrix_rank(linear) == 3 else np.eye(3)   # polar decomposition
    pole = "Y"
    if prim.IsA(UsdLux.DomeLight_1):
        pole = str(UsdLux.DomeLight_1(prim).GetPoleAxisAttr().Get())
        if pole == "scene":
            pole = str(UsdGeom.GetStageUpAxis(prim.GetStage()))
    return rotation @ (POLE_Z if pole == "Z" else np.eye(3))


def dome_calls(prim: Usd.Prim, time: Usd.TimeCode, transforms: Transforms, report: Report,
               stage_cache: StageCache | None = None) -> tuple[list, bool]:
    """The DomeLight `prim`'s builder call (the environment; call(builder, fade), fade unused) and
    whether it reads a texture file."""
    path = str(prim.GetPath())
    schema = UsdLux.DomeLight_1(prim) if prim.IsA(UsdLux.DomeLight_1) else UsdLux.DomeLight(prim)
    file = asset_file(schema.GetTextureFileAttr(), time)
    texture, shown = _dome_texture(prim, schema, file, time, report, stage_cache)
    if prim.GetRelationship("portals") and prim.GetRelationship("portals").GetTargets():
        report.note("DomeLight portals are not supported (ignored)", path, noun="light")
    light, rotation = radiance(prim, time), dome_rotation(prim, transforms)
    return [lambda builder, fade: builder.environment(light, texture=texture, texture_path=shown,
                                                      rotation=rotation, name=path)], bool(file)


def _dome_texture(prim: Usd.Prim, schema, file: str, time: Usd.TimeCode, report: Report,
                  stage_cache: StageCache | None = None):
    """(pixels (H,W,3) or None, the file's path for messages) of the dome's texture `file` (its resolved
    inputs:texture:file, "" for none), warning about what cannot be used; the file is read once per
    version with a `stage_cache`."""
    path = str(prim.GetPath())
    if not file:
        return None, ""
    fmt = str(schema.GetTextureFormatAttr().Get(time))
    if fmt not in SUPPORTED_DOME_FORMATS:
        report.warn(f"{path}: DomeLight texture format {fmt!r} is not supported (only latlong): "
                    f"{file} ignored, the dome uses its colour")
        return None, ""
    if stage_cache is None:
        return _read_dome(file, path, report)
    return stage_cache.from_file(("dome", path), file, report, lambda recording: _read_dome(file, path, recording))


def _read_dome(file: str, path: str, report: Report):
    """`_dome_texture`'s pixels and file, read from `file` (the DomeLight prim `path`'s)."""
    try:
        pixels = read_image(file)
    except ImageError as exc:
        problem = "not found" if not os.path.isfile(file) else f"unreadable ({exc})"
        report.warn(f"{path}: DomeLight texture {file} {problem}: the dome uses its colour")
        return None, ""
    if not np.all(np.isfinite(pixels)):
        report.warn(f"{path}: DomeLight texture {file} has NaN or infinite texels (set to 0)")
    pixels = np.nan_to_num(pixels, nan=0.0, posinf=0.0, neginf=0.0)
    if np.any(pixels < 0):
        report.warn(f"{path}: DomeLight texture {file} has negative texels (clipped to 0)")
    return np.maximum(pixels, 0.0), file


def _light_frame(world: np.ndarray):
    """((unit X, scale), (unit Y, scale), (unit Z, scale)) of the light's axes in world, with Y made
    perpendicular to X (a shear is dropped); None for a singular transform."""
    x = world[:3, :3] @ np.array([1.0, 0.0, 0.0])
    y = world[:3, :3] @ np.array([0.0, 1.0, 0.0])
    z = world[:3, :3] @ np.array([0.0, 0.0, 1.0])
    with np.errstate(over="ignore", invalid="ignore"):   # a scale near float64's limit: refused below
        sx, sy, sz = (float(np.linalg.norm(a)) for a in (x, y, z))
    if not all(0 < s < math.inf for s in (sx, sy, sz)):
        return None
    u = x / sx
    v = y - (y @ u) * u
    if not np.linalg.norm(v) > 0:
        return None
    v = v / np.linalg.norm(v)
    return (u, sx), (v, sy), (np.cross(u, v), sz)


def _shaping(prim: Usd.Prim, time: Usd.TimeCode, report: Report) -> dict:
    """The ShapingAPI cone (half-angle, radians), softness and focus, when the light has them."""
    shaping = UsdLux.ShapingAPI(prim)
    attrs = (shaping.GetShapingConeAngleAttr(), shaping.GetShapingConeSoftnessAttr(), shaping.GetShapingFocusAttr())
    if not (prim.HasAPI(UsdLux.ShapingAPI) or any(a and a.HasAuthoredValue() for a in attrs)):
        return {}
    angle, softness, focus = (finite_number(prim, a, time) if a else d for a, d in zip(attrs, (90.0, 0.0, 0.0)))
    cone = min(max(angle, 0.0), 180.0)
    if cone != angle or not 0 <= softness <= 1 or focus < 0:
        report.note("light shaping inputs out of range (cone angle clamped to [0, 180], softness to [0, 1], "
                    "focus to >= 0)", str(prim.GetPath()), noun="light")
    if cone <= 0:
        raise UsdLoadError.at(prim, "shaping:cone:angle 0 lets no light out")
    return dict(cone_angle=math.radians(cone), cone_softness=min(max(softness, 0.0), 1.0), focus=max(focus, 0.0))


def add_default_light(camera: S.Camera, bounds: Gf.Range3d, builder: SceneBuilder, fade_distance: float,
                      report: Report, *, unsupported_only: bool) -> None:
    """The headlight of a stage without lights: usdview's camera light, a point light at the eye.

    usdview's GL light does not fall off; both renderers' point lights do (docs/shading.md), so its
    radiance J = pi (fd^2 + D^2) gives C = 1 at D, the distance from the eye to the bounds' centre (at
    least half the bounds' diagonal, so a camera inside the scene still lights it).
    """
    distance = headlight_distance(camera, bounds)
    power = math.pi * (fade_distance ** 2 + distance ** 2) if distance < 1e150 else math.inf
    if not math.isfinite(power):
        raise UsdLoadError(f"no lights in the stage, and the camera is too far from its bounds ({distance:.3g}) "
                           "for a headlight in double precision: add a light")
    builder.point_light(camera.eye, (power,) * 3, radius=0.0, normalize=False, treat_as_point=True,
                        fade_distance=fade_distance, name=DEFAULT_LIGHT_NAME, direction=camera.forward)
    report.warn(f"no {'supported ' if unsupported_only else ''}lights in the stage: using a headlight "
                f"(a point light at the camera, as usdview's default lighting; C = 1 at {distance:.4g} "
                "units, the bounds' centre)")


def headlight_distance(camera: S.Camera, bounds: Gf.Range3d) -> float:
    """Where the headlight gives C = 1: the eye's distance to the bounds' centre, at least half their diagonal
    (empty bounds: the box [-1, 1]^3, as the default camera frames)."""
    if bounds.IsEmpty():
        return max(float(np.linalg.norm(camera.eye)), math.sqrt(3.0))
    lo, hi = np.array(bounds.GetMin(), dtype=np.float64), np.array(bounds.GetMax(), dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):   # inf for bounds near float64's limit: the caller says so
        return max(math.hypot(*(camera.eye - 0.5 * lo - 0.5 * hi)), math.hypot(*(0.5 * hi - 0.5 * lo)))


def radiance(prim: Usd.Prim, time: Usd.TimeCode) -> np.ndarray:
    """L = intensity * 2^exposure * color * blackbody (when enabled), linear Rec.709."""
    light = UsdLux.LightAPI(prim)
    intensity = finite_number(prim, light.GetIntensityAttr(), time)
    exposure = finite_number(prim, light.GetExposureAttr(), time)
    colour = np.array(light.GetColorAttr().Get(time), dtype=np.float64)
    if not np.all(np.isfinite(colour)):
        raise UsdLoadError.at(prim, "inputs:color is not finite")
    if intensity < 0 or np.any(colour < 0):
        what = f"inputs:intensity {intensity:g}" if intensity < 0 else f"inputs:color {tuple(colour.tolist())}"
        raise UsdLoadError.at(prim, f"{what} is negative: negative light is not supported (it would subtract "
                                    "light and give negative pixels)")
    with np.errstate(over="ignore"):
        out = intensity * 2.0 ** exposure * colour
    if not np.all(np.isfinite(out)):
        raise UsdLoadError.at(prim, f"inputs:intensity {intensity:g} times 2^inputs:exposure {exposure:g} "
                                    "overflows (beyond 1.8e308)")
    if light.GetEnableColorTemperatureAttr().Get(time):
        kelvin = finite_number(prim, light.GetColorTemperatureAttr(), time)
        if not kelvin > 0:
            raise UsdLoadError.at(prim, f"inputs:colorTemperature {kelvin:g} K is not a temperature: it must be "
                                        "positive (UsdLux's default is 6500)")
        tint = blackbody(kelvin)
        if not (np.all(np.isfinite(tint)) and np.any(tint > 0)):
            raise UsdLoadError.at(prim, f"inputs:colorTemperature {kelvin:g} K is too cold for Planck's law in "
                                        "double precision (no visible light)")
        out = out * tint
    return out


@cache
def blackbody(kelvin: float) -> np.ndarray:
    """Linear Rec.709 colour of a blackbody at `kelvin`, normalised to luminance Y = 1.

    Planck's law (colour-science) integrated against the CIE 1931 2-degree
    observer, then XYZ -> Rec.709 without chromatic adaptation. Colours outside
    the Rec.709 gamut (below about 1900 K) have their negative components
    clipped to 0, as UsdLux.BlackbodyTemperatureAsRgb does.
    """
    colour = import_colour()
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    with np.errstate(all="ignore"):   # very cold bodies overflow exp(): NaN or 0 here, refused by radiance()
        xyz = colour.sd_blackbody(float(kelvin), cmfs.shape).values @ cmfs.values
        rgb = colour.XYZ_to_RGB(xyz / xyz[1], colour.RGB_COLOURSPACES["sRGB"], apply_cctf_encoding=False)
    out = np.maximum(np.asarray(rgb, dtype=np.float64), 0.0)
    out.flags.writeable = False
    return out


def _uniform_scale(world: np.ndarray, path: str, report: Report) -> float:
    """The transform's scale factor; the geometric mean (warned) if it is not uniform."""
    s = np.linalg.svd(world[:3, :3], compute_uv=False)
    if s[0] - s[-1] > _UNIFORM_SCALE_TOLERANCE * s[0]:
        report.note("SphereLight under a non-uniform scale: radius scaled by the geometric mean", path,
                    noun="light")
    return float(np.prod(s) ** (1.0 / 3.0))


def _light_type(prim: Usd.Prim) -> str:
    for api in ("MeshLightAPI", "VolumeLightAPI"):
        if prim.HasAPI(getattr(UsdLux, api)):
            return f"{prim.GetTypeName()} with {api}"
    return str(prim.GetTypeName()) or "typeless prim with LightAPI"


def _warn_unsupported_inputs(prim: Usd.Prim, time: Usd.TimeCode, report: Report) -> None:
    definition = prim.GetPrimDefinition()
    for name in UNSUPPORTED_INPUTS:
        attr = prim.GetAttribute(name)
        if attr and attr.HasAuthoredValue() and attr.Get(time) != definition.GetAttributeFallbackValue(name):
            report.note(f"light {name} is not supported (ignored)", str(prim.GetPath()), noun="light")
    for name in UNSUPPORTED_TARGETS:
        rel = prim.GetRelationship(name)
        if rel and rel.GetTargets():
            report.note(f"light {name} is not supported (ignored)", str(prim.GetPath()), noun="light")
