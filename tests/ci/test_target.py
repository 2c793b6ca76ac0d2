"""Target-error mode (ci.target, `whitted render --target`): the chosen setting meets its target on a
frame the pilot never saw, and the run says which source it chose from."""

import json
import re

import numpy as np
import pytest

from ci import target as tgt
from ci.accuracy import score
from tests.whitted.cli_run import ANIM, run
from tracer.render import render
from usd_io import load_scene

TARGET = 0.1     # spp 1 misses it on this stage (mean Delta E about 0.4)
SIZE = (32, 24)


@pytest.fixture(scope="module")
def choice():
    """The pilot of the animation's first frame (frame 1), for a 32 x 24 frame (the pilot's size)."""
    return tgt.pilot(ANIM, TARGET, frame=1.0, size=SIZE)


def test_the_pilot_picks_the_cheapest_setting_under_the_target(choice):
    assert choice.source == "pilot" and choice.settings is not None
    assert choice.mean_de <= TARGET
    assert "settings at 32x24, frame 1.0" in choice.detail


def test_the_choice_meets_the_target_on_a_frame_it_was_not_tuned_on(choice):
    """Frame 3 moves the ball, turns it blue, brightens the light and zooms the camera in."""
    scene = load_scene(ANIM, frame=3.0, width=SIZE[0], height=SIZE[1]).scene
    reference = render(scene.with_settings(spp=tgt.REFERENCE_SPP)).image
    chosen = render(scene.with_settings(**choice.sampling)).image
    frame1 = load_scene(ANIM, frame=1.0, width=SIZE[0], height=SIZE[1]).scene
    assert not np.array_equal(render(frame1).image, render(scene).image)     # a different picture
    de = score(reference, chosen)["mean_de"]
    assert de <= TARGET
    checked, ok = tgt.check(ANIM, choice, frame=3.0, size=SIZE)    # against its own, finer reference
    assert ok and checked <= TARGET


def test_a_target_nothing_meets_is_said(tmp_path):
    out = tgt.from_frontier(_frontier(tmp_path, [(0.5, 2.0)]), 0.1)
    assert out.settings is None
    assert out.describe().startswith("target mean Delta E 0.1: no frontier setting meets it (f.json: 1 points")


def _frontier(tmp_path, points, schema="whitted-accuracy/2"):
    doc = {"schema": schema, "resolution": [160, 120], "machine": "test machine", "points": [
        {"engine": "whitted", "label": f"p{i}", "trace_seconds": t, "mean_de": de, "p99_de": 2 * de,
         "settings": {"spp": 4 * (i + 1), "max_depth": 5, "light_samples": 4, "spectral_samples": 8}}
        for i, (t, de) in enumerate(points)]}
    p = tmp_path / "f.json"
    p.write_text(json.dumps(doc))
    return p


def test_the_frontier_gives_its_cheapest_point_under_the_target(tmp_path):
    out = tgt.from_frontier(_frontier(tmp_path, [(0.1, 2.0), (0.4, 0.8), (0.9, 0.3)]), 1.0)
    assert (out.source, out.settings["spp"], out.mean_de, out.trace_seconds) == ("frontier", 8, 0.8, 0.4)
    assert "f.json: 3 points at 160x120 on test machine" in out.detail


@pytest.mark.parametrize("text, message", [
    (None, "cannot read the frontier"),
    ("{", "not an accuracy.json (invalid JSON at line 1)"),
    ('{"schema": "other/1"}', "no whitted-accuracy schema"),
])
def test_a_bad_frontier_file_is_one_message(tmp_path, text, message):
    p = tmp_path / "bad.json"
    if text is not None:
        p.write_text(text)
    with pytest.raises(tgt.TargetError, match=re.escape(message)):
        tgt.from_frontier(p, 1.0)


def test_render_target_reports_the_pilot_and_the_held_back_frame(tmp_path, capsys):
    code, text = run(["render", ANIM, "-o", tmp_path / "f.####.png", "--frames", "1:3", "--res", *SIZE,
                      "--target", TARGET], capsys)
    assert code == 0, text
    assert "target mean Delta E 0.1: pilot of anim.usda frame 1" in text
    assert "from the pilot (" in text
    assert "held-back anim.usda frame 3 (not in the pilot): mean Delta E" in text and "meets the target" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.0001.png", "f.0002.png", "f.0003.png"]


@pytest.mark.parametrize("argv, message", [
    (["--target-frontier", "x.json"], "--target-frontier needs --target DE"),
    (["--target", "1", "--engine", "povray"], "does not apply to --engine povray"),
    (["--target", "1", "--target-frontier", "missing.json"], "missing.json: cannot read the frontier"),
])
def test_bad_target_options_are_usage_errors(tmp_path, capsys, argv, message):
    code, text = run(["render", ANIM, "-o", tmp_path / "f.png", "--res", *SIZE, *argv], capsys)
    assert code == 2 and message in text
    assert not any(tmp_path.iterdir())


def test_a_target_that_is_not_positive_is_refused_by_argparse(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        run(["render", ANIM, "-o", tmp_path / "f.png", "--target", "0"], capsys)
    assert exc.value.code == 2 and "argument --target: must be positive: '0'" in capsys.readouterr().err
