"""The long campaign's machinery (benchmarks/fuzz.py): what atheris instruments, how a worker's
counts and findings are kept, and a short coverage-guided run that ends cleanly."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
from pxr import Usd, UsdGeom

from fuzzrun import Outcome

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("fuzz_campaign", ROOT / "benchmarks" / "fuzz.py")
fuzz = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzz)


def test_atheris_leaves_the_numba_modules_uninstrumented():
    """Numba compiles its functions from their bytecode, which atheris' probes would change: every
    tracer module that uses Numba is excluded, the plain-Python ones are instrumented."""
    include, exclude = fuzz._instrumented()
    assert include == ["usd_io", "pov_export", "tracer"]
    assert {"tracer.kernel", "tracer.accel", "tracer.intersect", "tracer.bvh"} <= set(exclude)
    assert not {"tracer.pack", "tracer.effects", "tracer.scene"} & set(exclude)
    for name in exclude:
        assert "numba" in (ROOT / "tracer" / f"{name.split('.')[1]}.py").read_text(encoding="utf-8"), name


def _stage():
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.Sphere.Define(stage, "/World/Ball")
    return stage


def test_a_finding_is_kept_once_and_the_counts_survive_a_restarted_worker(tmp_path, monkeypatch):
    """Two findings that differ only in their numbers are one (000.usda, 000.txt); a worker started
    after a crash continues the counts and numbers its first new finding 001."""
    outcomes = iter([Outcome("image", ""), Outcome("finding", "ValueError: 3 bad (at usd_io/x.py:10)"),
                     Outcome("finding", "ValueError: 4 bad (at usd_io/x.py:10)"), Outcome("error", "refused"),
                     Outcome("finding", "KeyError: 'a' (at tracer/y.py:2)")])
    monkeypatch.setattr("fuzzrun.run_stage", lambda stage, povray: next(outcomes))
    first = fuzz.Tally(tmp_path, povray=False, alarm=False)
    for _ in range(3):
        first.run(_stage())
    assert sorted(p.name for p in tmp_path.glob("0*")) == ["000.txt", "000.usda"]
    assert (tmp_path / "000.txt").read_text() == "ValueError: 3 bad (at usd_io/x.py:10)\n"
    assert 'def Sphere "Ball"' in (tmp_path / "000.usda").read_text()
    second = fuzz.Tally(tmp_path, povray=False, alarm=False)
    second.run(_stage())
    second.run(_stage())
    saved = json.loads((tmp_path / "counts.json").read_text())
    assert {k: saved[k] for k in ("image", "error", "finding")} == {"image": 1, "error": 1, "finding": 3}
    assert sorted(saved["seen"].values()) == ["000", "001"]
    assert (tmp_path / "001.txt").read_text().startswith("KeyError")
    assert fuzz.Tally.read(tmp_path).startswith("5 stages in ")
    assert "3 findings (2 distinct)" in fuzz.Tally.read(tmp_path)


@pytest.mark.slow
def test_a_short_atheris_campaign_ends_cleanly(tmp_path):
    """Six seconds of the coverage-guided campaign: stages ran, the corpus grew, nothing was left
    running (current.usda removed), exit 0 and the summary line."""
    pytest.importorskip("atheris")
    out = tmp_path / "fz"
    run = subprocess.run([sys.executable, ROOT / "benchmarks" / "fuzz.py", "--minutes", "0.1", "--atheris",
                          "--no-povray", "--seed", "5", "--out", out], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    summary = [line for line in run.stdout.splitlines() if " stages in " in line]
    assert summary and "0 findings (0 distinct)" in summary[-1], run.stdout
    assert int(summary[-1].split()[0]) > 0
    assert any((out / "corpus").iterdir()) and not (out / "current.usda").exists()
