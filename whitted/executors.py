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

from whitted.job import INTERRUPTED, SKIPPED, FrameRecord, SceneState, attempt, emit, incomplete_outputs, \
    is_complete, job_record, job_size, scene_failed
from whitted.options import RenderOptions
from whitted.plan import Job, ScenePlan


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
    """Every job in this process, one after another; the kernel compiles once and is reused."""

    def __init__(self, options: RenderOptions, single: bool):
        self.options, self.single = options, single

    def run(self, plans: list[ScenePlan], report, progress, records: list[FrameRecord]) -> None:
        states: dict[str, SceneState] = {}
        for sp, job in pending(self.options, plans, report, progress, records.append):
            state = states.setdefault(str(sp.path), SceneState())
            t0 = time.perf_counter()
            try:
                rec = attempt(self.options, sp.stage, job, state, report, self.single, progress=progress)
            except KeyboardInterrupt:
                records.append(job_record(job, INTERRUPTED, seconds=time.perf_counter() - t0))
                raise
            emit(rec, job, report)
            records.append(rec)
            progress.advance()
