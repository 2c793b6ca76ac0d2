"""`whitted accuracy`: the report it writes, --target, and bad input (one message, exit 2, nothing written)."""

import json

import numpy as np
import pytest

from ci.accuracy_report import render_flags
from tests.ci.test_accuracy import STAGE
from tracer.image import write_image
from whitted.cli import EXIT_OK, EXIT_USAGE

from cli_run import run_split as _run

SMALL = ["--res", "32", "24", "--repeats", "1"]


@pytest.fixture
def stage(tmp_path):
    path = tmp_path / "ball.usda"
    path.write_text(STAGE)
    return path


def test_writes_report_and_prints_target(stage, tmp_path, capsys):
    rep = tmp_path / "rep"
    code, out, err = _run(["accuracy", stage, "--knobs", "spp", *SMALL, "--target", "100", "--report", rep],
                          capsys)
    assert code == EXIT_OK, err
    assert {p.name for p in rep.iterdir()} == {"accuracy.json", "accuracy.csv", "accuracy.md", "accuracy.png",
                                                 "accuracy.svg"}
    doc = json.loads((rep / "accuracy.json").read_text())
    assert doc["schema"] == "whitted-accuracy/2"
    # every point reaches Delta E 100: the cheapest is the fastest point, named by its render options
    best = doc["target"]["point"]
    assert best["trace_seconds"] == min(p["trace_seconds"] for p in doc["points"])
    assert f"target mean Delta E <= 100: cheapest measured setting {render_flags(best['settings'])} (" in out
    point_lines = [ln for ln in err.splitlines() if ln.startswith("[")]
    assert len(point_lines) == 6 + 9       # spp 1, 4, 9, 16, 36, 64 and adaptive AA, 3 thresholds x 3 depths
    assert "skip max-depth: no mirror or glass" in err


def test_target_nothing_reaches(stage, tmp_path, capsys):
    code, out, err = _run(["accuracy", stage, "--knobs", "spp", *SMALL, "--target", "0.0001",
                           "--report", tmp_path / "rep"], capsys)
    assert code == EXIT_OK, err
    assert "no measured setting reaches it" in out


def test_given_reference(stage, tmp_path, capsys):
    ref = tmp_path / "ref.exr"
    write_image(ref, np.full((24, 32, 3), 0.2), half=False)
    code, out, err = _run(["accuracy", stage, "--knobs", "spp", *SMALL, "--reference", ref,
                           "--report", tmp_path / "rep"], capsys)
    assert code == EXIT_OK, err
    doc = json.loads((tmp_path / "rep" / "accuracy.json").read_text())
    assert doc["reference"]["kind"] == "file" and doc["reference"]["convergence_mean_de"] is None


@pytest.mark.parametrize("extra, message", [
    (["--knobs", "spp,bounces"], "unknown knob 'bounces'"),
    (["--reference", "missing.exr"], "reference image not found"),
    (["--reference", "WRONG"], "reference is 16x16, the sweep renders 32x24"),
])
def test_bad_input_exit_2_nothing_written(stage, tmp_path, capsys, extra, message):
    wrong = tmp_path / "wrong.exr"
    write_image(wrong, np.zeros((16, 16, 3)))
    extra = [str(wrong) if a == "WRONG" else str(tmp_path / a) if a == "missing.exr" else a for a in extra]
    rep = tmp_path / "rep"
    code, out, err = _run(["accuracy", stage, *SMALL, *extra, "--report", rep], capsys)
    assert code == EXIT_USAGE
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and message in errors[0], err
    assert not rep.exists()


def test_missing_scene_exit_2(tmp_path, capsys):
    code, out, err = _run(["accuracy", tmp_path / "nope.usda", *SMALL, "--report", tmp_path / "rep"], capsys)
    assert code == EXIT_USAGE and "no such scene file" in err
    assert not (tmp_path / "rep").exists()
