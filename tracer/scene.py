"""The one intermediate form: a frozen, plain-data scene (structure of arrays, float64).

`usd_io` builds it, `tracer` renders it, `pov_export` writes it. Every array is
validated and made read-only on construction, so whatever the tracer renders,
POV-Ray receives the same numbers.

Conventions kept here (and relied on by every consumer):
- Matrices are 4x4 float64 for **column vectors**: p_world = M @ (x, y, z, 1).
  (USD's Gf matrices are row-vector; `usd_io` transposes.)
- Analytic shapes are canonical in object space, axis along +Z, centred at the
  origin; the object-to-world matrix carries axis choice, scale, rotation and
  translation.
- Colours are linear Rec.709, scene-referred.
- Names are the source paths (USD prim paths) of every shape, material, light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tracer.errors import InputError
from tracer.printable import printable


class SceneError(InputError, ValueError):
    """A scene that violates an invariant of this module (names the offender, on one line: control
    characters in names escaped, `tracer.printable`)."""

    def __init__(self, message: str = ""):
        super().__init__(printable(message))


# Analytic shape kinds (object space, axis +Z).
SPHERE = 0   # params: (radius, -, -, -)
BOX = 1      # params: (half_x, half_y, half_z, -)
FRUSTUM = 2  # params: (radius_bottom at z=-h, radius_top at z=+h, h, -); closed caps; cylinder and cone
CAPSULE = 3  # params: (radius, h, -, -): cylinder |z|<=h plus hemispherical caps at z=+-h
SHAPE_KIND_NAMES = {SPHERE: "sphere", BOX: "box", FRUSTUM: "frustum", CAPSULE: "capsule"}

# Light kinds.
POINT_LIGHT = 0    # SphereLight: a sphere of `radius` (an area light), or a point (radius 0 or treat_as_point)
DISTANT_LIGHT = 1  # DistantLight: a cone of directions of full angle `angle` (soft when angle > 0)
RECT_LIGHT = 2     # RectLight: width x height in the light's XY plane (u_axis, v_axis), emits along `direction`
DISK_LIGHT = 3     # DiskLight: a disc of `radius` in the light's XY plane, emits along `direction`
LIGHT_KIND_NAMES = {POINT_LIGHT: "sphere", DISTANT_LIGHT: "distant", RECT_LIGHT: "rect", DISK_LIGHT: "disk"}

PERSPECTIVE = 0
ORTHOGRAPHIC = 1

# Texture wrap modes (UsdUVTexture wrapS / wrapT), applied to texel indices (docs/shading.md, Textures).
WRAP_REPEAT = 0
WRAP_MIRROR = 1
WRAP_CLAMP = 2
WRAP_BLACK = 3
WRAP_NAMES = {WRAP_REPEAT: "repeat", WRAP_MIRROR: "mirror", WRAP_CLAMP: "clamp", WRAP_BLACK: "black"}

# Texture map slots: the UsdPreviewSurface inputs a texture row can drive (`Materials.maps` columns).
MAP_DIFFUSE, MAP_SPECULAR, MAP_EMISSIVE, MAP_ROUGHNESS, MAP_METALLIC, MAP_OPACITY, MAP_NORMAL = range(7)
MAP_COUNT = 7
MAP_INPUTS = ("diffuseColor", "specularColor", "emissiveColor", "roughness", "metallic", "opacity", "normal")

#: Most wavelengths a dispersive split may make (each is one more entry on the kernel's ray stack).
MAX_SPECTRAL_SAMPLES = 64


def _frozen(name: str, value, dtype, shape: tuple, *, finite: bool = True) -> np.ndarray:
    """Return `value` as a read-only C-contiguous array of `dtype`, checked against `shape`.

    `shape` entries of None match any length.
    """
    arr = np.array(value, dtype=dtype, copy=True, order="C")
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        raise SceneError(f"{name}: expected shape {shape}, got {arr.shape}")
    if finite and arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        raise SceneError(f"{name}: contains NaN or infinity")
    arr.flags.writeable = False
    return arr


def _names(name: str, names, count: int) -> tuple[str, ...]:
    names = tuple(str(n) for n in names)
    if len(names) != count:
        raise SceneError(f"{name}: {len(names)} names for {count} entries")
    return names


def _check_index(name: str, index: np.ndarray, limit: int) -> None:
    if index.size and (index.min() < 0 or index.max() >= limit):
        raise SceneError(f"{name}: index out of range [0, {limit})")


@dataclass(frozen=True)
class Camera:
    """A pinhole (or orthographic) camera with its film window already conformed to the image.

    Perspective: the ray through film point (x0, y0) in [-0.5, 0.5]^2 (y0 up) is
    direction = forward*focal_length + right*(h_offset + x0*h_aperture) + up*(v_offset + y0*v_aperture).
    Orthographic: origin = eye + right*(h_offset + x0*h_aperture) + up*(...), direction = forward.
    All lengths in scene units (USD's tenths-of-a-unit already multiplied by 0.1).
    """

    eye: np.ndarray
    right: np.ndarray    # unit, camera +X in world
    up: np.ndarray       # unit, camera +Y in world
    forward: np.ndarray  # unit, camera -Z in world
    projection: int = PERSPECTIVE
    focal_length: float = 5.0
    h_aperture: float = 2.0955
    v_aperture: float = 1.52908
    h_offset: float = 0.0
    v_offset: float = 0.0
    f_stop: float = 0.0
    focus_distance: float = 0.0
    name: str = "default camera"

    def __post_init__(self):
        for key in ("eye", "right", "up", "forward"):
            object.__setattr__(self, key, _frozen(f"camera {self.name}: {key}", getattr(self, key), np.float64, (3,)))
        for key in ("right", "up", "forward"):
            n = float(np.linalg.norm(getattr(self, key)))
            if abs(n - 1.0) > 1e-6:
                raise SceneError(f"camera {self.name}: {key} is not a unit vector (length {n})")
        if self.projection not in (PERSPECTIVE, ORTHOGRAPHIC):
            raise SceneError(f"camera {self.name}: unknown projection {self.projection}")
        for key in ("focal_length", "h_aperture", "v_aperture", "h_offset", "v_offset", "f_stop", "focus_distance"):
            v = float(getattr(self, key))
            if not np.isfinite(v):
                raise SceneError(f"camera {self.name}: {key} is not finite")
            object.__setattr__(self, key, v)
        if self.h_aperture <= 0 or self.v_aperture <= 0:
            raise SceneError(f"camera {self.name}: apertures must be positive")
        if self.projection == PERSPECTIVE and self.focal_length <= 0:
            raise SceneError(f"camera {self.name}: focal length must be positive")


@dataclass(frozen=True)
class Materials:
    """The material table: UsdPreviewSurface inputs, one row per material.

    `tracer.material_terms` turns these into the closed-form shading coefficients
    of docs/shading.md, for the kernel and for the SDL writer alike.
    """

    diffuse: np.ndarray            # (M,3)
    specular: np.ndarray           # (M,3) specularColor (used when use_specular_workflow)
    use_specular_workflow: np.ndarray  # (M,) bool
    metallic: np.ndarray           # (M,)
    roughness: np.ndarray          # (M,)
    opacity: np.ndarray            # (M,)
    ior: np.ndarray                # (M,)
    emissive: np.ndarray           # (M,3)
    names: tuple = ()
    #: (M, MAP_COUNT) int32: the row of `Scene.textures` that drives each input (columns MAP_*), -1 none
    #: (None: no textures at all). Where a texture cannot apply (a surface without texture coordinates)
    #: the constant input (`diffuse`, `roughness`, ...) is used.
    maps: np.ndarray | None = None

    #: (M,) POV-Ray's `dispersion`: the ratio of the ior at the violet end of the visible range to the
    #: ior at the red end (1 = none); a scalar applies to every row. See tracer.dispersion.
    dispersion: np.ndarray = 1.0
    #: (M,) UsdPreviewSurface opacityThreshold in [0, 1]: > 0 makes the material a cut-out (opacity below
    #: it: no surface; at or above: opaque); a scalar applies to every row. See docs/shading.md, Cut-outs.
    opacity_threshold: np.ndarray = 0.0

    def __post_init__(self):
        m = len(np.asarray(self.metallic))
        maps = np.full((m, MAP_COUNT), -1) if self.maps is None else self.maps
        object.__setattr__(self, "maps", _frozen("materials.maps", maps, np.int32, (m, MAP_COUNT)))
        disp = np.asarray(self.dispersion, dtype=np.float64)
        object.__setattr__(self, "dispersion", np.full(m, float(disp)) if disp.ndim == 0 else disp)
        for key, shape, dt in (("diffuse", (m, 3), np.float64), ("specular", (m, 3), np.float64),
                               ("use_specular_workflow", (m,), np.bool_), ("metallic", (m,), np.float64),
                               ("roughness", (m,), np.float64), ("opacity", (m,), np.float64),
                               ("ior", (m,), np.float64), ("emissive", (m, 3), np.float64)):
            object.__setattr__(self, key, _frozen(f"materials.{key}", getattr(self, key), dt, shape))
        object.__setattr__(self, "names", _names("materials", self.names, m))
        thr = np.asarray(self.opacity_threshold, dtype=np.float64)
        thr = _frozen("materials.opacity_threshold", np.full(m, float(thr)) if thr.ndim == 0 else thr, np.float64,
                      (m,))
        if np.any((thr < 0) | (thr > 1)):
            i = int(np.argmax((thr < 0) | (thr > 1)))
            raise SceneError(f"material {self.names[i]}: opacity_threshold must be in [0, 1], got {float(thr[i])}")
        object.__setattr__(self, "opacity_threshold", thr)
        disp = self.dispersion
        if disp.shape != (m,):
            raise SceneError(f"materials.dispersion: expected shape ({m},), got {disp.shape}")
        bad = ~(np.isfinite(disp) & (disp > 0))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise SceneError(f"material {self.names[i]}: dispersion must be a finite number > 0 "
                             f"(1 = none), got {float(disp[i])}")
        object.__setattr__(self, "dispersion", _frozen("materials.dispersion", disp, np.float64, (m,)))
        if m == 0:
            raise SceneError("materials: the table is empty (a scene needs at least a default material)")
        if np.any(self.ior <= 0):
            bad = self.names[int(np.argmax(self.ior <= 0))]
            raise SceneError(f"material {bad}: ior must be positive")

    def __len__(self):
        return len(self.metallic)

    @property
    def diffuse_texture(self) -> np.ndarray:
        """(M,) the texture row driving diffuseColor, -1 none."""
        return self.maps[:, MAP_DIFFUSE]


@dataclass(frozen=True)
class Textures:
    """The texture table: UsdUVTexture shaders whose file was decoded, one row per texture.

    pixels[k] (H,W,3) float64 is linear RGB as decoded once (sRGB files already linearised),
    in file order: row 0 is the top of the image, so st (0,0) is the bottom-left, the last
    row (USD's convention). wrap_s / wrap_t are WRAP_* constants; the texel is
    `value * scale + bias` (UsdUVTexture's float4 scale and bias, of the channels the row holds),
    clipped at 0 unless `signed` (a normal map's texels keep their sign). uv_transform (N,2,3):
    the affine map st -> A st + t a UsdTransform2d applies before the lookup (identity without
    one). paths: the resolved file of each texture; names: the shader prim that reads it.
    """

    pixels: tuple = ()
    wrap_s: np.ndarray = None     # (N,) int32
    wrap_t: np.ndarray = None     # (N,) int32
    scale: np.ndarray = None      # (N,3)
    bias: np.ndarray = None       # (N,3)
    paths: tuple = ()
    names: tuple = ()
    uv_transform: np.ndarray = None   # (N,2,3)
    signed: np.ndarray = None     # (N,) bool

    def __post_init__(self):
        n = len(self.pixels)
        frozen = []
        for k, px in enumerate(self.pixels):
            name = self.names[k] if k < len(self.names) else str(k)
            arr = _frozen(f"texture {name}: pixels", px, np.float64, (None, None, 3))
            if arr.shape[0] < 1 or arr.shape[1] < 1:
                raise SceneError(f"texture {name}: empty image {arr.shape}")
            frozen.append(arr)
        object.__setattr__(self, "pixels", tuple(frozen))
        for key, shape, dt, default in (("wrap_s", (n,), np.int32, np.zeros(n)),
                                        ("wrap_t", (n,), np.int32, np.zeros(n)),
                                        ("scale", (n, 3), np.float64, np.ones((n, 3))),
                                        ("bias", (n, 3), np.float64, np.zeros((n, 3))),
                                        ("uv_transform", (n, 2, 3), np.float64,
                                         np.tile(np.eye(2, 3), (n, 1, 1))),
                                        ("signed", (n,), np.bool_, np.zeros(n, dtype=bool))):
            value = getattr(self, key)
            object.__setattr__(self, key, _frozen(f"textures.{key}", default if value is None else value, dt, shape))
        object.__setattr__(self, "names", _names("textures", self.names, n))
        object.__setattr__(self, "paths", _names("textures (paths)", self.paths, n))
        for k in range(n):
            for w in (self.wrap_s[k], self.wrap_t[k]):
                if int(w) not in WRAP_NAMES:
                    raise SceneError(f"texture {self.names[k]}: unknown wrap mode {int(w)}")

    @staticmethod
    def empty() -> "Textures":
        return Textures()

    def __len__(self):
        return len(self.pixels)


@dataclass(frozen=True)
class Shapes:
    """Analytic shapes, intersected in object space (see the kind constants above)."""

    kind: np.ndarray       # (N,) int32
    params: np.ndarray     # (N,4)
    xform: np.ndarray      # (N,4,4) object -> world
    inverse: np.ndarray    # (N,4,4) world -> object
    material: np.ndarray   # (N,) int32
    names: tuple = ()

    def __post_init__(self):
        n = len(np.asarray(self.kind))
        object.__setattr__(self, "kind", _frozen("shapes.kind", self.kind, np.int32, (n,)))
        object.__setattr__(self, "params", _frozen("shapes.params", self.params, np.float64, (n, 4)))
        object.__setattr__(self, "xform", _frozen("shapes.xform", self.xform, np.float64, (n, 4, 4)))
        object.__setattr__(self, "inverse", _frozen("shapes.inverse", self.inverse, np.float64, (n, 4, 4)))
        object.__setattr__(self, "material", _frozen("shapes.material", self.material, np.int32, (n,)))
        object.__setattr__(self, "names", _names("shapes", self.names, n))
        for i in range(n):
            kind = int(self.kind[i])
            if kind not in SHAPE_KIND_NAMES:
                raise SceneError(f"shape {self.names[i]}: unknown kind {kind}")
            p = self.params[i]
            sizes = {SPHERE: p[:1], BOX: p[:3], FRUSTUM: p[2:3], CAPSULE: p[:2]}[kind]
            radii_ok = kind != FRUSTUM or (p[0] >= 0 and p[1] >= 0 and max(p[0], p[1]) > 0)
            if np.any(sizes <= 0) or not radii_ok:
                raise SceneError(f"shape {self.names[i]}: {SHAPE_KIND_NAMES[kind]} with non-positive size "
                                 f"{tuple(float(x) for x in p)}")

    @staticmethod
    def empty() -> "Shapes":
        return Shapes(np.zeros(0), np.zeros((0, 4)), np.zeros((0, 4, 4)), np.zeros((0, 4, 4)), np.zeros(0))

    def __len__(self):
        return len(self.kind)


@dataclass(frozen=True)
class MeshPrototype:
    """One triangle mesh in its own object space, stored once however often it is instanced.

    corner_normals (T,3,3) are per-triangle-corner shading normals, or shape (0,3,3)
    for a faceted mesh; corner_uvs (T,3,2) likewise, or (0,3,2). corner_colours (T,3,3), or
    (0,3,3), replace every triangle's diffuseColor with the colour interpolated from its corners
    (displayColor per vertex or face; docs/shading.md, "Vertex colours"); finite, >= 0.
    """

    points: np.ndarray          # (V,3)
    triangles: np.ndarray       # (T,3) int32 indices into points
    corner_normals: np.ndarray  # (T,3,3) or (0,3,3)
    corner_uvs: np.ndarray      # (T,3,2) or (0,3,2)
    material: np.ndarray        # (T,) int32
    name: str = ""
    corner_colours: np.ndarray = None   # (T,3,3) or (0,3,3); None: (0,3,3)

    def __post_init__(self):
        object.__setattr__(self, "points", _frozen(f"mesh {self.name}: points", self.points, np.float64, (None, 3)))
        object.__setattr__(self, "triangles", _frozen(f"mesh {self.name}: triangles", self.triangles, np.int32, (None, 3)))
        t = len(self.triangles)
        if t == 0:
            raise SceneError(f"mesh {self.name}: has no triangles")
        _check_index(f"mesh {self.name}: triangles", self.triangles, len(self.points))
        cn = np.asarray(self.corner_normals)
        object.__setattr__(self, "corner_normals", _frozen(
            f"mesh {self.name}: corner_normals", cn, np.float64, (t if cn.size else 0, 3, 3)))
        cu = np.asarray(self.corner_uvs)
        object.__setattr__(self, "corner_uvs", _frozen(
            f"mesh {self.name}: corner_uvs", cu, np.float64, (t if cu.size else 0, 3, 2)))
        object.__setattr__(self, "material", _frozen(f"mesh {self.name}: material", self.material, np.int32, (t,)))
        cc = np.zeros((0, 3, 3)) if self.corner_colours is None else np.asarray(self.corner_colours)
        object.__setattr__(self, "corner_colours", _frozen(
            f"mesh {self.name}: corner_colours", cc, np.float64, (t if cc.size else 0, 3, 3)))
        if np.any(self.corner_colours < 0):
            raise SceneError(f"mesh {self.name}: corner_colours has negative channels")

    @property
    def smooth(self) -> bool:
        return len(self.corner_normals) > 0


@dataclass(frozen=True)
class Meshes:
    """Mesh prototypes and their instances (object -> world transforms)."""

    prototypes: tuple           # of MeshPrototype
    prototype: np.ndarray       # (K,) int32: which prototype each instance draws
    xform: np.ndarray           # (K,4,4) object -> world
    inverse: np.ndarray         # (K,4,4)
    names: tuple = ()           # (K,) source path of each instance

    def __post_init__(self):
        object.__setattr__(self, "prototypes", tuple(self.prototypes))
        k = len(np.asarray(self.prototype))
        object.__setattr__(self, "prototype", _frozen("meshes.prototype", self.prototype, np.int32, (k,)))
        object.__setattr__(self, "xform", _frozen("meshes.xform", self.xform, np.float64, (k, 4, 4)))
        object.__setattr__(self, "inverse", _frozen("meshes.inverse", self.inverse, np.float64, (k, 4, 4)))
        object.__setattr__(self, "names", _names("meshes", self.names, k))
        _check_index("meshes.prototype", self.prototype, len(self.prototypes))

    @staticmethod
    def empty() -> "Meshes":
        return Meshes((), np.zeros(0), np.zeros((0, 4, 4)), np.zeros((0, 4, 4)), ())

    def __len__(self):
        return len(self.prototype)


@dataclass(frozen=True)
class Lights:
    """Lights as UsdLux describes them.

    radiance: L = intensity * 2^exposure * color * blackbody(colorTemperature), linear RGB,
    *before* `normalize` (which `tracer.light_terms` applies, with the light's size).
    `tracer.light_terms` derives what reaches a surface, identically for the tracer and
    the SDL writer. direction: the way the light travels (DistantLight -Z).
    fade_distance: the softening length fd of the point-light falloff J/(pi (fd^2 + d^2)),
    the same law POV-Ray's fade_power 2 evaluates.

    Area lights (docs/shading.md, "Soft shadows"): a SphereLight with radius > 0 and not
    treat_as_point, every RectLight and DiskLight, and a DistantLight with angle > 0. Rect and
    disk lights are one-sided: they emit along `direction` (the light's -Z), from the plane
    spanned by the unit axes `u_axis`, `v_axis` (the light's X and Y); `width`, `height` and
    `radius` are world-space sizes (the transform's scale folded in).
    Shaping (UsdLuxShapingAPI) about `direction`: `cone_angle` (half-angle, radians; the default
    pi cuts nothing), `cone_softness`, `focus` (0: no focus). Distant lights are never shaped.
    """

    kind: np.ndarray         # (L,) int32
    position: np.ndarray     # (L,3)
    direction: np.ndarray    # (L,3) unit
    radiance: np.ndarray     # (L,3)
    radius: np.ndarray       # (L,) SphereLight radius
    angle: np.ndarray        # (L,) DistantLight full angle, radians
    normalize: np.ndarray    # (L,) bool
    fade_distance: np.ndarray  # (L,)
    names: tuple = ()
    width: np.ndarray = None         # (L,) RectLight width (along u_axis), world units
    height: np.ndarray = None        # (L,) RectLight height (along v_axis)
    u_axis: np.ndarray = None        # (L,3) unit, the light's +X in world (rect, disk)
    v_axis: np.ndarray = None        # (L,3) unit, the light's +Y in world
    treat_as_point: np.ndarray = None  # (L,) bool: a SphereLight lit as a point (radius sets power only)
    cone_angle: np.ndarray = None    # (L,) shaping:cone:angle, radians (default pi: no cone)
    cone_softness: np.ndarray = None  # (L,) shaping:cone:softness (default 0)
    focus: np.ndarray = None         # (L,) shaping:focus (default 0)

    def __post_init__(self):
        n = len(np.asarray(self.kind))
        defaults = {"width": np.zeros(n), "height": np.zeros(n), "u_axis": np.tile([1.0, 0.0, 0.0], (n, 1)),
                    "v_axis": np.tile([0.0, 1.0, 0.0], (n, 1)), "treat_as_point": np.zeros(n, dtype=bool),
                    "cone_angle": np.full(n, np.pi), "cone_softness": np.zeros(n), "focus": np.zeros(n)}
        for key, value in defaults.items():
            if getattr(self, key) is None:
                object.__setattr__(self, key, value)
        object.__setattr__(self, "kind", _frozen("lights.kind", self.kind, np.int32, (n,)))
        for key, shape in (("position", (n, 3)), ("direction", (n, 3)), ("radiance", (n, 3)),
                           ("radius", (n,)), ("angle", (n,)), ("fade_distance", (n,)), ("width", (n,)),
                           ("height", (n,)), ("u_axis", (n, 3)), ("v_axis", (n, 3)), ("cone_angle", (n,)),
                           ("cone_softness", (n,)), ("focus", (n,))):
            object.__setattr__(self, key, _frozen(f"lights.{key}", getattr(self, key), np.float64, shape))
        object.__setattr__(self, "normalize", _frozen("lights.normalize", self.normalize, np.bool_, (n,)))
        object.__setattr__(self, "treat_as_point", _frozen("lights.treat_as_point", self.treat_as_point,
                                                           np.bool_, (n,)))
        object.__setattr__(self, "names", _names("lights", self.names, n))
        for i in range(n):
            kind = int(self.kind[i])
            name = self.names[i]
            if kind not in LIGHT_KIND_NAMES:
                raise SceneError(f"light {name}: unknown kind {kind}")
            if self.fade_distance[i] <= 0:
                raise SceneError(f"light {name}: fade_distance must be positive")
            if kind != POINT_LIGHT and abs(np.linalg.norm(self.direction[i]) - 1) > 1e-6:
                raise SceneError(f"light {name}: direction is not a unit vector")
            if self.radius[i] < 0:
                raise SceneError(f"light {name}: negative radius {self.radius[i]}")
            if self.angle[i] < 0:
                raise SceneError(f"light {name}: negative angle {self.angle[i]}")
            if kind == DISTANT_LIGHT and self.angle[i] >= np.pi:
                raise SceneError(f"light {name}: angle {np.degrees(self.angle[i])} degrees: a soft distant "
                                 "light needs an angle below 180 degrees")
            if kind == RECT_LIGHT and not (self.width[i] > 0 and self.height[i] > 0):
                raise SceneError(f"light {name}: RectLight size {self.width[i]} x {self.height[i]} must be "
                                 "positive")
            if kind == DISK_LIGHT and not self.radius[i] > 0:
                raise SceneError(f"light {name}: DiskLight radius {self.radius[i]} must be positive")
            if kind in (RECT_LIGHT, DISK_LIGHT):
                u, v, d = self.u_axis[i], self.v_axis[i], self.direction[i]
                if (abs(np.linalg.norm(u) - 1) > 1e-6 or abs(np.linalg.norm(v) - 1) > 1e-6
                        or abs(u @ v) > 1e-6 or abs(u @ d) > 1e-6 or abs(v @ d) > 1e-6):
                    raise SceneError(f"light {name}: u_axis, v_axis, direction must be orthonormal")
            if not (0 < self.cone_angle[i] <= np.pi) or not (0 <= self.cone_softness[i] <= 1) \
                    or self.focus[i] < 0:
                raise SceneError(f"light {name}: shaping cone angle {self.cone_angle[i]} (0, pi], softness "
                                 f"{self.cone_softness[i]} [0, 1], focus {self.focus[i]} >= 0")

    def is_area(self, i: int) -> bool:
        """Whether light i has an extent (soft shadows), as docs/shading.md defines it."""
        kind = int(self.kind[i])
        if kind == POINT_LIGHT:
            return bool(self.radius[i] > 0 and not self.treat_as_point[i])
        if kind == DISTANT_LIGHT:
            return bool(self.angle[i] > 0)
        return True

    def is_shaped(self, i: int) -> bool:
        """Whether light i has a ShapingAPI cone or focus that changes its light."""
        return bool(self.kind[i] != DISTANT_LIGHT and (self.cone_angle[i] < np.pi or self.focus[i] > 0))

    @staticmethod
    def empty() -> "Lights":
        z = np.zeros(0)
        return Lights(z, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), z, z, z.astype(bool), z, ())

    def __len__(self):
        return len(self.kind)


@dataclass(frozen=True)
class Environment:
    """The environment a DomeLight describes: what every escaping ray sees, and the ambient term.

    radiance: L = intensity * 2^exposure * color * blackbody (normalize is ignored for domes).
    texture: None (a constant dome of radiance L) or a latlong map (H, W, 3) of linear float RGB,
    OpenEXR's convention in the dome's frame: column u = 0 faces -Z, u = 1/4 faces +X, the top
    row +Y; texel (row i, column j) is centred at u = (j + 0.5)/W, polar angle (i + 0.5) pi/H.
    The radiance in a direction is L times the bilinearly interpolated texel
    (`tracer.environment.env_radiance`). texture_path: the file it came from (messages, export).
    rotation: dome frame -> world (3x3, orthogonal; pole axis and the dome's xform folded in).
    mean_radiance: Lbar, the solid-angle-weighted mean of L * texture over the sphere (each
    texel weighted by the exact solid angle of its latitude band), computed here once: the
    ambient term of docs/shading.md uses it in both renderers.
    """

    radiance: np.ndarray
    texture: np.ndarray | None = None
    texture_path: str = ""
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    name: str = "environment"
    mean_radiance: np.ndarray = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "radiance", _frozen(f"environment {self.name}: radiance", self.radiance,
                                                     np.float64, (3,)))
        if np.any(self.radiance < 0):
            raise SceneError(f"environment {self.name}: negative radiance {tuple(self.radiance)}")
        object.__setattr__(self, "rotation", _frozen(f"environment {self.name}: rotation", self.rotation,
                                                     np.float64, (3, 3)))
        if not np.allclose(self.rotation.T @ self.rotation, np.eye(3), rtol=0.0, atol=1e-6):
            raise SceneError(f"environment {self.name}: rotation is not orthogonal")
        if self.texture is not None:
            tex = _frozen(f"environment {self.name}: texture {self.texture_path}", self.texture, np.float32,
                          (None, None, 3))
            if tex.shape[0] < 1 or tex.shape[1] < 1:
                raise SceneError(f"environment {self.name}: texture {self.texture_path} is empty")
            if np.any(tex < 0):
                raise SceneError(f"environment {self.name}: texture {self.texture_path} has negative texels")
            object.__setattr__(self, "texture", tex)
            mean = self.radiance * latlong_mean(tex)
        else:
            mean = self.radiance
        object.__setattr__(self, "mean_radiance", _frozen(f"environment {self.name}: mean radiance", mean,
                                                          np.float64, (3,)))


def latlong_mean(texture: np.ndarray) -> np.ndarray:
    """Solid-angle-weighted mean (3,) of a latlong map (H, W, 3): row i covers polar angles
    [i pi/H, (i+1) pi/H], solid angle 2 pi (cos(i pi/H) - cos((i+1) pi/H)) / W per texel."""
    h = texture.shape[0]
    edges = np.cos(np.arange(h + 1) * np.pi / h)
    band = (edges[:-1] - edges[1:]) / 2.0          # share of the sphere per row; sums to 1
    rows = texture.astype(np.float64).mean(axis=1)  # (H, 3) mean over each row
    return band @ rows / band.sum()


#: Anti-aliasing modes (`Settings.aa`).
AA_STRATIFIED, AA_ADAPTIVE = "stratified", "adaptive"
#: Deepest adaptive split: 2^6 + 1 samples per pixel edge (POV-Ray allows +R9; 6 is 4096 samples a pixel).
MAX_AA_DEPTH = 6


@dataclass(frozen=True)
class Settings:
    """Everything that changes pixels apart from the scene content.

    spp is a perfect square n*n: stratified n x n sub-pixel centres, box filter.
    light_samples N (per axis): every area light is sampled at N x N points per shading point,
    POV-Ray's area_light grid; N = 1 lights from the centre (a point light). POV-Ray's shadow
    average weights the grid uniformly only for N a power of two (1, 2, 4, 8, 16), so other values
    are allowed but warned by `tracer.soft_shadows`.
    max_depth: bounces after the camera hit (POV-Ray max_trace_level = max_depth + 1);
    a path cut off by it contributes black.
    spectral_samples: wavelengths a white ray splits into at a dispersive surface (POV-Ray's
    dispersion_samples; tracer.dispersion), 2 ... MAX_SPECTRAL_SAMPLES.
    aa: "stratified" (the n x n sub-pixel centres above, the reference) or "adaptive": pixel corners
    first, a pixel square split in four, up to aa_depth times, where two of its corners differ by
    aa_threshold or more (POV-Ray's +AM2 rule and contrast measure, tracer.adaptive); spp is then unused.
    light_adaptive: -1 samples every area light's full N x N grid uniformly; L >= 0 is POV-Ray's
    `adaptive L`: the grid's corners first, a region split in four where it is shallower than L
    levels or its corners' light differs by more than 0.1 (tracer.soft_shadows).
    """

    width: int = 320
    height: int = 240
    spp: int = 1
    max_depth: int = 5
    seed: int = 0
    light_samples: int = 4   # N: area lights are sampled on an N x N grid (N per axis; a power of two)
    spectral_samples: int = 8   # wavelengths white light splits into at dispersive glass
    aa: str = AA_STRATIFIED     # AA_STRATIFIED or AA_ADAPTIVE
    aa_threshold: float = 0.1   # adaptive: split where two corners differ by this much (POV-Ray's +A)
    aa_depth: int = 3           # adaptive: at most this many splits (POV-Ray's +R is aa_depth + 1)
    light_adaptive: int = -1    # -1: full N x N area-light grid; L >= 0: POV-Ray's `adaptive L`

    def __post_init__(self):
        for key in ("width", "height", "spp", "max_depth", "seed", "light_samples", "spectral_samples", "aa_depth",
                    "light_adaptive"):
            object.__setattr__(self, key, int(getattr(self, key)))
        object.__setattr__(self, "aa_threshold", float(self.aa_threshold))
        if self.aa not in (AA_STRATIFIED, AA_ADAPTIVE):
            raise SceneError(f"settings: aa must be {AA_STRATIFIED!r} or {AA_ADAPTIVE!r}, got {self.aa!r}")
        if not (math.isfinite(self.aa_threshold) and self.aa_threshold >= 0.0):
            raise SceneError(f"settings: aa_threshold must be finite and >= 0, got {self.aa_threshold}")
        if not 0 <= self.aa_depth <= MAX_AA_DEPTH:
            raise SceneError(f"settings: aa_depth must be in [0, {MAX_AA_DEPTH}], got {self.aa_depth}")
        if self.light_adaptive < -1:
            raise SceneError(f"settings: light_adaptive must be -1 (off) or >= 0, got {self.light_adaptive}")
        if self.width < 1 or self.height < 1:
            raise SceneError(f"settings: resolution must be positive, got {self.width}x{self.height}")
        n = int(round(self.spp ** 0.5))
        if self.spp < 1 or n * n != self.spp:
            raise SceneError(f"settings: spp must be a perfect square (1, 4, 9, 16, ...), got {self.spp}")
        if self.max_depth < 0:
            raise SceneError("settings: max_depth must be >= 0")
        if self.light_samples < 1:
            raise SceneError(f"settings: light_samples must be >= 1, got {self.light_samples}")
        if not 2 <= self.spectral_samples <= MAX_SPECTRAL_SAMPLES:
            raise SceneError(f"settings: spectral_samples must be in [2, {MAX_SPECTRAL_SAMPLES}], "
                             f"got {self.spectral_samples}")

    @property
    def samples_per_axis(self) -> int:
        return int(round(self.spp ** 0.5))


@dataclass(frozen=True)
class Atmosphere:
    """Constant exponential fog everywhere outside transparent objects (POV-Ray's ``fog_type 1``).

    A ray segment of length d outside every transparent object turns the radiance `in`
    arriving along it into

        a = max(exp(-d / distance), transmit)
        out = (1 - a) * color + a * ((1 - filter) + filter * color) * in

    (POV-Ray's rgbft fog colour: `filter` tints what is seen through the fog by the fog
    colour, `transmit` is the least share of it that always gets through). A ray that
    hits nothing has d = infinity: out = (1 - transmit) * color (the background is black).
    Shadow rays are not fogged. docs/shading.md, "Fog", has the SDL.
    """

    distance: float                  # D > 0: the length over which the fog thins light by 1/e
    color: np.ndarray                # (3,) linear Rec.709, >= 0
    filter: float = 0.0              # in [0, 1]
    transmit: float = 0.0            # in [0, 1]
    name: str = "fog"                # where it came from (for messages)

    def __post_init__(self):
        where = f"atmosphere {self.name}"
        d = float(self.distance)
        if not (np.isfinite(d) and d > 0):
            raise SceneError(f"{where}: distance must be positive and finite, got {self.distance!r}")
        object.__setattr__(self, "distance", d)
        color = _frozen(f"{where}: color", self.color, np.float64, (3,))
        if np.any(color < 0):
            raise SceneError(f"{where}: color must be >= 0, got {tuple(float(c) for c in color)}")
        object.__setattr__(self, "color", color)
        for key in ("filter", "transmit"):
            v = float(getattr(self, key))
            if not (np.isfinite(v) and 0.0 <= v <= 1.0):
                raise SceneError(f"{where}: {key} must be in [0, 1], got {getattr(self, key)!r}")
            object.__setattr__(self, key, v)


@dataclass(frozen=True)
class Scene:
    """Everything one frame needs: camera, geometry, materials, lights, settings, provenance."""

    camera: Camera
    shapes: Shapes
    meshes: Meshes
    materials: Materials
    lights: Lights
    settings: Settings = field(default_factory=Settings)
    source: str = ""                 # file the scene came from
    frame: float | None = None       # time code, None = Default
    up_axis: str = "Y"
    meters_per_unit: float = 0.01
    atmosphere: Atmosphere | None = None   # fog, or None (no fog)
    environment: Environment | None = None   # a DomeLight; None: escaping rays are black, no ambient
    textures: Textures = field(default_factory=Textures)

    def __post_init__(self):
        if self.atmosphere is not None and not isinstance(self.atmosphere, Atmosphere):
            raise SceneError("atmosphere: expected a tracer.scene.Atmosphere or None, "
                             f"got {type(self.atmosphere).__name__}")
        nm = len(self.materials)
        maps = self.materials.maps
        out = (maps < -1) | (maps >= len(self.textures))
        if np.any(out):
            i, slot = np.argwhere(out)[0]
            raise SceneError(f"material {self.materials.names[i]}: {MAP_INPUTS[slot]} texture index {maps[i, slot]} "
                             f"out of range [-1, {len(self.textures)})")
        _check_index("shapes.material", self.shapes.material, nm)
        for p in self.meshes.prototypes:
            _check_index(f"mesh {p.name}: material", p.material, nm)
        if self.environment is not None and not isinstance(self.environment, Environment):
            raise SceneError("environment: expected a tracer.scene.Environment or None")

    def replace(self, **changes) -> "Scene":
        """A copy with some fields replaced (dataclasses.replace, re-validated)."""
        import dataclasses
        return dataclasses.replace(self, **changes)

    def with_settings(self, **changes) -> "Scene":
        import dataclasses
        return self.replace(settings=dataclasses.replace(self.settings, **changes))
