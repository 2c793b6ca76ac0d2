"""The cross-renderer gate FAILs on real faults injected into Whitted's render, and PASSes legitimate
variation (a different sampling pattern, more samples). The scene is the demo at a small size."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ci.gates import FAIL, PASS, WARN
from ci.manifest import DEFAULT_GATES, SceneCase
from ci.suite import render_both, tier_result
from tracer import scene as S

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.povray


@pytest.fixture(scope="module")
def case():
    import shutil
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed: apt-get install povray")
    return SceneCase(name="whitted", path=ROOT / "scenes" / "whitted.usda", description="", effects=(),
                     settings={"width": 160, "height": 120, "spp": 16, "max_depth": 5},
                     gates={t: dict(g) for t, g in DEFAULT_GATES.items()})


def _verdict(case, mutate=None, scale=1.0, **overrides):
    r = render_both(case, mutate=mutate, **overrides)
    assert r.povray is not None, r.problems
    entry, _ = tier_result(r.povray, r.whitted * np.float32(scale), case.gates["cross"])
    return entry


def _drop_reflections(scene):
    return scene.with_settings(max_depth=0)


def _move_first_light(scene):
    L = scene.lights
    pos = L.position.copy()
    i = int(np.flatnonzero(L.kind == S.POINT_LIGHT)[0])
    pos[i] += np.array([2.0, 0.0, 1.0])
    return scene.replace(lights=dataclasses.replace(L, position=pos))


def _remove_first_shape(scene):
    sh = scene.shapes
    keep = np.arange(len(sh)) != 0
    return scene.replace(shapes=S.Shapes(sh.kind[keep], sh.params[keep], sh.xform[keep], sh.inverse[keep],
                                         sh.material[keep], tuple(n for n, k in zip(sh.names, keep) if k)))


def _swap_floor_materials(scene):
    m = scene.materials
    names = list(m.names)
    i = next(k for k, n in enumerate(names) if n.endswith("Red"))
    j = next(k for k, n in enumerate(names) if n.endswith("Yellow"))
    diffuse = m.diffuse.copy()
    diffuse[[i, j]] = diffuse[[j, i]]
    return scene.replace(materials=dataclasses.replace(m, diffuse=diffuse))


def test_unaltered_render_passes(case):
    entry = _verdict(case)
    assert entry["status"] == PASS, entry


@pytest.mark.parametrize("fault", [_drop_reflections, _move_first_light, _remove_first_shape, _swap_floor_materials],
                         ids=["drop-reflections", "move-light", "remove-object", "swap-material"])
def test_injected_scene_fault_fails(case, fault):
    entry = _verdict(case, mutate=fault)
    assert entry["status"] == FAIL, entry["stats"]
    assert entry["broken"]


def test_exposure_shift_of_15_percent_fails(case):
    entry = _verdict(case, scale=1.15)
    assert entry["status"] == FAIL, entry["stats"]


@pytest.mark.parametrize("spp", [9, 64], ids=["other-pattern-9spp", "64spp"])
def test_legitimate_sampling_variation_passes(case, spp):
    """Whitted at another stratified pattern (3x3) or more samples (8x8), against POV-Ray at 16 spp."""
    def resample(scene):
        return scene.with_settings(spp=spp)
    entry = _verdict(case, mutate=resample)
    assert entry["status"] in (PASS, WARN), entry["stats"]
    assert not entry["broken"]
