"""A mutable builder for `tracer.scene.Scene`: collect shapes, meshes, materials, lights, then freeze.

Used by `usd_io` (one prim at a time), by tests and benchmarks (scenes written in
Python), so there is one place that turns lists into the scene's arrays.
"""

from __future__ import annotations

import numpy as np

from tracer import scene as S


def translate(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scale(s) -> np.ndarray:
    return np.diag([*np.broadcast_to(np.asarray(s, dtype=np.float64), (3,)), 1.0])


def rotate(axis, degrees: float) -> np.ndarray:
    """Right-handed rotation about `axis` (column-vector convention)."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    th = np.radians(degrees)
    c, s = np.cos(th), np.sin(th)
    x, y, z = a
    r = np.array([[c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                  [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
                  [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)]])
    m = np.eye(4)
    m[:3, :3] = r
    return m


def look_at_camera(eye, target, up=(0.0, 1.0, 0.0), **kw) -> S.Camera:
    """A camera at `eye` looking at `target` (keyword arguments go to `Camera`)."""
    eye = np.asarray(eye, dtype=np.float64)
    f = np.asarray(target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, np.asarray(up, dtype=np.float64))
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    return S.Camera(eye=eye, right=r, up=u, forward=f, **kw)


def _inverse(xform: np.ndarray, what: str) -> np.ndarray:
    """Inverse of an object-to-world matrix, or SceneError naming `what` if it is singular."""
    xform = np.asarray(xform, dtype=np.float64)
    if xform.shape != (4, 4) or not np.all(np.isfinite(xform)):
        raise S.SceneError(f"{what}: transform must be a finite 4x4 matrix")
    try:
        inv = np.linalg.inv(xform)
    except np.linalg.LinAlgError:
        inv = None
    if inv is None or not np.all(np.isfinite(inv)) or not np.allclose(inv @ xform, np.eye(4), atol=1e-8):
        raise S.SceneError(f"{what}: transform is singular (zero scale?)")
    return inv


class SceneBuilder:
    """Accumulates scene content; `build()` returns the frozen `Scene`."""

    def __init__(self):
        self._materials: list[dict] = []
        self._material_names: list[str] = []
        self._shapes: list[tuple] = []
        self._prototypes: list[S.MeshPrototype] = []
        self._instances: list[tuple] = []
        self._lights: list[dict] = []
        self._environment: S.Environment | None = None
        self._textures: list[dict] = []

    # -- materials --------------------------------------------------------
    def material(self, name: str = "", *, diffuse=(0.18, 0.18, 0.18), specular=(0.0, 0.0, 0.0),
                 use_specular_workflow=False, metallic=0.0, roughness=0.5, opacity=1.0,
                 ior=1.5, emissive=(0.0, 0.0, 0.0), diffuse_texture=-1,
                 dispersion=1.0, maps=None, opacity_threshold=0.0) -> int:
        """Add a material (UsdPreviewSurface inputs, its defaults) and return its index.

        maps: {S.MAP_* slot: row of `texture()`} driving those inputs; diffuse_texture: the same for
        diffuseColor alone (-1 none). The constant input (`diffuse`, `roughness`, ...) is what is used
        where a texture cannot apply (no texture coordinates); dispersion: POV-Ray's violet/red ior
        ratio, 1 = none; opacity_threshold: > 0 a cut-out (UsdPreviewSurface opacityThreshold)."""
        row = np.full(S.MAP_COUNT, -1, dtype=np.int64)
        row[S.MAP_DIFFUSE] = int(diffuse_texture)
        for slot, k in (maps or {}).items():
            row[int(slot)] = int(k)
        self._materials.append(dict(diffuse=diffuse, specular=specular,
                                    use_specular_workflow=use_specular_workflow, metallic=metallic,
                                    roughness=roughness, opacity=opacity, ior=ior, emissive=emissive,
                                    maps=row, dispersion=dispersion, opacity_threshold=float(opacity_threshold)))
        self._material_names.append(name or f"material{len(self._materials) - 1}")
        return len(self._materials) - 1

    @property
    def material_count(self) -> int:
        return len(self._materials)

    # -- textures ---------------------------------------------------------
    def texture(self, pixels, wrap_s=S.WRAP_REPEAT, wrap_t=S.WRAP_REPEAT, scale=(1.0, 1.0, 1.0),
                bias=(0.0, 0.0, 0.0), path: str = "", name: str = "", uv_transform=None,
                signed: bool = False) -> int:
        """Add a decoded texture (linear (H,W,3), row 0 = top of the image); returns its row.
        uv_transform: (2,3) affine st -> A st + t (None: identity); signed: texels keep their sign."""
        self._textures.append(dict(pixels=np.asarray(pixels, dtype=np.float64), wrap_s=int(wrap_s),
                                   wrap_t=int(wrap_t), scale=tuple(scale), bias=tuple(bias),
                                   uv_transform=np.eye(2, 3) if uv_transform is None else uv_transform,
                                   signed=bool(signed),
                                   path=path or f"texture{len(self._textures)}",
                                   name=name or f"texture{len(self._textures)}"))
        return len(self._textures) - 1

    # -- analytic shapes --------------------------------------------------
    def shape(self, kind: int, params, xform=None, material: int = 0, name: str = "") -> int:
        xform = np.eye(4) if xform is None else np.asarray(xform, dtype=np.float64)
        name = name or f"shape{len(self._shapes)}"
        p = np.zeros(4)
        p[: len(params)] = params
        self._shapes.append((kind, p, xform, _inverse(xform, f"shape {name}"), material, name))
        return len(self._shapes) - 1

    def sphere(self, center=(0, 0, 0), radius=1.0, material=0, name="", xform=None) -> int:
        x = translate(center) if xform is None else np.asarray(xform) @ translate(center)
        return self.shape(S.SPHERE, (radius,), x, material, name)

    def box(self, half=(1, 1, 1), xform=None, material=0, name="") -> int:
        return self.shape(S.BOX, tuple(np.broadcast_to(half, (3,))), xform, material, name)

    def frustum(self, radius_bottom=1.0, radius_top=1.0, half_height=1.0, xform=None, material=0, name="") -> int:
        return self.shape(S.FRUSTUM, (radius_bottom, radius_top, half_height), xform, material, name)

    def capsule(self, radius=0.5, half_height=0.5, xform=None, material=0, name="") -> int:
        return self.shape(S.CAPSULE, (radius, half_height), xform, material, name)

    # -- meshes -----------------------------------------------------------
    def prototype(self, points, triangles, material=0, corner_normals=None, corner_uvs=None, name="",
                  corner_colours=None) -> int:
        """Add a mesh prototype; `material` is one index or one per triangle."""
        tri = np.asarray(triangles, dtype=np.int32).reshape(-1, 3)
        mat = np.broadcast_to(np.asarray(material, dtype=np.int32), (len(tri),))
        self._prototypes.append(S.MeshPrototype(
            points=np.asarray(points, dtype=np.float64).reshape(-1, 3), triangles=tri,
            corner_normals=np.zeros((0, 3, 3)) if corner_normals is None else corner_normals,
            corner_uvs=np.zeros((0, 3, 2)) if corner_uvs is None else corner_uvs,
            material=mat, name=name or f"mesh{len(self._prototypes)}", corner_colours=corner_colours))
        return len(self._prototypes) - 1

    def instance(self, prototype: int, xform=None, name="") -> int:
        xform = np.eye(4) if xform is None else np.asarray(xform, dtype=np.float64)
        name = name or self._prototypes[prototype].name
        self._instances.append((prototype, xform, _inverse(xform, f"mesh instance {name}"), name))
        return len(self._instances) - 1

    def mesh(self, points, triangles, material=0, xform=None, name="", **kw) -> int:
        """A mesh drawn once: prototype plus one instance."""
        return self.instance(self.prototype(points, triangles, material, name=name, **kw), xform, name)

    # -- lights -----------------------------------------------------------
    def _light(self, kind, position, direction, radiance, name, *, radius=0.0, angle=0.0, normalize=False,
               fade_distance=1e-4, width=0.0, height=0.0, u_axis=(1, 0, 0), v_axis=(0, 1, 0),
               treat_as_point=False, cone_angle=np.pi, cone_softness=0.0, focus=0.0) -> int:
        d = np.asarray(direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        self._lights.append(dict(kind=kind, position=position, direction=d, radiance=radiance, radius=radius,
                                 angle=angle, normalize=normalize, fade_distance=fade_distance,
                                 width=width, height=height, u_axis=u_axis, v_axis=v_axis,
                                 treat_as_point=treat_as_point, cone_angle=cone_angle,
                                 cone_softness=cone_softness, focus=focus,
                                 name=name or f"light{len(self._lights)}"))
        return len(self._lights) - 1

    def point_light(self, position, radiance=(1, 1, 1), radius=0.0, normalize=False,
                    fade_distance=1e-4, name="", direction=(0, 0, -1), **kw) -> int:
        """A SphereLight (an area light when radius > 0, unless treat_as_point=True)."""
        return self._light(S.POINT_LIGHT, position, direction, radiance, name, radius=radius,
                           normalize=normalize, fade_distance=fade_distance, **kw)

    def distant_light(self, direction, radiance=(1, 1, 1), angle=0.0, normalize=False,
                      fade_distance=1e-4, name="") -> int:
        return self._light(S.DISTANT_LIGHT, (0, 0, 0), direction, radiance, name, angle=angle,
                           normalize=normalize, fade_distance=fade_distance)

    def rect_light(self, position, width, height, radiance=(1, 1, 1), u_axis=(1, 0, 0), v_axis=(0, 1, 0),
                   normalize=False, fade_distance=1e-4, name="", **kw) -> int:
        """A one-sided RectLight (width along u_axis) emitting along the light's -Z = -(u_axis x v_axis)."""
        d = -np.cross(np.asarray(u_axis, float), np.asarray(v_axis, float))
        return self._light(S.RECT_LIGHT, position, d, radiance, name, width=width, height=height,
                           u_axis=u_axis, v_axis=v_axis, normalize=normalize, fade_distance=fade_distance, **kw)

    def disk_light(self, position, radius, radiance=(1, 1, 1), u_axis=(1, 0, 0), v_axis=(0, 1, 0),
                   normalize=False, fade_distance=1e-4, name="", **kw) -> int:
        """A one-sided DiskLight emitting along the light's -Z = -(u_axis x v_axis)."""
        d = -np.cross(np.asarray(u_axis, float), np.asarray(v_axis, float))
        return self._light(S.DISK_LIGHT, position, d, radiance, name, radius=radius, u_axis=u_axis,
                           v_axis=v_axis, normalize=normalize, fade_distance=fade_distance, **kw)

    @property
    def light_count(self) -> int:
        return len(self._lights)

    # -- environment (DomeLight) ------------------------------------------
    def environment(self, radiance=(1, 1, 1), texture=None, texture_path="", rotation=None,
                    name="environment") -> S.Environment:
        """Set the scene's one environment (a later call replaces it; usd_io warns about extra domes)."""
        self._environment = S.Environment(radiance=radiance, texture=texture, texture_path=texture_path,
                                          rotation=np.eye(3) if rotation is None else rotation, name=name)
        return self._environment

    @property
    def has_environment(self) -> bool:
        return self._environment is not None

    # -- freeze -----------------------------------------------------------
    def build(self, camera: S.Camera, settings: S.Settings | None = None, **scene_kw) -> S.Scene:
        if not self._materials:
            self.material("default")
        mats = self._materials
        materials = S.Materials(
            diffuse=[m["diffuse"] for m in mats], specular=[m["specular"] for m in mats],
            use_specular_workflow=[m["use_specular_workflow"] for m in mats],
            metallic=[m["metallic"] for m in mats], roughness=[m["roughness"] for m in mats],
            opacity=[m["opacity"] for m in mats], ior=[m["ior"] for m in mats],
            emissive=[m["emissive"] for m in mats], names=self._material_names,
            maps=np.array([m["maps"] for m in mats]).reshape(-1, S.MAP_COUNT),
            dispersion=[m["dispersion"] for m in mats],
            opacity_threshold=[m["opacity_threshold"] for m in mats])
        t = self._textures
        textures = S.Textures(
            pixels=tuple(x["pixels"] for x in t), wrap_s=[x["wrap_s"] for x in t],
            wrap_t=[x["wrap_t"] for x in t], scale=np.array([x["scale"] for x in t]).reshape(-1, 3),
            bias=np.array([x["bias"] for x in t]).reshape(-1, 3), paths=[x["path"] for x in t],
            names=[x["name"] for x in t],
            uv_transform=np.array([x["uv_transform"] for x in t], dtype=np.float64).reshape(-1, 2, 3),
            signed=[x["signed"] for x in t])
        if self._shapes:
            k, p, x, inv, mat, names = zip(*self._shapes)
            shapes = S.Shapes(np.array(k), np.array(p), np.array(x), np.array(inv), np.array(mat), names)
        else:
            shapes = S.Shapes.empty()
        if self._instances:
            proto, x, inv, names = zip(*self._instances)
            meshes = S.Meshes(tuple(self._prototypes), np.array(proto), np.array(x), np.array(inv), names)
        else:
            meshes = S.Meshes(tuple(self._prototypes), np.zeros(0), np.zeros((0, 4, 4)), np.zeros((0, 4, 4)), ())
        if self._lights:
            L = self._lights
            lights = S.Lights(
                kind=[l["kind"] for l in L], position=[l["position"] for l in L],
                direction=[l["direction"] for l in L], radiance=[l["radiance"] for l in L],
                radius=[l["radius"] for l in L], angle=[l["angle"] for l in L],
                normalize=[l["normalize"] for l in L], fade_distance=[l["fade_distance"] for l in L],
                names=[l["name"] for l in L], **{key: [l[key] for l in L] for key in (
                    "width", "height", "u_axis", "v_axis", "treat_as_point", "cone_angle", "cone_softness",
                    "focus")})
        else:
            lights = S.Lights.empty()
        scene_kw.setdefault("environment", self._environment)
        return S.Scene(camera=camera, shapes=shapes, meshes=meshes, materials=materials, lights=lights,
                       settings=settings or S.Settings(), textures=textures, **scene_kw)
