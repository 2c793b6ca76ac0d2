"""POV-Ray against the shading contract (docs/shading.md), number by number.

Each check builds a small scene, computes what docs/shading.md says the pixels
must be (numpy, from tracer.material_terms / tracer.light_terms), renders it with
POV-Ray and compares to 1e-3 relative (POV-Ray's EXR is half float, 2^-11).
Orthographic cameras keep the view direction constant, so the expectation is
closed-form. `CHECKS` maps a name to a function returning (pov, expected); the
tests assert on them and `python tests/pov_export/test_pov_contract.py` prints them.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from pov_export import export_warnings, render_povray
from povtest import assert_close, blinn, fresnel, needs_povray, ortho_camera, pixel_rays
from tracer.builder import SceneBuilder, rotate, translate
from tracer.light_terms import light_terms
from tracer.material_terms import material_terms
from tracer.scene import Settings

W, H = 64, 48
UP = np.array([0.0, 0.0, 1.0])   # the floor's normal and the direction to the orthographic viewer
WALL = np.array([0.8, 0.5, 0.3])  # emission of the lit-by-nothing backdrops


def _render(builder, camera, **settings):
    scene = builder.build(camera, Settings(width=W, height=H, **settings))
    return scene, render_povray(scene, threads=2).image


def _floor_scene(light: str, roughness: float):
    """Diffuse floor (top face z = 0) under one light, seen from +z by an orthographic camera."""
    b = SceneBuilder()
    b.material("floor", diffuse=(0.6, 0.4, 0.2), roughness=roughness)
    b.box((20, 20, 1), xform=translate((0, 0, -1)))
    if light == "point":
        b.point_light((1.0, 0.5, 3.0), radiance=(50.0, 40.0, 30.0), fade_distance=0.01)
    else:
        b.distant_light((0.3, -0.2, -1.0), radiance=(2.0, 3.0, 4.0))
    cam = ortho_camera(W, H)
    scene, image = _render(b, cam, max_depth=3)
    origins, dirs = pixel_rays(cam, W, H)
    p = origins - (origins[..., 2] / dirs[..., 2])[..., None] * dirs  # hits on z = 0
    m, lt = material_terms(scene.materials), light_terms(scene.lights)
    if light == "point":
        to_light = scene.lights.position[0] - p
        d = np.linalg.norm(to_light, axis=-1, keepdims=True)
        L = to_light / d
        C = lt.intensity[0] / (np.pi * (scene.lights.fade_distance[0] ** 2 + d ** 2))
    else:
        L = np.broadcast_to(-scene.lights.direction[0], p.shape)
        C = lt.irradiance[0] / np.pi
    expected = m.albedo[0] * C * (L @ UP)[..., None] + m.highlight[0] * blinn(UP, L, UP, m.exponent[0])[..., None] * C
    return image, expected, (scene, m, C)


def check_point_light():
    """rho C (N.L) + ks (N.H)^n C with C = J / (pi (fd^2 + d^2)), every pixel."""
    image, expected, _ = _floor_scene("point", 0.5)
    return image, expected


def check_distant_light():
    """rho C (N.L) + highlight with C = E / pi, every pixel."""
    image, expected, _ = _floor_scene("distant", 0.5)
    return image, expected


def check_highlight_peak():
    """Roughness 0.3 (n = 245): the brightest pixel is the mirror point, worth rho C N.L + ks C."""
    image, expected, _ = _floor_scene("point", 0.3)
    k = np.unravel_index(np.argmax(image.sum(axis=-1)), image.shape[:2])
    assert k == np.unravel_index(np.argmax(expected.sum(axis=-1)), expected.shape[:2])
    return image, expected


def _mirror(material: dict, tilt: float, max_depth: int = 3):
    """A plate tilted by `tilt` degrees inside an emissive sphere (WALL); returns the centre pixels."""
    b = SceneBuilder()
    b.material("wall", diffuse=(0.5, 0.5, 0.5), emissive=WALL)
    plate = b.material("plate", **material)
    b.box((30, 30, 0.1), xform=rotate((1, 0, 0), tilt) @ translate((0, 0, -0.1)), material=plate)
    b.sphere((0, 0, 0), 100.0, material=0)
    scene, image = _render(b, ortho_camera(W, H, eye=(0, 0, 5)), max_depth=max_depth)
    return image[H // 2 - 2:H // 2 + 3, W // 2 - 2:W // 2 + 3], material_terms(scene.materials), 1


def check_schlick_mirror():
    """Opaque dielectric, roughness 0.1 (g = 0.8): R = g (F0 + (F90 - F0)(1 - cos)^5) at cos = 1, 0.5, cos 30."""
    pov, expected = [], []
    for tilt in (0.0, 30.0, 60.0):
        image, m, i = _mirror(dict(diffuse=(0.2, 0.3, 0.4), roughness=0.1, ior=1.5), tilt)
        c = np.cos(np.radians(tilt))
        r = m.gloss[i] * (m.f0[i] + (m.f90[i] - m.f0[i]) * (1 - c) ** 5)
        pov.append(image)
        expected.append(np.broadcast_to(r * WALL, image.shape))
    return np.array(pov), np.array(expected)


def check_metal_mirror_and_depth_cutoff():
    """Metallic 1, roughness 0: R = diffuseColor; max_depth 0 cuts the mirror ray to black, max_depth 1 does not."""
    metal = dict(diffuse=(0.9, 0.8, 0.7), metallic=1.0, roughness=0.0)
    cut, m, i = _mirror(metal, 20.0, max_depth=0)
    seen, _, _ = _mirror(metal, 20.0, max_depth=1)
    return np.array([cut, seen]), np.array([np.zeros(cut.shape), np.broadcast_to(m.f0[i] * WALL, seen.shape)])


def _slab(material: dict, tilt: float, max_depth: int):
    """A slab (|z| <= 0.5, tilted about x) over an emissive floor far below; returns centre pixel and terms."""
    b = SceneBuilder()
    slab = b.material("slab", **material)
    b.material("wall", diffuse=(0.0, 0.0, 0.0), emissive=WALL)
    b.box((30, 30, 0.5), xform=rotate((1, 0, 0), tilt), material=slab)
    b.box((200, 200, 1), xform=translate((0, 0, -40)), material=1)
    scene, image = _render(b, ortho_camera(W, H, eye=(0, 0, 5)), max_depth=max_depth)
    return image[H // 2, W // 2], material_terms(scene.materials)


def check_glass_slab():
    """Exact Fresnel through a slab: sum over k of T^2 (R^2)^k WALL, T = (1-op)(1-gF), cut where 3+2k > max_depth+1."""
    pov, expected = [], []
    for tilt, opacity, roughness, depth in ((0, 0.0, 0.0, 10), (45, 0.0, 0.0, 10), (30, 0.3, 0.2, 10),
                                            (45, 0.0, 0.0, 2), (45, 0.0, 0.0, 4)):
        value, m = _slab(dict(diffuse=(0.2, 0.3, 0.4), opacity=opacity, roughness=roughness, ior=1.5), tilt, depth)
        r = m.gloss[0] * fresnel(np.cos(np.radians(tilt)), 1.5)
        t = (1 - opacity) * (1 - r)
        pov.append(value)
        expected.append(sum(t * t * (r * r) ** k * WALL for k in range(20) if 3 + 2 * k <= depth + 1))
    return np.array(pov), np.array(expected)


def check_total_internal_reflection():
    """A 45-45-90 glass prism (closed mesh): in through a leg, totally reflected at the hypotenuse (weight 1), out."""
    pov, expected = [], []
    for opacity, roughness in ((0.0, 0.0), (0.3, 0.2)):
        b = SceneBuilder()
        glass = b.material("glass", opacity=opacity, roughness=roughness, ior=1.5)
        b.material("wall", diffuse=(0.0, 0.0, 0.0), emissive=WALL)
        section = [(-1.0, 0.0), (1.0, 0.0), (1.0, -2.0)]  # (y, z): entry face z = 0, exit face y = 1
        pts = np.array([(x, y, z) for x in (-10.0, 10.0) for y, z in section])
        tris = [(0, 1, 2), (3, 5, 4), (0, 3, 4), (0, 4, 1), (1, 4, 5), (1, 5, 2), (2, 5, 3), (2, 3, 0)]
        b.mesh(pts, tris, material=glass, name="/World/Prism")
        b.box((100, 1, 100), xform=translate((0, 30, 0)), material=1)
        scene, image = _render(b, ortho_camera(W, H, eye=(0, 0, 5), film_width=1.0), max_depth=3)
        m = material_terms(scene.materials)
        t = (1 - opacity) * (1 - m.gloss[0] * fresnel(1.0, 1.5))  # normal incidence in and out
        pov.append(image[H // 2, W // 2])
        expected.append(t * 1.0 * t * WALL)
    return np.array(pov), np.array(expected)


def check_transparent_shadow():
    """Shadow rays multiply by (1 - opacity) per crossing, no Fresnel: opacity 0.5, 0 (none) and 1 (black)."""
    pov, expected = [], []
    lo, hi = np.array([-2.5, -1.0, 1.0]), np.array([-0.5, 1.0, 1.5])
    for opacity in (0.5, 0.0, 1.0):
        b = SceneBuilder()
        b.material("floor", diffuse=(0.6, 0.5, 0.4))
        occluder = b.material("occluder", diffuse=(0.1, 0.9, 0.1), opacity=opacity, ior=1.5)
        b.box((20, 20, 1), xform=translate((0, 0, -1)))
        b.box((hi - lo) / 2, xform=translate((lo + hi) / 2), material=occluder)
        b.distant_light((-0.6, 0.0, -1.0), radiance=(3.0, 3.0, 3.0))
        cam = ortho_camera(W, H)
        scene, image = _render(b, cam, max_depth=3)
        m, lt = material_terms(scene.materials), light_terms(scene.lights)
        L, C = -scene.lights.direction[0], lt.irradiance[0] / np.pi
        lit = m.albedo[0] * C * (L @ UP) + m.highlight[0] * blinn(UP, L, UP, m.exponent[0]) * C
        classes = [_shadow_class(pixel_rays(cam, W, H, offset)[0], L, lo, hi)
                   for offset in ((0.5, 0.5), (0, 0), (1, 0), (0, 1), (1, 1))]
        clean = np.all([c == classes[0] for c in classes], axis=0) & (classes[0] >= 0)  # away from edges
        assert clean[classes[0] == 1].sum() > 50
        shade = np.where(classes[0] == 1, (1 - opacity) ** 2, 1.0)[..., None] * lit
        pov.append(image[clean])
        expected.append(shade[clean])
    return np.concatenate(pov), np.concatenate(expected)


def _shadow_class(origins, L, lo, hi):
    """Per floor point under each ray: -1 the camera sees the occluder, 1 in its shadow, 0 lit."""
    p = origins.copy()
    p[..., 2] = 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - p) / L, (hi - p) / L
    inside = (p >= lo) & (p <= hi)
    t_near = np.where(L == 0, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)).max(axis=-1)
    t_far = np.where(L == 0, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)).min(axis=-1)
    shadow = (t_near <= t_far) & (t_far > 0)
    seen = (p[..., 0] >= lo[0]) & (p[..., 0] <= hi[0]) & (p[..., 1] >= lo[1]) & (p[..., 1] <= hi[1])
    return np.where(seen, -1, shadow.astype(int))


EMISSIVE = {  # material, lit by a distant light?
    "opaque rho>0": (dict(diffuse=(0.5, 0.2, 0.1), emissive=(0.3, 0.6, 0.9)), False),
    "opaque rho=0 in one channel": (dict(diffuse=(0.5, 0.0, 0.0), emissive=(0.3, 0.6, 0.9)), False),
    "opaque rho=0": (dict(diffuse=(0.0, 0.0, 0.0), emissive=(0.3, 0.6, 0.9)), False),
    "opaque rho=0, lit, highlight": (dict(diffuse=(0.5, 0.0, 0.2), emissive=(0.3, 0.6, 0.0), roughness=0.3), True),
    "transparent rho=0, lit": (dict(diffuse=(0.5, 0.0, 0.2), emissive=(0.3, 0.6, 0.0), opacity=0.5, ior=1.5), True),
    "transparent rho>0, lit": (dict(diffuse=(0.5, 0.4, 0.2), emissive=(0.3, 0.6, 0.1), opacity=0.3, ior=1.5), True),
    "transparent rho=0, glossy, lit": (dict(diffuse=(0.5, 0.0, 0.2), emissive=(0.3, 0.6, 0.0), opacity=0.4,
                                            roughness=0.1, ior=1.5), True),
}


def check_emission():
    """opacity (e + rho C N.L) + ks (N.H)^n C at each face of a slab (|z| <= 0.5) over an emissive floor.

    Ray levels: 1 front face, 2 back face (from inside; lit through the front face, shadow factor 1-op),
    3 floor (lit through both faces) or front face from inside (unlit: N.L < 0), and so on up to 7.
    """
    pov, expected = [], []
    light = np.array([0.3, 0.2, -1.0]) / np.linalg.norm([0.3, 0.2, -1.0])
    for material, lit in EMISSIVE.values():
        b = SceneBuilder()
        b.material("m", **material)
        b.material("wall", diffuse=(0.0, 0.0, 0.0), emissive=WALL)
        b.box((20, 20, 0.5))
        b.box((100, 100, 1), xform=translate((0, 0, -40)), material=1)
        if lit:
            b.distant_light(light, radiance=(2.0, 2.0, 2.0))
        scene, image = _render(b, ortho_camera(W, H), max_depth=6)
        m = material_terms(scene.materials)
        C = light_terms(scene.lights).irradiance[0] / np.pi if lit else np.zeros(3)
        op, levels = m.opacity[0], 7
        r = m.gloss[0] * fresnel(1.0, 1.5) if m.transparent[0] else 0.0
        t = (1 - op) * (1 - r)

        def lit_face(j, shadow):  # material j facing +z (the viewer), light through `shadow`
            c = C * shadow
            return (m.opacity[j] * (m.emission[j] + m.albedo[j] * c * (-light @ UP))
                    + m.highlight[j] * blinn(UP, -light, UP, m.exponent[j]) * c)

        def inside(level, face):  # value of a ray inside the slab hitting `face` at `level`
            if level > levels:
                return 0.0
            if face == "back":
                floor = lit_face(1, (1 - op) ** 2) if level + 1 <= levels else 0.0
                return lit_face(0, 1 - op) + t * floor + r * inside(level + 1, "front")
            return op * m.emission[0] + r * inside(level + 1, "back")  # front face from inside: N.L < 0

        value = lit_face(0, 1.0) + (t * inside(2, "back") if m.transparent[0] else 0.0)
        pov.append(image[H // 2, W // 2])
        expected.append(value)
    return np.array(pov), np.array(expected)


def check_glass_inside_enclosing_backdrop():
    """The glass slab inside an emissive sphere around the camera: contract R + T^2 at max_depth 2.

    Without the exporter's thin shell (pov_export.shapes.shell_around_camera) POV-Ray gives
    R + T = 1.0 WALL here instead of 0.9523 WALL: it zeroes Fresnel where rays leave glass
    when a solid encloses the camera.
    """
    b = SceneBuilder()
    b.material("wall", diffuse=(0.5, 0.5, 0.5), emissive=WALL)
    glass = b.material("glass", opacity=0.0, roughness=0.0, ior=1.5)
    b.box((30, 30, 0.5), xform=rotate((1, 0, 0), 45), material=glass)
    b.sphere((0, 0, 0), 100.0, material=0, name="/World/Backdrop")
    scene, image = _render(b, ortho_camera(W, H, eye=(0, 0, 5)), max_depth=2)
    assert export_warnings(scene) == []
    f = fresnel(np.cos(np.radians(45)), 1.5)
    return image[H // 2, W // 2], (f + (1 - f) ** 2) * WALL


CHECKS = {name[len("check_"):]: f for name, f in sorted(globals().items()) if name.startswith("check_")}


def run_checks() -> dict:
    """Every check, run concurrently (POV-Ray's wall time is mostly its frontend waiting): name -> result or error."""
    def run(check):
        try:
            return check()
        except Exception as error:  # reported by the test of that check
            return error
    with ThreadPoolExecutor(max_workers=len(CHECKS)) as pool:
        return dict(zip(CHECKS, pool.map(run, CHECKS.values())))


@pytest.fixture(scope="module")
def results():
    return run_checks()


@needs_povray
@pytest.mark.parametrize("name", sorted(CHECKS))
def test_povray_follows_the_shading_contract(name, results):
    if isinstance(results[name], Exception):
        raise results[name]
    pov, expected = results[name]
    assert_close(pov, expected)


if __name__ == "__main__":  # print the measured agreement for the report
    for name, (pov, expected) in run_checks().items():
        err = np.abs(np.asarray(pov, dtype=np.float64) - expected) / np.maximum(np.abs(expected), 1e-5)
        print(f"{name:38s} values {np.size(expected):6d}  max rel err {err.max():.2e}  mean {err.mean():.2e}")


@needs_povray
def test_known_divergence_nested_glass_exit_fresnel():
    """Glass (ior 1.5) inside water (ior 1.33), normal incidence, max_depth 4 (no internal round trips).

    Contract: WALL (1-F1)^2 (1-F2)^2 with F1 air/water, F2 water/glass at both glass faces.
    POV-Ray: at the face where the ray leaves the glass into the water it computes Fresnel
    with eta = IOR(glass)/IOR(glass) = 1, so F = 0 there: WALL (1-F1)^2 (1-F2), 0.36 % brighter.
    Not fixable in SDL; export_warnings says so. This test pins POV-Ray's behaviour.
    """
    b = SceneBuilder()
    b.box((30, 30, 5), material=b.material("water", opacity=0.0, roughness=0.0, ior=1.33), name="/World/Water")
    b.box((20, 20, 0.5), material=b.material("glass", opacity=0.0, roughness=0.0, ior=1.5), name="/World/Glass")
    b.box((200, 200, 1), xform=translate((0, 0, -40)), material=b.material("wall", diffuse=(0, 0, 0), emissive=WALL))
    scene, image = _render(b, ortho_camera(W, H), max_depth=4)
    f1, f2 = fresnel(1.0, 1.33), fresnel(1.0, 1.5 / 1.33)
    contract = WALL * (1 - f1) ** 2 * (1 - f2) ** 2
    assert_close(image[H // 2, W // 2], WALL * (1 - f1) ** 2 * (1 - f2))
    assert np.all(image[H // 2, W // 2] / contract - 1 > 0.003)
    assert any(w.startswith("/World/Glass: overlaps or nests in transparent /World/Water") for w in export_warnings(scene))
