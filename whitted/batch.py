"""Run a batch: plan, pick the executor, show progress, report the totals, write --stats; the exit code.

Each stage is opened once (whitted.plan) and every frame of it is converted
from that open stage (what time cannot change converted once: usd_io.stage_cache);
the kernel is compiled (or loaded from the disk cache) on the first frame and reused,
and each frame is written while the next one renders (whitted.writer). A frame that fails is reported with its frame
number and the prim at fault, and the others still render. Every image goes
to a temporary name and is renamed into place (tracer.atomic), so an
interrupted run leaves whole frames or none (and the hidden temporary files of
a killed one are removed beside every planned output before the first frame); `--skip-existing` then resumes
by skipping frames whose outputs all read back as complete images of the
expected size.

Exit codes: 0 every frame done or skipped, 1 any frame failed, 2 usage error
(raised before anything renders), 130 interrupted (Ctrl-C or SIGTERM).
"""

from __future__ import annotations

import datetime
import signal
import time

from whitted.dask_executor import DaskExecutor, check_address
from whitted.errors import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, UsageError
from whitted.executors import Executor, LocalExecutor
from whitted.job import DONE, FAILED, INTERRUPTED, NOT_RUN, SKIPPED, FrameRecord, job_record
from whitted.options import RenderOptions
from whitted.plan import build_plan
from whitted.process import set_render_threads
from whitted.progress import make_progress
from whitted.stats import summary, write_stats
from whitted.targeting import tune_to_target


def interrupt_on_sigterm():
    """SIGTERM (a farm killing the task) interrupts like Ctrl-C; returns the previous handler."""
    def handler(signum, frame):
        raise KeyboardInterrupt
    try:
        return signal.signal(signal.SIGTERM, handler)
    except ValueError:   # not the main thread
        return None


def remove_stale_temporaries(jobs) -> None:
    """Delete the hidden temporary files that a killed run left beside any output of the plan
    (tracer.atomic names them), not only beside the outputs this run writes: frames that
    --skip-existing skips, or that fail, would keep theirs otherwise."""
    from tracer.atomic import remove_leftovers
    for job in jobs:
        for out in job.outputs:
            remove_leftovers(out)


def planned_outputs(jobs) -> list:
    """Every output the plan writes, resolved (what a scene's productName really names), in plan order."""
    return list(dict.fromkeys(out.resolve() for job in jobs for out in job.outputs))


def run(options: RenderOptions, report) -> int:
    """Plan (UsageError before anything renders), render every job, report, write --stats; the exit code."""
    started = datetime.datetime.now().astimezone()
    t_start = time.perf_counter()
    if options.dask:
        check_address(options.dask)
    else:
        set_render_threads(options.threads)
    if options.target_frontier and options.target is None:
        raise UsageError("--target-frontier needs --target DE")
    if options.target is not None and options.engine != "whitted":
        raise UsageError("--target chooses Whitted's sampling: it does not apply to --engine povray")
    plans = build_plan(options)
    jobs = [j for sp in plans for j in sp.jobs]
    if options.target is not None:
        tuned = tune_to_target(options, jobs, report)
        if tuned is None:
            return EXIT_FAILED
        options = tuned
    remove_stale_temporaries(jobs)
    for out in planned_outputs(jobs):
        report.info(f"output: {out}")
    single = len(jobs) + sum(sp.error is not None for sp in plans) == 1
    executor: Executor = DaskExecutor(options, options.dask) if options.dask else LocalExecutor(options, single)
    progress = make_progress(options.progress, len(jobs), report.stream)
    records: list[FrameRecord] = []
    interrupted = False
    previous = interrupt_on_sigterm()
    progress.start()
    try:
        executor.run(plans, report, progress, records)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        progress.finish()
    done_jobs = {(r.scene, r.frame, r.tile) for r in records}
    records.extend(job_record(j, NOT_RUN) for j in jobs
                   if (str(j.scene), j.number, j.tile.index if j.tile else None) not in done_jobs)
    seconds = time.perf_counter() - t_start
    totals = summary(records, seconds)
    code = EXIT_INTERRUPTED if interrupted else EXIT_FAILED if totals[FAILED] else EXIT_OK
    if interrupted:
        report.error(f"interrupted: {totals[DONE]} frames done, {totals[NOT_RUN] + totals[INTERRUPTED]} not "
                     "rendered (rerun with --skip-existing to resume)")
    if not single:
        report.info(f"{totals['frames']} frames: {totals[DONE]} done, {totals[SKIPPED]} skipped, "
                    f"{totals[FAILED]} failed in {seconds:.2f}s"
                    + (f", {totals['rays_per_second'] / 1e6:.2f} M rays/s" if totals["rays"] else ""))
    if options.stats:
        write_stats(options.stats, records, started, seconds, code)
    return code
