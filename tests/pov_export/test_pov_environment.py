"""The environment (DomeLight) in SDL: background / sky_sphere + EXR, ambient_light and finish ambient,
and POV-Ray rendering it with the tracer's numbers (background texels and the ambient term)."""

import numpy as np
import OpenImageIO as oiio
import pytest

from pov_export import render_povray
from pov_export.environment import environment_files
from pov_export.sdl import scene_to_sdl, write_sdl
from povtest import needs_povray, unexpected_warnings
from tracer.builder import SceneBuilder, look_at_camera, rotate
from tracer.render import render
from tracer.scene import Settings

L = np.array([1.5, 1.0, 0.75])


def _texture(h=8, w=16):
    rng = np.random.default_rng(7)
    return rng.uniform(0.2, 1.0, size=(h, w, 3)).astype(np.float32)


def _scene(texture=None, width=48, height=36, balls=True):
    b = SceneBuilder()
    matte = b.material("/matte", diffuse=(0.6, 0.4, 0.2), roughness=1.0)
    mirror = b.material("/mirror", diffuse=(0.9, 0.9, 0.9), metallic=1.0, roughness=0.0)
    glass = b.material("/glass", opacity=0.0, roughness=0.0, ior=1.5)
    if balls:
        b.sphere((-1.2, 0, -4), 0.5, matte, "/Matte")
        b.sphere((0.0, 0, -4), 0.5, mirror, "/Mirror")
        b.sphere((1.2, 0, -4), 0.5, glass, "/Glass")
        # emission where rho = 0 in a channel (two SDL layers: ambient 2 on the bottom one), and a
        # half-transparent matte ball (ambient weighted by opacity)
        glow = b.material("/glow", diffuse=(0.0, 0.5, 0.5), emissive=(0.8, 0.0, 0.0), roughness=1.0)
        veil = b.material("/veil", diffuse=(0.5, 0.5, 0.2), opacity=0.5, roughness=1.0)
        b.sphere((-0.6, -1.0, -4), 0.4, glow, "/Glow")
        b.sphere((0.6, 1.0, -4), 0.4, veil, "/Veil")
    b.environment(L, texture=texture, texture_path="sky.exr" if texture is not None else "",
                  rotation=rotate((0.3, 1, 0.2), 35)[:3, :3], name="/Dome")
    cam = look_at_camera((0, 0.3, 0), (0, 0, -4), focal_length=1.0, h_aperture=1.6, v_aperture=1.2)
    return b.build(cam, Settings(width, height, 1, 4))


def test_colour_dome_sdl_is_a_background_and_the_ambient_light():
    sdl = scene_to_sdl(_scene(None))
    assert "background { rgb <1.5, 1, 0.75> }" in sdl
    assert "ambient_light rgb <1.5, 1, 0.75> }" in sdl
    assert "sky_sphere" not in sdl
    # every finish carries ambient = diffuse (1 here): POV-Ray's ambient then equals opacity * rho * Lbar
    assert sdl.count("finish { ambient 1 diffuse 1") == 4
    assert sdl.count("finish { ambient 2 diffuse 2") == 1          # the bottom layer of /glow
    assert "finish { diffuse 0 emission 1 }" in sdl                # its emission layer: no ambient


def test_latlong_dome_sdl_is_a_rotated_sky_sphere_reading_float_texels(tmp_path):
    t = _texture()
    scene = _scene(t)
    sdl = scene_to_sdl(scene)
    assert 'sky_sphere { pigment { image_map { exr "env.exr" map_type 1 interpolate 2 } }' in sdl
    assert "rotate <0, 90, 0> matrix <" in sdl and "emission rgb <1.5, 1, 0.75> }" in sdl
    lbar = scene.environment.mean_radiance
    assert "ambient_light rgb <" + ", ".join(repr(float(v)) for v in lbar) + "> }" in sdl
    files = environment_files(scene)
    assert list(files) == ["env.exr"] and np.array_equal(files["env.exr"], t)
    # `whitted export` writes the texture beside the .pov, under the name the SDL reads
    out = write_sdl(scene, tmp_path / "shot 1.pov")
    assert 'exr "shot_1.env.exr"' in out.read_text()
    inp = oiio.ImageInput.open(str(tmp_path / "shot_1.env.exr"))
    assert inp.spec().format == oiio.FLOAT
    np.testing.assert_array_equal(inp.read_image(0, 0, 0, 3, oiio.FLOAT), t)
    inp.close()


def test_no_dome_keeps_the_black_background_and_no_ambient():
    b = SceneBuilder()
    b.sphere((0, 0, -4), 0.5, b.material("/m"), "/Ball")
    sdl = scene_to_sdl(b.build(look_at_camera((0, 0, 0), (0, 0, -1))))
    assert "ambient_light rgb 0 }" in sdl and "background { rgb 0 }" in sdl and "sky_sphere" not in sdl
    assert "ambient 1" not in sdl


@needs_povray
@pytest.mark.parametrize("textured", [False, True])
def test_povray_renders_the_same_background_texels_and_ambient(textured):
    scene = _scene(_texture() if textured else None)
    pov = render_povray(scene, threads=2)
    assert unexpected_warnings(pov) == []
    ours = render(scene).image
    # POV-Ray's EXR is half float (2^-11 relative): every pixel, background and balls, within 2e-3
    np.testing.assert_allclose(pov.image, ours, rtol=2e-3, atol=1e-4)
    if textured:   # the background really varies (a texture, not a colour) and is rotated the same way
        assert np.ptp(ours[0, :, 0]) > 0.1
