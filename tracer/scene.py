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

from dataclasses import dataclass, field

import numpy as np


class SceneError(ValueError):
    """A scene that violates an invariant of this module (names the offender)."""


# Analytic shape kinds (object space, axis +Z).
SPHERE = 0   # params: (radius, -, -, -)
BOX = 1      # params: (half_x, half_y, half_z, -)
FRUSTUM = 2  # params: (radius_bottom at z=-h, radius_top at z=+h, h, -); closed caps; cylinder and cone
CAPSULE = 3  # params: (radius, h, -, -): cylinder |z|<=h plus hemispherical caps at z=+-h
SHAPE_KIND_NAMES = {SPHERE: "sphere", BOX: "box", FRUSTUM: "frustum", CAPSULE: "capsule"}

# Light kinds.
POINT_LIGHT = 0    # SphereLight (treated as a point in this version)
DISTANT_LIGHT = 1  # DistantLight
LIGHT_KIND_NAMES = {POINT_LIGHT: "sphere", DISTANT_LIGHT: "distant"}

PERSPECTIVE = 0
ORTHOGRAPHIC = 1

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
    #: (M,) POV-Ray's `dispersion`: the ratio of the ior at the violet end of the visible range to the
    #: ior at the red end (1 = none); a scalar applies to every row. See tracer.dispersion.
    dispersion: np.ndarray = 1.0

    def __post_init__(self):
        m = len(np.asarray(self.metallic))
        disp = np.asarray(self.dispersion, dtype=np.float64)
        object.__setattr__(self, "dispersion", np.full(m, float(disp)) if disp.ndim == 0 else disp)
        for key, shape, dt in (("diffuse", (m, 3), np.float64), ("specular", (m, 3), np.float64),
                               ("use_specular_workflow", (m,), np.bool_), ("metallic", (m,), np.float64),
                               ("roughness", (m,), np.float64), ("opacity", (m,), np.float64),
                               ("ior", (m,), np.float64), ("emissive", (m, 3), np.float64)):
            object.__setattr__(self, key, _frozen(f"materials.{key}", getattr(self, key), dt, shape))
        object.__setattr__(self, "names", _names("materials", self.names, m))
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
    for a faceted mesh; corner_uvs (T,3,2) likewise, or (0,3,2).
    """

    points: np.ndarray          # (V,3)
    triangles: np.ndarray       # (T,3) int32 indices into points
    corner_normals: np.ndarray  # (T,3,3) or (0,3,3)
    corner_uvs: np.ndarray      # (T,3,2) or (0,3,2)
    material: np.ndarray        # (T,) int32
    name: str = ""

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

    def __post_init__(self):
        n = len(np.asarray(self.kind))
        object.__setattr__(self, "kind", _frozen("lights.kind", self.kind, np.int32, (n,)))
        for key, shape in (("position", (n, 3)), ("direction", (n, 3)), ("radiance", (n, 3)),
                           ("radius", (n,)), ("angle", (n,)), ("fade_distance", (n,))):
            object.__setattr__(self, key, _frozen(f"lights.{key}", getattr(self, key), np.float64, shape))
        object.__setattr__(self, "normalize", _frozen("lights.normalize", self.normalize, np.bool_, (n,)))
        object.__setattr__(self, "names", _names("lights", self.names, n))
        for i in range(n):
            if int(self.kind[i]) not in LIGHT_KIND_NAMES:
                raise SceneError(f"light {self.names[i]}: unknown kind {int(self.kind[i])}")
            if self.fade_distance[i] <= 0:
                raise SceneError(f"light {self.names[i]}: fade_distance must be positive")
            if int(self.kind[i]) == DISTANT_LIGHT and abs(np.linalg.norm(self.direction[i]) - 1) > 1e-6:
                raise SceneError(f"light {self.names[i]}: direction is not a unit vector")

    @staticmethod
    def empty() -> "Lights":
        z = np.zeros(0)
        return Lights(z, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), z, z, z.astype(bool), z, ())

    def __len__(self):
        return len(self.kind)


@dataclass(frozen=True)
class Settings:
    """Everything that changes pixels apart from the scene content.

    spp is a perfect square n*n: stratified n x n sub-pixel centres, box filter.
    max_depth: bounces after the camera hit (POV-Ray max_trace_level = max_depth + 1);
    a path cut off by it contributes black.
    spectral_samples: wavelengths a white ray splits into at a dispersive surface (POV-Ray's
    dispersion_samples; tracer.dispersion), 2 ... MAX_SPECTRAL_SAMPLES.
    """

    width: int = 320
    height: int = 240
    spp: int = 1
    max_depth: int = 5
    seed: int = 0
    spectral_samples: int = 8

    def __post_init__(self):
        for key in ("width", "height", "spp", "max_depth", "seed", "spectral_samples"):
            object.__setattr__(self, key, int(getattr(self, key)))
        if self.width < 1 or self.height < 1:
            raise SceneError(f"settings: resolution must be positive, got {self.width}x{self.height}")
        n = int(round(self.spp ** 0.5))
        if self.spp < 1 or n * n != self.spp:
            raise SceneError(f"settings: spp must be a perfect square (1, 4, 9, 16, ...), got {self.spp}")
        if self.max_depth < 0:
            raise SceneError("settings: max_depth must be >= 0")
        if not 2 <= self.spectral_samples <= MAX_SPECTRAL_SAMPLES:
            raise SceneError(f"settings: spectral_samples must be in [2, {MAX_SPECTRAL_SAMPLES}], "
                             f"got {self.spectral_samples}")

    @property
    def samples_per_axis(self) -> int:
        return int(round(self.spp ** 0.5))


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

    def __post_init__(self):
        nm = len(self.materials)
        _check_index("shapes.material", self.shapes.material, nm)
        for p in self.meshes.prototypes:
            _check_index(f"mesh {p.name}: material", p.material, nm)

    def replace(self, **changes) -> "Scene":
        """A copy with some fields replaced (dataclasses.replace, re-validated)."""
        import dataclasses
        return dataclasses.replace(self, **changes)

    def with_settings(self, **changes) -> "Scene":
        import dataclasses
        return self.replace(settings=dataclasses.replace(self.settings, **changes))
