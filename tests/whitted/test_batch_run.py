"""Batch rendering, step 2: per-frame lines, --skip-existing resume, failures that do not stop the
others, exit codes, the --stats JSON and the progress formats."""

import io
import json
import re

import pytest

from tracer.image import read_image
from whitted.job import complete_image
from whitted.stats import STATS_SCHEMA
from whitted.cli import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from whitted.progress import make_progress

from cli_run import ANIM, SMALL, run as _run


def test_per_frame_line(tmp_path, capsys):
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:2", *SMALL], capsys)
    assert code == EXIT_OK
    lines = [l for l in text.splitlines() if l.startswith("frame ")]
    assert len(lines) == 2
    for frame, line in zip((1, 2), lines):
        assert re.fullmatch(rf"frame {frame} anim\.usda: done in \d+\.\d\ds, \d+\.\d\d M rays/s -> "
                            rf"{re.escape(str(tmp_path / f'a.{frame:04d}.exr'))}", line), line
    assert "2 frames: 2 done, 0 skipped, 0 failed" in text


def test_skip_existing_resumes_and_rerenders_a_truncated_frame(tmp_path, capsys):
    args = ["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:3", *SMALL]
    assert _run(args, capsys)[0] == EXIT_OK
    good = read_image(tmp_path / "a.0002.exr")
    # a previous run "interrupted" by a crash of some other writer: frame 2 truncated, frame 3 missing
    data = (tmp_path / "a.0002.exr").read_bytes()
    (tmp_path / "a.0002.exr").write_bytes(data[: len(data) // 2])
    (tmp_path / "a.0003.exr").unlink()
    assert not complete_image(tmp_path / "a.0002.exr", 32, 24)
    code, text = _run([*args, "--skip-existing", "--stats", tmp_path / "s.json"], capsys)
    assert code == EXIT_OK, text
    assert "frame 1 anim.usda: skipped" in text
    assert "frame 2 anim.usda: done" in text and "frame 3 anim.usda: done" in text
    assert (read_image(tmp_path / "a.0002.exr") == good).all()
    stats = json.loads((tmp_path / "s.json").read_text())
    assert [f["status"] for f in stats["frames"]] == ["skipped", "done", "done"]
    # an image of another size is not the frame asked for
    assert not complete_image(tmp_path / "a.0001.exr", 64, 48)


def test_interrupted_run_leaves_whole_frames_and_exit_130(tmp_path, capsys, monkeypatch):
    import tracer.render
    real = tracer.render.render
    calls = []

    def render(scene, **kw):
        calls.append(scene.frame)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(scene, **kw)

    monkeypatch.setattr(tracer.render, "render", render)
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:3", *SMALL,
                       "--stats", tmp_path / "s.json"], capsys)
    assert code == EXIT_INTERRUPTED
    assert "interrupted: 1 frames done, 2 not rendered" in text and "--skip-existing" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.0001.exr", "s.json"]
    stats = json.loads((tmp_path / "s.json").read_text())
    assert [f["status"] for f in stats["frames"]] == ["done", "interrupted", "not_run"]
    assert stats["exit_code"] == EXIT_INTERRUPTED


def test_interrupted_write_leaves_no_file(tmp_path, capsys, monkeypatch):
    import tracer.atomic

    def replace(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(tracer.atomic.os, "replace", replace)
    code, _ = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:2", *SMALL], capsys)
    assert code == EXIT_INTERRUPTED
    assert list(tmp_path.iterdir()) == []        # neither the frame nor its temporary file


BROKEN_AT_2 = ANIM.read_text().replace("float focalLength.timeSamples = {1: 50, 3: 70}",
                                       "float focalLength.timeSamples = {1: 50, 2: 0, 3: 70}")


def test_a_failing_frame_does_not_stop_the_others(tmp_path, capsys):
    scene = tmp_path / "broken.usda"
    scene.write_text(BROKEN_AT_2)
    out = tmp_path / "out"
    out.mkdir()
    code, text = _run(["render", scene, "-o", out / "b.####.exr", "--frames", "1:3", *SMALL,
                       "--stats", tmp_path / "s.json"], capsys)
    assert code == EXIT_FAILED
    assert sorted(p.name for p in out.iterdir()) == ["b.0001.exr", "b.0003.exr"]
    errors = [l for l in text.splitlines() if l.startswith("error:")]
    assert len(errors) == 1
    assert "frame 2" in errors[0] and "/Camera" in errors[0] and "broken.usda" in errors[0]
    assert "3 frames: 2 done, 0 skipped, 1 failed" in text
    stats = json.loads((tmp_path / "s.json").read_text())
    failed = [f for f in stats["frames"] if f["status"] == "failed"]
    assert len(failed) == 1 and failed[0]["frame"] == 2 and "/Camera" in failed[0]["error"]


def test_a_scene_that_does_not_open_does_not_stop_the_others(tmp_path, capsys):
    code, text = _run(["render", tmp_path / "missing.usda", ANIM, "-o", tmp_path / "{stem}.exr", *SMALL],
                      capsys)
    assert code == EXIT_FAILED
    assert (tmp_path / "anim.exr").exists()
    assert text.count("error:") == 1 and "missing.usda" in text


def test_stats_schema(tmp_path, capsys):
    stats_path = tmp_path / "s.json"
    code, _ = _run(["render", ANIM, "-o", tmp_path / "a.$F4.exr", "-o", tmp_path / "a.$F4.png",
                    "--frames", "1:2", *SMALL, "--stats", stats_path], capsys)
    assert code == EXIT_OK
    doc = json.loads(stats_path.read_text())
    assert doc["schema"] == STATS_SCHEMA and doc["exit_code"] == 0
    assert {"command", "started", "finished", "machine", "totals", "frames"} <= set(doc)
    assert {"host", "platform", "processor", "cpus", "python", "numba", "numba_threads", "whitted"} <= \
        set(doc["machine"])
    t = doc["totals"]
    assert (t["frames"], t["done"], t["skipped"], t["failed"]) == (2, 2, 0, 0)
    assert t["rays"] == sum(f["rays"] for f in doc["frames"]) > 0 and t["rays_per_second"] > 0
    for f, frame in zip(doc["frames"], (1, 2)):
        assert f["scene"] == str(ANIM) and f["frame"] == frame and f["status"] == "done"
        assert f["output"] == str(tmp_path / f"a.{frame:04d}.exr")
        assert f["outputs"] == [f["output"], str(tmp_path / f"a.{frame:04d}.png")]
        assert f["seconds"] > 0 and f["rays"] > 0 and f["rays_per_second"] > 0
        assert isinstance(f["trace_seconds"], float) and f["error"] is None


def test_alfred_progress_lines(tmp_path, capsys):
    """0 at the start, every frame's share after it, and, within each frame of 4 tiles, at least one
    step between (the first tile ends a batch of its own: tracer.render.run_kernel); never down."""
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:3", *SMALL,
                       "--progress", "alfred"], capsys)
    assert code == EXIT_OK
    got = [int(p) for p in re.findall(r"^ALF_PROGRESS (\d+)%$", text, re.M)]
    assert got[0] == 0 and got[-1] == 100 and got == sorted(got) and len(got) == len(set(got))
    ends = [0, 33, 66, 100]
    assert all(e in got for e in ends)
    for lo, hi in zip(ends, ends[1:]):
        assert any(lo < p < hi for p in got), (lo, hi, got)
    frame_lines = [l for l in text.splitlines() if l.startswith("frame ")]
    assert len(frame_lines) == 3 and all(": done in " in l for l in frame_lines)


def _pieces(text: str) -> list[str]:
    """What a terminal shows line by line: the text split at newlines and carriage returns."""
    return [p for p in re.split(r"[\r\n]", text) if p.strip()]


def test_bar_moves_within_a_frame(tmp_path, capsys):
    """One frame of 64 x 48 (12 tiles): the bar shows the frame's share before the frame is done,
    and the frame's own lines start a line of their own (the bar is cleared before them)."""
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.exr", "--res", "64", "48", "--progress", "bar"],
                      capsys)
    assert code == EXIT_OK
    pieces = _pieces(text)
    shares = [int(m) for p in pieces for m in re.findall(r"^\[[.#]{30}\] 0/1 frames, frame (\d+)% ", p)]
    assert shares and all(0 < f < 100 for f in shares) and shares == sorted(shares), pieces
    assert any(re.match(r"^\[#{30}\] 1/1 frames ", p) for p in pieces), pieces
    wrote = [p for p in pieces if "wrote" in p or "effects:" in p]
    assert wrote and all(p.startswith(("wrote ", "effects: ")) for p in wrote), wrote


def test_quiet_run_prints_no_progress(tmp_path, capsys):
    """-q (stderr not a terminal, so no bar): nothing at all on a good run, within the frame either."""
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.exr", "--res", "64", "48", "-q"], capsys)
    assert code == EXIT_OK and text == ""


def test_progress_modes():
    class Tty(io.StringIO):
        def isatty(self):
            return True
    assert type(make_progress("auto", 3, io.StringIO())).__name__ == "Progress"    # a log file: nothing
    tty = Tty()
    bar = make_progress("auto", 2, tty)
    bar.start()
    bar.advance()
    bar.advance()
    bar.finish()
    assert "[" in tty.getvalue() and "2/2 frames" in tty.getvalue() and "\r" in tty.getvalue()
    quiet = io.StringIO()
    p = make_progress("none", 2, quiet)
    p.start()
    p.advance()
    assert quiet.getvalue() == ""


def test_alfred_within_a_frame_steps():
    """The run's percent with the current frame's share: printed when it goes up, the frame's last
    tiles left to the frame's own line (no duplicate), never above 100."""
    out = io.StringIO()
    p = make_progress("alfred", 2, out)
    p.start()
    p.within(1, 4)
    p.within(1, 4)          # no change: no line
    p.within(4, 4)          # the frame's end is advance()'s
    p.advance()
    p.within(2, 4)
    p.within(1, 4)          # a late report from another thread: never goes down
    p.advance()
    assert re.findall(r"^ALF_PROGRESS (\d+)%$", out.getvalue(), re.M) == ["0", "12", "50", "75", "100"]
