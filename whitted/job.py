"""The job runner: one frame (or tile) of one scene -> its image files and its `FrameRecord`.

Load the frame from the already open stage, render it with Whitted or
POV-Ray, write every output atomically with the render metadata, and say
what ran. A bad input (`whitted.errors.input_errors`) becomes a failed
record whose message names the file and prim; the executors decide what a
bug becomes. Warnings already shown for the scene are not repeated.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from whitted.errors import input_errors
from whitted.metadata import render_metadata
from whitted.options import RenderOptions
from whitted.plan import Job, ScenePlan

DONE, SKIPPED, FAILED, INTERRUPTED, NOT_RUN = "done", "skipped", "failed", "interrupted", "not_run"
STATUSES = (DONE, SKIPPED, FAILED, INTERRUPTED, NOT_RUN)


@dataclass
class FrameRecord:
    scene: str
    frame: float | None
    output: str | None
    outputs: list[str]
    status: str
    seconds: float = 0.0
    rays: int = 0
    rays_per_second: float = 0.0
    tile: int | None = None
    load_seconds: float = 0.0
    jit_seconds: float = 0.0
    trace_seconds: float = 0.0
    error: str | None = None
    recorded: float = field(default_factory=time.time)   # Unix time the outcome was known (outputs complete)


def job_record(job: Job, status: str, **kw) -> FrameRecord:
    """The record of `job` with `status` (and any of FrameRecord's numbers)."""
    outs = [str(o) for o in job.outputs]
    return FrameRecord(scene=str(job.scene), frame=job.number, output=outs[0] if outs else None, outputs=outs,
                       status=status, tile=job.tile.index if job.tile else None, **kw)


def complete_image(path: Path, width: int, height: int) -> bool:
    """True if `path` reads back through OpenImageIO as a whole width x height image. OIIO's errors are
    retrieved (and so cleared) either way: an ImageBuf dropped with one pending prints it to stderr."""
    import OpenImageIO as oiio
    if not path.is_file():
        return False
    buf = oiio.ImageBuf(str(path))
    try:
        if not buf.read(subimage=0, miplevel=0, force=True) or buf.has_error:
            return False
        spec = buf.spec()
        if (spec.width, spec.height) != (width, height):
            return False
        pixels = buf.get_pixels(oiio.FLOAT)
        return not buf.has_error and pixels is not None and pixels.size == width * height * spec.nchannels
    finally:
        buf.geterror()
        oiio.geterror()


def job_size(job: Job) -> tuple[int, int]:
    """The pixels the job's outputs hold: its tile's, else the frame's."""
    return (job.tile.x1 - job.tile.x0, job.tile.y1 - job.tile.y0) if job.tile else (job.width, job.height)


def is_complete(job: Job) -> bool:
    """Every output of `job` exists and reads back whole (what --skip-existing skips)."""
    w, h = job_size(job)
    return bool(job.outputs) and all(complete_image(o, w, h) for o in job.outputs)


def incomplete_outputs(job: Job) -> list[Path]:
    """The outputs of `job` that exist but do not read back whole (a render killed while writing)."""
    w, h = job_size(job)
    return [o for o in job.outputs if o.is_file() and not complete_image(o, w, h)]


@dataclass
class SceneState:
    """What one scene's frames share: warnings already shown, the effect set last printed, and the
    conversion results that time cannot change (`usd_io.stage_cache`)."""

    seen: set[str] = field(default_factory=set)
    effects: tuple | None = None
    cache: object = None   # a usd_io.stage_cache.StageCache of the open stage, or None

    def stage_cache(self, stage):
        """The StageCache of `stage` (a new one for a stage not seen before)."""
        from usd_io.stage_cache import StageCache
        if self.cache is None or self.cache.stage is not stage:
            self.cache = StageCache(stage)
        return self.cache

    def warn_once(self, text: str, report) -> None:
        if text not in self.seen:
            self.seen.add(text)
            report.warn(text)


@dataclass
class Rendered:
    """A frame rendered and not yet written: the image its outputs get and what its lines and record say."""

    job: Job
    image: np.ndarray
    metadata: dict
    window: tuple[int, int, int, int] | None
    started: float                 # perf_counter at the start of the load
    times: str                     # the detail line of times, the write's still to come
    lines: list[str]               # the detail lines after it: rays, sampling
    numbers: dict                  # FrameRecord's rays, rays_per_second, load, jit and trace seconds
    bad: int                       # NaN or infinite samples dropped


@dataclass
class Written:
    """What writing a frame's outputs came to: the perf_counter and Unix time it ended, its warnings."""

    finished: float
    recorded: float
    seconds: float
    warnings: list[str]


def render_frame(options: RenderOptions, stage, job: Job, state: SceneState, report,
                 progress=None) -> Rendered:
    """Load and render one job from the open `stage` (nothing written yet); raises the packages' errors.
    `progress` (a `whitted.progress.Progress`, or None) follows the frame's tiles as Whitted renders them,
    and is cleared before the job's own lines."""
    from usd_io import load_scene
    t0 = time.perf_counter()
    conv = load_scene(job.scene, frame=job.frame, camera=job.camera, width=job.width, height=job.height,
                      stage=stage, conform=job.conform, settings=job.settings, cache=state.stage_cache(stage),
                      **options.load_options())
    t_load = time.perf_counter() - t0
    for w in conv.warnings:
        state.warn_once(w, report)
    scene = conv.scene
    if options.engine == "povray":
        from pov_export.povray import render_povray
        from pov_export.sdl import export_warnings
        from tracer.adaptive import povray_options
        for w in export_warnings(scene):
            state.warn_once(w, report)
        res = render_povray(scene, threads=options.threads, timeout=options.timeout,
                            antialias=tuple(povray_options(scene.settings)))
        image, trace, rays, jit, bad = res.image, res.wall_seconds, 0, 0.0, 0
        times = (f"time: load {t_load:.2f}s, povray process {res.wall_seconds:.2f}s (POV-Ray trace time "
                 f"{'not reported' if res.trace_seconds is None else f'{res.trace_seconds:.2f}s'})")
        lines = []
    else:
        from tracer.render import render
        result = render(scene, all_effects=options.all_effects,
                        rows=(job.tile.y0, job.tile.y1) if job.tile else None,
                        progress=progress.within if progress is not None else None)
        if progress is not None:
            progress.clear()
        _say_effects(result.effects, state, report)
        for w in result.warnings:
            report.warn(f"frame {job.label}: {w}")
        st = result.stats
        image, trace, rays, jit, bad = result.image, st.trace_seconds, st.rays, st.jit_seconds, st.nonfinite_samples
        times = (f"time: load {t_load:.2f}s, jit {st.jit_seconds:.2f}s, build {st.build_seconds:.2f}s, "
                 f"trace {st.trace_seconds:.2f}s")
        lines = [f"rays: {st.rays:,} ({st.camera_rays:,} camera, {st.secondary_rays:,} secondary, "
                 f"{st.shadow_rays:,} shadow), {st.rays_per_second / 1e6:.2f} M rays/s"]
        if result.split is not None:
            s = scene.settings
            lines.append(f"adaptive anti-aliasing (threshold {s.aa_threshold:g}, depth {s.aa_depth}): "
                         f"{st.camera_rays / (s.width * s.height):.2f} samples per pixel, "
                         f"{np.count_nonzero(result.split) / result.split.size:.1%} of pixels split")
    metadata = render_metadata(scene, trace, options.engine, job.tile)
    window = None
    if job.tile is not None:
        image = job.tile.crop(image)
        window = (job.tile.x0, job.tile.y0, job.tile.width, job.tile.height)
    numbers = dict(rays=rays, rays_per_second=rays / trace if trace > 0 else 0.0, load_seconds=t_load,
                   jit_seconds=jit, trace_seconds=trace)
    return Rendered(job, image, metadata, window, t0, times, lines, numbers, bad)


def write_frame(frame: Rendered) -> Written:
    """Write every output of a rendered frame (atomically, tracer.image); touches no reporter, so that
    it may run on a thread of its own (whitted.writer). Raises the image writer's errors."""
    from tracer.image import write_image
    warnings: list[str] = []
    t1 = time.perf_counter()
    for out in frame.job.outputs:
        write_image(out, frame.image, frame.metadata, window=frame.window, warn=warnings.append)
    end = time.perf_counter()
    return Written(end, time.time(), end - t1, warnings)


def finish_frame(frame: Rendered, written: Written, report, single: bool) -> FrameRecord:
    """The frame's warnings and detail lines once its outputs are written, and its record."""
    say = report.info if single else report.detail
    for w in written.warnings:
        report.warn(w)
    for out in frame.job.outputs:
        say(f"wrote {out}")
    say(f"{frame.times}, write {written.seconds:.2f}s")
    for line in frame.lines:
        say(line)
    rec = job_record(frame.job, DONE, seconds=written.finished - frame.started, recorded=written.recorded,
                     **frame.numbers)
    if frame.bad:
        rec.status, rec.error = FAILED, f"{frame.bad} samples were NaN or infinite (image written without them)"
    return rec


def render_job(options: RenderOptions, stage, job: Job, state: SceneState, report, single: bool,
               progress=None) -> FrameRecord:
    """Load, render and write one job from the open `stage`, on this thread; raises the packages' errors."""
    frame = render_frame(options, stage, job, state, report, progress)
    return finish_frame(frame, write_frame(frame), report, single)


def _say_effects(fx, state: SceneState, report) -> None:
    """The effects simulated and skipped, when they differ from the scene's previous frame."""
    if state.effects == fx.active:
        return
    state.effects = fx.active
    report.info(f"effects: {', '.join(fx.active) or 'none (local shading only)'}"
                + (" (all forced on by --effects all)" if fx.forced else ""))
    for name, why in fx.skipped:
        report.info(f"  skipped {name}: {why}")


def attempt(options: RenderOptions, stage, job: Job, state: SceneState, report, single: bool,
            bugs_fail: bool = True, progress=None) -> FrameRecord:
    """render_job, a bad input turned into a failed record; a bug too if `bugs_fail` (else it is raised,
    so that a Dask task is retried). KeyboardInterrupt always propagates."""
    t0 = time.perf_counter()
    try:
        return render_job(options, stage, job, state, report, single, progress)
    except Exception as exc:
        if not bugs_fail and not isinstance(exc, input_errors()):
            raise
        return failed_record(job, exc, t0, report)


def failed_record(job: Job, exc: Exception, started: float, report) -> FrameRecord:
    """The failed record of a job that raised `exc`: a bad input's own message, else an internal error
    (its traceback on the report's stream with -v)."""
    if isinstance(exc, input_errors()):
        return job_record(job, FAILED, seconds=time.perf_counter() - started, error=str(exc))
    if report.verbose:
        traceback.print_exception(exc, file=report.stream)
    return job_record(job, FAILED, seconds=time.perf_counter() - started,
                      error=f"internal error: {type(exc).__name__}: {exc}")


def frame_line(rec: FrameRecord, label: str) -> str:
    """The one line a finished job prints."""
    scene = Path(rec.scene).name
    tile = f" tile {rec.tile}" if rec.tile is not None else ""
    if rec.status == SKIPPED:
        return f"frame {label} {scene}{tile}: skipped, {rec.output} is complete"
    speed = f", {rec.rays_per_second / 1e6:.2f} M rays/s" if rec.rays else ""
    return f"frame {label} {scene}{tile}: {rec.status} in {rec.seconds:.2f}s{speed} -> " \
           f"{', '.join(rec.outputs)}"


def emit(rec: FrameRecord, job: Job, report) -> None:
    """The frame's line, or its error line naming the frame (the message names the file and prim)."""
    if rec.status == FAILED:
        report.error(f"frame {job.label}{f' tile {job.tile.index}' if job.tile else ''}: {rec.error}")
    else:
        report.info(frame_line(rec, job.label))


def scene_failed(sp: ScenePlan, report) -> FrameRecord:
    """The record (and error line) of a scene that could not be opened: none of its frames ran."""
    report.error(sp.error)
    return FrameRecord(scene=str(sp.path), frame=None, output=None, outputs=[], status=FAILED, error=sp.error)
