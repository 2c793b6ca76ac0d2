"""ci.accuracy / ci.accuracy_report: the sweep, its reference check, and the files it writes."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from ci import accuracy
from ci.accuracy import AccuracyError, cheapest, pareto_front, parse_knobs, run
from ci.accuracy_report import CSV_COLUMNS, write_report
from tracer.image import read_image

W, H = 32, 24

STAGE = """#usda 1.0
(
    upAxis = "Y"
)
def Camera "Camera"
{
    double3 xformOp:translate = (0, 0, 10)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Sphere "Ball"
{
    double radius = 2
}
def Cube "Floor"
{
    double size = 1
    double3 xformOp:translate = (0, -2.5, 0)
    float3 xformOp:scale = (20, 1, 20)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:scale"]
}
def SphereLight "Light"
{
    float inputs:intensity = 200
    float inputs:radius = 0.5
    double3 xformOp:translate = (3, 4, 8)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"""

TOP_KEYS = {"schema", "software", "scene", "resolution", "repeats", "base", "levels", "knobs", "reference",
            "points", "pareto", "target", "machine", "seconds", "warnings"}
POINT_KEYS = {"series", "knob", "level", "engine", "settings", "label", "trace_seconds", "trace_seconds_all",
              "jit_seconds", "rays", "camera_rays", "mean_de", "p99_de", "flip_mean", "rmse", "wall_seconds",
              "antialias", "pareto"}
#: small adaptive ladders, so the tests stay quick
SMALL_ADAPTIVE = {"thresholds": (0.1,), "depths": (1, 2), "am1_r": (3,), "light_levels": (0, 1), "light_sizes": (5,)}
KNOB_KEYS = {"knob", "used", "swept", "reason", "levels"}
REFERENCE_KEYS = {"kind", "scale", "settings", "previous_settings", "convergence_mean_de", "convergence_p99_de",
                  "converged", "tolerance_de", "trace_seconds", "previous_trace_seconds", "rays", "seconds"}


@pytest.fixture(scope="module")
def stage(tmp_path_factory):
    path = tmp_path_factory.mktemp("acc") / "ball.usda"
    path.write_text(STAGE)
    return path


@pytest.fixture(scope="module")
def spp_sweep(stage):
    lines = []
    result = run(stage, knobs=("spp",), width=W, height=H, repeats=1, target=2.0,
                 levels={"spp": (1, 4, 16, 64)}, progress=lines.append, adaptive=SMALL_ADAPTIVE)
    return result, lines


def test_parse_knobs():
    assert parse_knobs(None) == accuracy.KNOBS
    assert parse_knobs("spp, max-depth,spp") == ("spp", "max-depth")
    with pytest.raises(AccuracyError, match="unknown knob 'bounces'"):
        parse_knobs("spp,bounces")


def test_error_does_not_rise_with_spp(spp_sweep):
    result, _ = spp_sweep
    spp = [p for p in result.points if p["series"] == "spp"]
    assert [p["settings"]["spp"] for p in spp] == [1, 4, 16, 64]
    errors = [p["mean_de"] for p in spp]
    for a, b in zip(errors, errors[1:]):
        assert b <= a + accuracy.NOISE_DE, errors
    assert errors[-1] < errors[0] / 2
    rays = [p["rays"] for p in spp]
    assert rays == sorted(rays) and rays[0] > 0


def test_unused_knobs_are_skipped_with_reason(spp_sweep):
    result, lines = spp_sweep
    knobs = {k["knob"]: k for k in result.knobs}
    assert not knobs["max-depth"]["used"] and not knobs["max-depth"]["swept"]
    assert "no mirror or glass" in knobs["max-depth"]["reason"]
    assert "no dispersion" in knobs["spectral-samples"]["reason"]
    # used but not asked for: held at the base, and said so
    assert knobs["light-samples"]["used"] and not knobs["light-samples"]["swept"]
    assert "not asked for" in knobs["light-samples"]["reason"]
    assert {p["series"] for p in result.points} == {"spp", "adaptive aa"}   # no light-adaptive points
    assert any(line.startswith("skip max-depth:") for line in lines)
    assert result.reference["settings"]["light_samples"] == accuracy.BASE["light_samples"]


def test_progress_has_one_line_per_point(spp_sweep):
    result, lines = spp_sweep
    point_lines = [ln for ln in lines if ln.startswith("[")]
    assert len(point_lines) == len({p["label"] for p in result.points})
    assert point_lines[-1].startswith(f"[{len(point_lines)}/{len(point_lines)}] whitted")


def test_reference_convergence_is_reported(stage, spp_sweep):
    converged, _ = spp_sweep
    ref = converged.reference
    assert ref["kind"] == "auto" and ref["settings"]["spp"] == 256 and ref["previous_settings"]["spp"] == 64
    assert ref["convergence_mean_de"] >= 0.0
    # a reference only 2x per axis past a 1-spp sweep has not stopped changing
    result = run(stage, knobs=("spp",), width=W, height=H, repeats=1, levels={"spp": (1,)})
    assert result.reference["settings"]["spp"] == 4
    assert result.reference["converged"] is False
    assert result.reference["convergence_mean_de"] > accuracy.CONVERGED_DE
    assert any("not converged" in w for w in result.warnings)


def test_reference_scale(stage):
    from ci.accuracy import reference_settings
    levels = accuracy.LEVELS
    s4 = reference_settings(levels, accuracy.BASE, ("spp", "max-depth", "light-samples"), 4)
    assert (s4["spp"], s4["max_depth"], s4["light_samples"]) == (64 * 16, 13, 32)
    assert s4["spectral_samples"] == accuracy.BASE["spectral_samples"]     # not swept: the base
    with pytest.raises(AccuracyError, match="reference scale"):
        run(stage, knobs=("spp",), width=W, height=H, reference_scale=1)


def test_pareto_front_and_target():
    pts = [(1.0, 5.0, "a"), (2.0, 6.0, "b"), (3.0, 2.0, "c"), (4.0, 2.0, "d"), (5.0, 1.0, "e")]
    assert pareto_front(pts) == ["a", "c", "e"]
    rows = [{"engine": "whitted", "trace_seconds": t, "mean_de": e, "label": tag} for t, e, tag in pts]
    rows.append({"engine": "povray", "trace_seconds": 0.1, "mean_de": 0.1, "label": "pov"})
    assert cheapest(rows, 2.0)["label"] == "c"
    assert cheapest(rows, 5.5)["label"] == "a"
    assert cheapest(rows, 0.5) is None


def test_target_in_result(spp_sweep):
    result, _ = spp_sweep
    best = cheapest(result.points, 2.0)
    if best is None:
        assert result.target["point"] is None
    else:
        assert result.target["point"]["label"] == best["label"]
        ok = [p for p in result.points if p["mean_de"] <= 2.0]
        assert best["trace_seconds"] == min(p["trace_seconds"] for p in ok)


def test_report_files_and_schema(spp_sweep, tmp_path):
    result, _ = spp_sweep
    paths = write_report(result, tmp_path / "rep")
    assert sorted(p.name for p in (tmp_path / "rep").iterdir()) == [
        "accuracy.csv", "accuracy.json", "accuracy.md", "accuracy.png", "accuracy.svg"]
    doc = json.loads(paths["json"].read_text())
    assert doc["schema"] == "whitted-accuracy/2"
    assert set(doc) == TOP_KEYS
    assert set(doc["reference"]) == REFERENCE_KEYS
    for k in doc["knobs"]:
        assert set(k) == KNOB_KEYS
    for p in doc["points"]:
        assert set(p) == POINT_KEYS
        assert set(p["settings"]) == {"spp", "max_depth", "light_samples", "spectral_samples", "aa", "aa_threshold",
                                      "aa_depth", "light_adaptive"}
    assert set(doc["target"]) == {"mean_de", "point"}
    rows = list(csv.reader(paths["csv"].read_text().splitlines()))
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == 1 + len(doc["points"])
    png = read_image(paths["png"])
    assert png.shape[0] > 200 and png.shape[1] > 300
    assert np.ptp(png) > 0.5                  # something is drawn
    md = paths["md"].read_text()
    assert "| engine | series |" in md and "accuracy.png" in md and "max-depth" in md
    assert not [p for p in (tmp_path / "rep").iterdir() if p.name.startswith(".")]   # no temp leftovers


def test_grid_when_spp_and_light_samples_apply(stage):
    result = run(stage, knobs=("spp", "light-samples"), width=16, height=12, repeats=1,
                 levels={"spp": (1, 4), "light-samples": (1, 2)}, adaptive=SMALL_ADAPTIVE)
    grid = [p for p in result.points if p["series"].startswith("grid")]
    assert sorted((p["settings"]["spp"], p["settings"]["light_samples"]) for p in grid) == [
        (1, 1), (1, 2), (4, 1), (4, 2)]
    assert result.reference["settings"]["light_samples"] == 4 and result.reference["settings"]["spp"] == 16


def test_reference_file_checks(tmp_path):
    with pytest.raises(AccuracyError, match="not found"):
        accuracy.check_reference_file(tmp_path / "nope.exr", W, H)
    from tracer.image import write_image
    write_image(tmp_path / "r.exr", np.zeros((H + 1, W, 3)))
    with pytest.raises(AccuracyError, match=f"reference is {W}x{H + 1}"):
        accuracy.check_reference_file(tmp_path / "r.exr", W, H)


def test_jit_is_reported_apart_once_per_specialisation(spp_sweep):
    result, _ = spp_sweep
    jits = [p["jit_seconds"] for p in result.points]
    adaptive = [p["settings"]["aa"] == "adaptive" for p in result.points]
    first = adaptive.index(True)
    # one kernel for every spp, one more for adaptive anti-aliasing (its own specialisation)
    assert jits[0] is not None and jits[first] is not None
    assert all(j is None for i, j in enumerate(jits) if i not in (0, first))


@pytest.mark.skipif(__import__("shutil").which("povray") is None, reason="POV-Ray is not installed")
def test_povray_points_beside_whitted(stage):
    result = run(stage, knobs=("spp", "light-samples"), width=16, height=12, repeats=1, pov=True,
                 levels={"spp": (1, 4), "light-samples": (1, 2)}, pov_spp=(1, 4), adaptive=SMALL_ADAPTIVE)
    pov = [p for p in result.points if p["engine"] == "povray"]
    assert {p["series"] for p in pov} == {"povray spp", "povray light-samples", "povray +AM2", "povray +AM1",
                                          "povray light-adaptive 0", "povray light-adaptive 1"}
    assert all(p["rays"] is None and p["trace_seconds"] > 0 and p["mean_de"] >= 0 for p in pov)
    assert not any(p["pareto"] for p in pov)            # the frontier is Whitted's
    by = {(p["engine"], p["series"], p["level"]): p for p in result.points}
    am2 = by["povray", "povray +AM2", "T=0.1 D=2"]
    assert am2["antialias"] == ["+AM2", "+A0.1", "+R3", "-J", "Antialias_Gamma=2.5"]
    # the same rule: POV-Ray's camera rays (Pixels + Samples) within 10 % of Whitted's
    assert am2["camera_rays"] == pytest.approx(by["whitted", "adaptive aa", "T=0.1 D=2"]["camera_rays"], rel=0.1)
    am1 = by["povray", "povray +AM1", "T=0.1 R=3"]
    assert am1["antialias"][:3] == ["+AM1", "+A0.1", "+R3"] and am1["settings"]["aa"] == "stratified"
    assert "+AM1 +A0.1 +R3" in am1["label"]
    assert by["povray", "povray spp", 4]["antialias"] == []          # -A and the 2x supersample
    assert by["povray", "povray light-adaptive 1", "N=5 L=1"]["settings"]["light_adaptive"] == 1
    # light samples held (not swept): no POV-Ray area-light series either
    held = run(stage, knobs=("spp",), width=16, height=12, repeats=1, pov=True, levels={"spp": (1,)}, pov_spp=(1,),
               adaptive={"thresholds": ()})
    assert {p["series"] for p in held.points if p["engine"] == "povray"} == {"povray spp"}


def test_adaptive_aa_points(spp_sweep):
    result, _ = spp_sweep
    by = {p["level"]: p for p in result.points if p["series"] == "adaptive aa"}
    assert sorted(by) == ["T=0.1 D=1", "T=0.1 D=2"]
    d1, d2 = by["T=0.1 D=1"], by["T=0.1 D=2"]
    assert d2["settings"] == {**accuracy.BASE, "aa": "adaptive", "aa_threshold": 0.1, "aa_depth": 2}
    assert "aa=adaptive T=0.1 D=2" in d2["label"] and d2["antialias"] == []
    assert d2["mean_de"] <= d1["mean_de"] + accuracy.NOISE_DE
    # depth 2 splits to at most 5 x 5 samples a pixel, and only where corners differ: far fewer camera
    # rays than the 16 of the uniform 4 x 4 everywhere
    spp16 = next(p for p in result.points if p["series"] == "spp" and p["settings"]["spp"] == 16)
    assert W * H < d1["camera_rays"] < d2["camera_rays"] < spp16["camera_rays"] == 16 * W * H


def test_light_adaptive_points(stage):
    result = run(stage, knobs=("light-samples",), width=16, height=12, repeats=1,
                 levels={"light-samples": (2, 4)}, adaptive=SMALL_ADAPTIVE)
    by = {p["level"]: p for p in result.points if p["series"].startswith("light-adaptive")}
    assert sorted(by) == ["N=5 L=0", "N=5 L=1"]
    assert by["N=5 L=0"]["settings"]["light_samples"] == 5 and by["N=5 L=0"]["settings"]["light_adaptive"] == 0
    # L forces that many quad-tree levels before the corners may stop it: L = 1 traces more shadow rays
    assert by["N=5 L=0"]["rays"] < by["N=5 L=1"]["rays"]
    assert all(p["mean_de"] < 5 for p in by.values())
    assert not any(p["series"] == "adaptive aa" for p in result.points)     # spp not swept


def test_schema_1_documents_still_write(spp_sweep):
    """A document of schema /1 (settings without the adaptive fields, points without antialias and
    camera_rays), as docs/accuracy_data held before /2, still makes a CSV, a table and plot series."""
    from ci.accuracy_report import plot_series, to_csv, to_markdown
    doc = json.loads(json.dumps(spp_sweep[0].as_dict()))
    doc["schema"] = "whitted-accuracy/1"
    doc["points"] = [p for p in doc["points"] if p["settings"]["aa"] == "stratified"]
    for p in doc["points"]:
        del p["antialias"], p["camera_rays"]
        p["settings"] = {k: p["settings"][k] for k in ("spp", "max_depth", "light_samples", "spectral_samples")}
    rows = list(csv.reader(to_csv(doc).splitlines()))
    assert len(rows) == 1 + len(doc["points"]) == 5
    assert rows[1][CSV_COLUMNS.index("aa")] == "stratified" and rows[1][CSV_COLUMNS.index("light_adaptive")] == "-1"
    assert "| engine | series |" in to_markdown(doc)
    assert [s["adaptive"] for s in plot_series(doc)] == [False]


def test_render_flags_name_the_point():
    from ci.accuracy_report import render_flags
    assert render_flags(accuracy.BASE) == "--spp 16 --max-depth 5 --light-samples 4 --spectral-samples 8"
    s = {**accuracy.BASE, "aa": "adaptive", "aa_threshold": 0.03, "aa_depth": 2, "light_samples": 9,
         "light_adaptive": 1}
    assert render_flags(s) == ("--aa adaptive --aa-threshold 0.03 --aa-depth 2 --max-depth 5 --light-samples 9 "
                               "--light-adaptive 1 --spectral-samples 8")


def test_time_to_reach_takes_the_cheapest_point_of_each_family():
    from ci.accuracy_report import reach_table, time_to_reach

    def pt(engine, t, de, adaptive=False, label="x"):
        s = {"aa": "adaptive" if adaptive else "stratified", "light_adaptive": -1}
        return {"engine": engine, "trace_seconds": t, "mean_de": de, "settings": s, "label": label, "antialias": []}
    doc = {"points": [pt("whitted", 1.0, 0.9, label="a"), pt("whitted", 0.5, 0.4, label="b"),
                      pt("whitted", 2.0, 0.2, label="c"), pt("whitted", 0.3, 0.3, True, "d"),
                      pt("povray", 0.2, 1.5, label="e")]}
    rows = {(r["family"], r["level"]): (r["seconds"], r["label"]) for r in time_to_reach(doc)}
    assert rows[("Whitted uniform", 1.0)] == (0.5, "b") and rows[("Whitted uniform", 0.25)] == (2.0, "c")
    assert rows[("Whitted adaptive", 0.25)] == (None, None) and rows[("Whitted adaptive", 0.5)] == (0.3, "d")
    assert rows[("POV-Ray uniform", 1.0)] == (None, None)
    assert ("POV-Ray adaptive", 1.0) not in rows              # no such points: no row
    assert "| POV-Ray uniform | not reached | not reached | not reached |" in reach_table(doc)
