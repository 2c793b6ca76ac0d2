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

    # -- materials --------------------------------------------------------
    def material(self, name: str = "", *, diffuse=(0.18, 0.18, 0.18), specular=(0.0, 0.0, 0.0),
                 use_specular_workflow=False, metallic=0.0, roughness=0.5, opacity=1.0,
                 ior=1.5, emissive=(0.0, 0.0, 0.0), dispersion=1.0) -> int:
        """Add a material (UsdPreviewSurface inputs, its defaults; dispersion: POV-Ray's violet/red ior
        ratio, 1 = none) and return its index."""
        self._materials.append(dict(diffuse=diffuse, specular=specular,
                                    use_specular_workflow=use_specular_workflow, metallic=metallic,
                                    roughness=roughness, opacity=opacity, ior=ior, emissive=emissive,
                                    dispersion=dispersion))
        self._material_names.append(name or f"material{len(self._materials) - 1}")
        return len(self._materials) - 1

    @property
    def material_count(self) -> int:
        return len(self._materials)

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
    def prototype(self, points, triangles, material=0, corner_normals=None, corner_uvs=None, name="") -> int:
        """Add a mesh prototype; `material` is one index or one per triangle."""
        tri = np.asarray(triangles, dtype=np.int32).reshape(-1, 3)
        mat = np.broadcast_to(np.asarray(material, dtype=np.int32), (len(tri),))
        self._prototypes.append(S.MeshPrototype(
            points=np.asarray(points, dtype=np.float64).reshape(-1, 3), triangles=tri,
            corner_normals=np.zeros((0, 3, 3)) if corner_normals is None else corner_normals,
            corner_uvs=np.zeros((0, 3, 2)) if corner_uvs is None else corner_uvs,
            material=mat, name=name or f"mesh{len(self._prototypes)}"))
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
    def point_light(self, position, radiance=(1, 1, 1), radius=0.0, normalize=False,
                    fade_distance=1e-4, name="") -> int:
        self._lights.append(dict(kind=S.POINT_LIGHT, position=position, direction=(0, 0, -1),
                                 radiance=radiance, radius=radius, angle=0.0, normalize=normalize,
                                 fade_distance=fade_distance, name=name or f"light{len(self._lights)}"))
        return len(self._lights) - 1

    def distant_light(self, direction, radiance=(1, 1, 1), angle=0.0, normalize=False,
                      fade_distance=1e-4, name="") -> int:
        d = np.asarray(direction, dtype=np.float64)
        self._lights.append(dict(kind=S.DISTANT_LIGHT, position=(0, 0, 0), direction=d / np.linalg.norm(d),
                                 radiance=radiance, radius=0.0, angle=angle, normalize=normalize,
                                 fade_distance=fade_distance, name=name or f"light{len(self._lights)}"))
        return len(self._lights) - 1

    @property
    def light_count(self) -> int:
        return len(self._lights)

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
            dispersion=[m["dispersion"] for m in mats])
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
                names=[l["name"] for l in L])
        else:
            lights = S.Lights.empty()
        return S.Scene(camera=camera, shapes=shapes, meshes=meshes, materials=materials, lights=lights,
                       settings=settings or S.Settings(), **scene_kw)
