"""The frame writer: frame N's images are written on a thread of their own while frame N+1 converts and
traces, and every frame is finished (its lines, its record) in plan order. The progress steps when a
frame is rendered (the executor's), so that it never waits for the next frame's tiles.

One frame at most is in flight, so a batch holds two images at most (the one being written, the one
just rendered). A frame's line and record come when its files are complete; a write that fails is that
frame's failure, with the message a write on the main thread gives. Every message the batch prints
goes through `settling(report)`, which first finishes the frame in flight, so lines keep frame order.
On an interrupt the frame in flight is waited for (its write is atomic: tracer.atomic), so the run
leaves whole frames or none; a KeyboardInterrupt raised inside the write (SIGTERM's handler runs on
the main thread, so only a test does that) records that frame as interrupted.
"""

from __future__ import annotations

import concurrent.futures as cf
import time

from whitted.job import INTERRUPTED, FrameRecord, Rendered, emit, failed_record, finish_frame, job_record, \
    write_frame


class FrameWriter:
    """Writes rendered frames one at a time on a worker thread; finishes them in order into `records`."""

    def __init__(self, report, progress, records: list[FrameRecord], single: bool):
        self._report, self._progress, self._records, self._single = report, progress, records, single
        self._pool = cf.ThreadPoolExecutor(max_workers=1, thread_name_prefix="whitted-write")
        self._in_flight: tuple[Rendered, cf.Future] | None = None

    def submit(self, frame: Rendered) -> None:
        """Write `frame` in the background, once the frame before it is finished."""
        self.settle()
        self._in_flight = (frame, self._pool.submit(write_frame, frame))

    def record(self, rec: FrameRecord) -> None:
        """Append a record that needs no write (a failed or skipped job), after the frame in flight."""
        self.settle()
        self._records.append(rec)

    def settle(self) -> None:
        """Wait for the frame in flight and finish it: its lines and its record. A Ctrl-C
        while waiting propagates and leaves the frame in flight (`close` still waits for it)."""
        if self._in_flight is None:
            return
        frame, future = self._in_flight
        cf.wait([future])
        self._in_flight = None
        exc = future.exception()
        self._progress.clear()
        if isinstance(exc, KeyboardInterrupt):
            self._records.append(job_record(frame.job, INTERRUPTED, seconds=time.perf_counter() - frame.started))
            raise exc
        if exc is None:
            rec = finish_frame(frame, future.result(), self._report, self._single)
        elif isinstance(exc, Exception):
            rec = failed_record(frame.job, exc, frame.started, self._report)
        else:
            raise exc
        emit(rec, frame.job, self._report)
        self._records.append(rec)

    def settle_after_interrupt(self) -> None:
        """After an interrupt: finish the frame in flight as its write came out (a second Ctrl-C while
        waiting gives up on its record; `close` still waits for the file)."""
        try:
            self.settle()
        except KeyboardInterrupt:
            pass

    def close(self) -> None:
        """Wait for any write still running (nothing is left half-written) and stop the thread."""
        self._pool.shutdown(wait=True)

    def settling(self, report) -> SettlingReport:
        """`report`, finishing the frame in flight before each message, so that lines keep frame order."""
        return SettlingReport(report, self.settle)


class SettlingReport:
    """A reporter that calls `settle()` before every message (`MESSAGES`), and is `report` otherwise."""

    MESSAGES = frozenset({"info", "detail", "warn", "error"})

    def __init__(self, report, settle):
        self._report, self._settle = report, settle

    def __getattr__(self, name):
        attr = getattr(self._report, name)
        if name not in self.MESSAGES:
            return attr

        def say(text: str) -> None:
            self._settle()
            attr(text)
        return say
