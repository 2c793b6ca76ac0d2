"""The whole scene suite, as CI runs it: every scene of scenes/manifest.toml against POV-Ray and against
its stored baseline. The report lands in out/report (kept as CI's artifact)."""

import json
import shutil
from pathlib import Path

import pytest

from ci.gates import FAIL
from ci.regress import exit_status, run_suite
from ci.report import write_report

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.povray, pytest.mark.slow,
              pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed: apt-get install povray")]


def test_every_scene_passes_its_gates():
    report = ROOT / "out" / "report"
    lines = []
    summary = run_suite(ROOT / "scenes", report, jobs=2, progress=lines.append,
                        command="pytest tests/ci/test_suite.py")
    paths = write_report(summary, report)
    assert json.loads(Path(paths["summary"]).read_text())["totals"] == summary["totals"]
    failed = [e for e in summary["scenes"] if e["status"] == FAIL]
    detail = "\n".join(f"{e['name']}: {e['tiers'].get('cross', {}).get('broken')} "
                       f"{e['tiers'].get('self', {}).get('broken')} {e['problems']}" for e in failed)
    assert exit_status(summary) == 0, f"failed scenes (report: {paths['html']}):\n{detail}\n" + "\n".join(lines)
    missing = [e["name"] for e in summary["scenes"] if e["tiers"]["self"]["status"] == "MISSING"]
    assert missing == [], f"scenes without a baseline (run `whitted regress scenes --update-baselines`): {missing}"


def test_update_baselines_says_what_changed(tmp_path):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    shutil.copy(ROOT / "scenes" / "prim_sphere.usda", scenes)
    (scenes / "manifest.toml").write_text(
        '[defaults]\nwidth = 40\nheight = 30\nspp = 1\n\n[scenes.prim_sphere]\nfile = "prim_sphere.usda"\n')
    kw = dict(jobs=1, progress=lambda s: None)
    first = run_suite(scenes, tmp_path / "r1", update_baselines=True, **kw)
    assert first["scenes"][0]["baseline_update"] == "new"
    again = run_suite(scenes, tmp_path / "r2", update_baselines=True, **kw)
    assert again["scenes"][0]["baseline_update"] == "unchanged"
    assert again["scenes"][0]["tiers"]["self"]["status"] == "PASS"
    # a different image is reported as changed, with its size
    (scenes / "manifest.toml").write_text(
        '[defaults]\nwidth = 40\nheight = 30\nspp = 1\nmax_depth = 0\n\n[scenes.prim_sphere]\nfile = "prim_sphere.usda"\n')
    text = (scenes / "prim_sphere.usda").read_text().replace("0.75, 0.1, 0.08", "0.1, 0.75, 0.08")
    (scenes / "prim_sphere.usda").write_text(text)
    changed = run_suite(scenes, tmp_path / "r3", update_baselines=True, **kw)
    assert changed["scenes"][0]["baseline_update"].startswith("changed (mean Delta E")
