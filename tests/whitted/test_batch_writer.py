"""whitted.writer: a frame's images are written on a thread while the next frame renders; its line and
record come once its files are complete, in frame order; a write that fails is that frame's failure;
an interrupt waits for the write in flight. And a batch renders the same images as frames rendered
alone (the stage cache of usd_io changes nothing)."""

import json
import re
import sys
import threading
from pathlib import Path

import numpy as np

from tracer.image import ImageError, read_image
from whitted.cli import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from whitted.job import complete_image

from cli_run import ANIM, SMALL, run as _run

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "usd_io"))
from animated_stage import write_animated  # noqa: E402

ORBIT = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "anim_orbit.usda"


def test_a_frame_line_comes_when_its_file_is_complete_and_in_frame_order(tmp_path, capsys, monkeypatch):
    import whitted.writer
    real, seen = whitted.writer.emit, []

    def emit(rec, job, report):
        seen.append((job.number, all(complete_image(o, 32, 24) for o in job.outputs)))
        real(rec, job, report)

    monkeypatch.setattr(whitted.writer, "emit", emit)
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "-o", tmp_path / "a.####.png",
                       "--frames", "1:3", *SMALL, "-v"], capsys)
    assert code == EXIT_OK
    assert seen == [(1, True), (2, True), (3, True)]
    order = [("wrote", int(m[1])) if m[1] else ("frame", int(m[2]))
             for m in re.finditer(r"^(?:wrote .*a\.(\d{4})\.(?:exr|png)$|frame (\d+) )", text, re.M)]
    assert order == [("wrote", 1), ("wrote", 1), ("frame", 1), ("wrote", 2), ("wrote", 2), ("frame", 2),
                     ("wrote", 3), ("wrote", 3), ("frame", 3)]


def test_a_failed_write_is_that_frames_failure(tmp_path, capsys, monkeypatch):
    import tracer.image
    real = tracer.image._write_atomic

    def write(buf, path, *args):
        if path.name == "a.0002.exr":
            raise ImageError(f"{path}: no space left on device")
        return real(buf, path, *args)

    monkeypatch.setattr(tracer.image, "_write_atomic", write)
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:3", *SMALL,
                       "--stats", tmp_path / "s.json"], capsys)
    assert code == EXIT_FAILED
    errors = [l for l in text.splitlines() if l.startswith("error:")]
    assert errors == [f"error: frame 2: {tmp_path / 'a.0002.exr'}: no space left on device"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.0001.exr", "a.0003.exr", "s.json"]
    stats = json.loads((tmp_path / "s.json").read_text())
    assert [f["status"] for f in stats["frames"]] == ["done", "failed", "done"]


def test_an_interrupt_while_a_write_is_in_flight_waits_for_it(tmp_path, capsys, monkeypatch):
    """Frame 1's write is held inside its fsync until frame 2's render has raised the interrupt: the run
    still ends with frame 1 whole, no temporary file, and exit 130."""
    import tracer.atomic
    import tracer.render
    events, writing, interrupted = [], threading.Event(), threading.Event()
    real_fsync, real_render = tracer.atomic._fsync, tracer.render.render

    def fsync(name):
        events.append("write started")
        writing.set()
        assert interrupted.wait(30)
        real_fsync(name)
        events.append("write finished")

    def render(scene, **kw):
        if scene.frame == 2:
            assert writing.wait(30)
            events.append("interrupt")
            interrupted.set()
            raise KeyboardInterrupt
        return real_render(scene, **kw)

    monkeypatch.setattr(tracer.atomic, "_fsync", fsync)
    monkeypatch.setattr(tracer.render, "render", render)
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:3", *SMALL,
                       "--stats", tmp_path / "s.json"], capsys)
    assert code == EXIT_INTERRUPTED
    assert events[:3] == ["write started", "interrupt", "write finished"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.0001.exr", "s.json"]
    assert complete_image(tmp_path / "a.0001.exr", 32, 24)
    assert "frame 1 anim.usda: done" in text and "interrupted: 1 frames done, 2 not rendered" in text
    stats = json.loads((tmp_path / "s.json").read_text())
    assert [f["status"] for f in stats["frames"]] == ["done", "interrupted", "not_run"]


def _same_as_alone(scene, frames, alone, tmp_path, capsys, res=SMALL):
    code, _ = _run(["render", scene, "-o", tmp_path / "b.####.exr", "--frames", frames, *res], capsys)
    assert code == EXIT_OK
    code, _ = _run(["render", scene, "-o", tmp_path / "one.exr", "--frames", str(alone), *res], capsys)
    assert code == EXIT_OK
    assert np.array_equal(read_image(tmp_path / f"b.{alone:04d}.exr"), read_image(tmp_path / "one.exr"))


def test_a_batch_frame_is_the_frame_rendered_alone(tmp_path, capsys):
    _same_as_alone(write_animated(tmp_path), "1:3", 3, tmp_path, capsys)


def test_an_orbit_batch_frame_is_the_frame_rendered_alone(tmp_path, capsys):
    _same_as_alone(ORBIT, "1:4", 4, tmp_path, capsys, res=["--res", "48", "36"])
