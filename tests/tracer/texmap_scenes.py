"""The textured quad the texture-map tests share (tests/tracer, tests/pov_export): a unit quad at z = 0 with
uvs = xy, seen head-on by an orthographic camera that frames exactly [0,1]^2, one distant light of C = 1."""

import numpy as np

from tracer import scene as S
from tracer.builder import SceneBuilder

N = 32   # image pixels per side


def map_quad(maps: dict, light=(0.0, 0.0, -1.0), uv_transform=None, wrap=S.WRAP_CLAMP, **material):
    """The quad whose material (SceneBuilder keywords over a default) reads `maps` {S.MAP_* slot: (H,W,3)
    texels}, lit along `light` (the direction light travels)."""
    b = SceneBuilder()
    rows = {slot: b.texture(px, wrap, wrap, name=f"/Looks/M/{S.MAP_INPUTS[slot]}", uv_transform=uv_transform,
                            signed=slot == S.MAP_NORMAL)
            for slot, px in maps.items()}
    kw = dict(diffuse=(0.3, 0.6, 0.9), specular=(0.04, 0.04, 0.04), use_specular_workflow=True, roughness=0.5)
    kw.update(material)
    m = b.material("/Looks/M", maps=rows, **kw)
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    b.mesh(pts, tri, m, corner_uvs=pts[tri][:, :, :2], name="/Quad")
    b.distant_light(light, radiance=(np.pi,) * 3, angle=0.0)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    return b.build(cam, S.Settings(N, N, 1, 0))
