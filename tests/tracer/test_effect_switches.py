"""Run-time effect switches (`tracer.effects.SPECIALISED`): an effect that is not specialised is
passed, when off, as a value of the very type it has when on, so scenes with and without it share
one kernel, and switching it off draws the image of the kernel with its code pruned, bit for bit."""

import dataclasses
from pathlib import Path

import numba
import numpy as np
import pytest

from tracer.builder import SceneBuilder, look_at_camera
from tracer.effects import KERNEL_ARGS, SPECIALISED, analyse, kernel_args
from tracer.pack import pack
from tracer.render import render
from tracer.scene import Settings
from usd_io import load_scene

ROOT = Path(__file__).resolve().parents[2]
SWITCHES = tuple(name for name in KERNEL_ARGS if name not in SPECIALISED)
#: a suite scene that has each effect on
HAS = {"shadows": "whitted", "refraction": "whitted", "fog": "fog", "environment": "dome",
       "textures": "textured", "depth_of_field": "depth_of_field", "soft_shadows": "soft_sphere_light",
       "dispersion": "prism", "vertex_colours": "mat_vertex_colors"}


def _scene(name, **kw):
    if name == "lightless":
        b = SceneBuilder()
        b.sphere((0.0, 0.0, 0.0), 1.0, b.material("lamp", emissive=(0.5, 0.4, 0.3)), name="/ball")
        return b.build(look_at_camera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0)), Settings(32, 24, 1, 5))
    return load_scene(ROOT / "scenes" / f"{name}.usda", **{"width": 32, "height": 24, "spp": 1, **kw}).scene


def _arg(scene, name, effects=None):
    effects = analyse(scene) if effects is None else effects
    return kernel_args(scene, pack(scene), effects)[KERNEL_ARGS.index(name)]


@pytest.mark.parametrize("name", SWITCHES)
def test_a_switched_off_effect_has_the_type_of_the_effect_on(name):
    on_scene, off_scene = _scene(HAS[name]), _scene("lightless" if name == "shadows" else "prim_mesh")
    assert getattr(analyse(on_scene), name) and not getattr(analyse(off_scene), name)
    on, off = _arg(on_scene, name), _arg(off_scene, name)
    assert off is not None
    assert numba.typeof(off) == numba.typeof(on)


def test_a_dome_with_a_texture_and_one_without_share_a_type():
    textured, constant = _arg(_scene("dome"), "environment"), _arg(_scene("whitted"), "environment")
    assert textured.has_texture == 1 and constant.has_texture == 0
    assert numba.typeof(textured) == numba.typeof(constant)


@pytest.mark.parametrize("name", SPECIALISED)
def test_a_specialised_effect_is_none_when_off(name):
    off_scene = _scene("prim_mesh")
    assert _arg(off_scene, name) is None
    assert _arg(off_scene, name, analyse(off_scene, force_all=True)) is not None


def test_the_signature_names_only_the_specialised_effects_that_are_on():
    demo = analyse(_scene("whitted"))
    assert {"shadows", "refraction", "environment"} <= set(demo.active) and demo.signature == ()
    assert analyse(_scene("prism")).signature == ("dispersion",)
    assert analyse(_scene("textured")).signature == ("textures",)
    assert analyse(_scene("soft_sphere_light")).signature == ("soft_shadows",)
    assert analyse(_scene("whitted"), force_all=True).signature == SPECIALISED


def test_switching_an_effect_off_draws_the_pruned_kernels_image():
    scene = _scene("whitted", spp=4)
    fx = analyse(scene)
    pruned = dataclasses.replace(fx, specialised=KERNEL_ARGS)
    assert not (fx.fog or fx.textures or fx.vertex_colours or fx.depth_of_field)
    assert np.array_equal(render(scene, effects=fx).image, render(scene, effects=pruned).image)
