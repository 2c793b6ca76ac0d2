"""Where a plan's jobs run: the `Executor` protocol, and the local executor (this process, in order).

An executor runs every job of a plan and appends one `FrameRecord` per job
(and per scene that could not be opened) to `records`, in plan order, calling
`progress.advance()` after each (the local executor also feeds it the frame's tiles as they finish,
`progress.within`); on Ctrl-C it records what it was doing and
lets KeyboardInterrupt propagate. `whitted.dask_executor` is the other one.
`pending` walks a plan the same way for both: failed scenes and complete
outputs (--skip-existing) are recorded there, the rest is yielded to run.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Protocol

from whitted.job import INTERRUPTED, SKIPPED, FrameRecord, SceneState, emit, failed_record, incomplete_outputs, \
    is_complete, job_record, job_size, render_frame, scene_failed
from whitted.options import RenderOptions
from whitted.plan import Job, ScenePlan
from whitted.writer import FrameWriter


class Executor(Protocol):
    def run(self, plans: list[ScenePlan], report, progress, records: list[FrameRecord]) -> None:
        """Run every job of `plans`, appending their records in plan order."""


def pending(options: RenderOptions, plans: list[ScenePlan], report, progress,
            record) -> Iterator[tuple[ScenePlan, Job]]:
    """The jobs to run, in plan order; `record(rec)` is called for each failed scene and skipped job
    (already reported), and each scene's warnings are shown once before its first job."""
    for sp in plans:
        progress.clear()
        if sp.error is not None:
            record(scene_failed(sp, report))
            continue
        for w in sp.warnings:
            report.warn(w)
        for job in sp.jobs:
            progress.clear()
            if options.skip_existing:
                if is_complete(job):
                    rec = job_record(job, SKIPPED)
                    emit(rec, job, report)
                    record(rec)
                    progress.advance()
                    continue
                for out in incomplete_outputs(job):
                    w, h = job_size(job)
                    report.warn(f"{out}: incomplete (it does not read back as a whole {w} x {h} image): "
                                "rendering it again")
            yield sp, job
        sp.stage = None   # release the stage once its frames are done


class LocalExecutor:
    """Every job in this process, one after another; the kernel compiles once and is reused. Each frame's
    images are written on a thread while the next frame renders (`whitted.writer`)."""

    def __init__(self, options: RenderOptions, single: bool):
        self.options, self.single = options, single

    def run(self, plans: list[ScenePlan], report, progress, records: list[FrameRecord]) -> None:
        states: dict[str, SceneState] = {}
        writer = FrameWriter(report, progress, records, self.single)
        settled = writer.settling(report)
        current = None
        try:
            for sp, job in pending(self.options, plans, settled, progress, writer.record):
                state = states.setdefault(str(sp.path), SceneState())
                for other in states.values():
                    if other is not state:
                        other.cache = None   # a scene's stage and its conversion cache go with its last frame
                current = (job, time.perf_counter())
                try:
                    frame = render_frame(self.options, sp.stage, job, state, settled, progress=progress)
                except Exception as exc:   # a bad input (or a bug): this frame failed, the others go on
                    writer.settle()
                    rec = failed_record(job, exc, current[1], report)
                    emit(rec, job, report)
                    writer.record(rec)
                    progress.advance()
                else:
                    progress.advance()
                    writer.submit(frame)
                current = None
            writer.settle()
        except KeyboardInterrupt:
            writer.settle_after_interrupt()
            if current is not None:
                records.append(job_record(current[0], INTERRUPTED, seconds=time.perf_counter() - current[1]))
            raise
        finally:
            writer.close()
