"""RenderOptions: built once from argparse, frozen, and plain data a Dask worker can receive."""

import dataclasses
import pickle

import pytest

from whitted.cli import build_parser
from whitted.options import RenderOptions


def _options(*argv):
    return RenderOptions.from_args(build_parser().parse_args(list(argv)))


def test_render_options_from_the_command_line():
    o = _options("render", "a.usda", "b.usda", "-o", "out/{stem}.####.exr", "--res", "64", "32", "--spp", "4",
                 "--frames", "1:3", "--settings", "/Render/Final", "--effects", "all", "--tile-count", "2", "1",
                 "--dask", "local:2", "--light-samples", "2")
    assert o.scenes == ("a.usda", "b.usda") and o.outputs == ("out/{stem}.####.exr",)
    assert (o.resolution, o.spp, o.frames, o.settings) == ((64, 32), 4, "1:3", "/Render/Final")
    assert o.all_effects is True and o.tile_count == (2, 1) and o.dask == "local:2"
    assert o.load_options() == {"spp": 4, "max_depth": 5, "spectral_samples": 8, "light_samples": 2,
                                "subdiv_level": None, "aa": "stratified", "aa_threshold": 0.1, "aa_depth": 3,
                                "light_adaptive": -1}


def test_adaptive_sampling_options_reach_the_scene_settings():
    o = _options("render", "a.usda", "-o", "x.exr", "--aa", "adaptive", "--aa-threshold", "0.05", "--aa-depth", "2",
                 "--light-adaptive", "1")
    assert {k: o.load_options()[k] for k in ("aa", "aa_threshold", "aa_depth", "light_adaptive")} == {
        "aa": "adaptive", "aa_threshold": 0.05, "aa_depth": 2, "light_adaptive": 1}


@pytest.mark.parametrize("argv, message", [
    (("--aa", "jitter"), "invalid choice: 'jitter'"),
    (("--aa-threshold", "nan"), "the threshold must be a finite number >= 0, got 'nan'"),
    (("--aa-threshold", "-1"), "the threshold must be a finite number >= 0, got '-1'"),
    (("--aa-depth", "7"), "the adaptive depth must be in [0, 6]"),
    (("--light-adaptive", "-1"), "must be >= 0: '-1'"),
])
def test_bad_adaptive_options_are_refused_by_name(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        _options("render", "a.usda", "-o", "x.exr", *argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_export_has_no_batch_options_and_gets_their_defaults():
    o = _options("export", "a.usda", "-o", "a.pov")
    assert o.scenes == ("a.usda",) and o.outputs == ("a.pov",)
    defaults = RenderOptions(scenes=("a.usda",), outputs=("a.pov",))
    assert (o.frames, o.dask, o.skip_existing, o.tile_suffix) == (defaults.frames, None, False, "_tile%d")
    assert "light_samples" not in o.load_options()       # tracer.scene.Settings' default applies


def test_frozen_and_picklable_as_a_worker_receives_it():
    o = _options("render", "a.usda", "-o", "x.exr")
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.spp = 16
    assert pickle.loads(pickle.dumps(o)) == o
