"""The dispersion tests' scene: an equilateral glass prism at minimum deviation, a white slit and bar
behind it along the deviated direction (the scene of scenes/prism.usda, smaller)."""

import math

from tracer import scene as S
from tracer.builder import SceneBuilder, look_at_camera, rotate, translate

IOR = 1.5
SIDE = 1.2
HALF_DEVIATION = math.degrees(math.asin(IOR * 0.5)) - 30.0    # minimum deviation / 2 for apex 60 deg


def _prism(b: SceneBuilder, material: int, turn: float = -HALF_DEVIATION) -> int:
    """An equilateral glass prism (closed mesh), axis +Y, apex towards -X, turned about Y."""
    h = SIDE * math.sqrt(3) / 2
    tri = [(-2 * h / 3, 0.0), (h / 3, -SIDE / 2), (h / 3, SIDE / 2)]
    pts = [[x, y, z] for y in (-0.6, 0.6) for x, z in tri]
    faces = [[0, 2, 1], [3, 4, 5], [0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [2, 0, 3], [2, 3, 5]]
    return b.mesh(pts, faces, material, xform=rotate((0, 1, 0), turn), name="/Prism")


def prism_scene(dispersion=1.06, n=8, size=(48, 36), spp=1, depth=5, light=True, emission=1.5):
    b = SceneBuilder()
    glass = b.material("/Glass", diffuse=(1, 1, 1), opacity=0.0, ior=IOR, roughness=0.0, dispersion=dispersion)
    white = b.material("/White", diffuse=(0, 0, 0), emissive=(emission,) * 3)
    _prism(b, glass)
    dev = math.radians(2 * HALF_DEVIATION)
    lamp = translate((8 * math.sin(dev), 0, -8 * math.cos(dev))) @ rotate((0, 1, 0), -math.degrees(dev))
    b.box((0.3, 0.25, 0.01), xform=lamp @ translate((-0.3, -0.3, 0)), material=white, name="/Bar")
    b.box((0.025, 0.25, 0.01), xform=lamp @ translate((-0.2, 0.3, 0)), material=white, name="/Slit")
    if light:
        b.distant_light((0.4, -0.5, -1), radiance=(0.3, 0.3, 0.3))
    cam = look_at_camera((0, 0, 8), (0, 0, 0), focal_length=5.0, h_aperture=2.0, v_aperture=1.5)
    return b.build(cam, S.Settings(*size, spp, depth, spectral_samples=n))
