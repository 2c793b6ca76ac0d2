"""Progress for a batch render: a bar on a terminal, Alfred/Tractor `ALF_PROGRESS n%` lines, or nothing.

`auto` is a bar when stderr is a terminal and nothing otherwise (farm logs stay
clean); the bar is tqdm's (elapsed time, rate, ETA, terminal width handled).
`alfred` prints `ALF_PROGRESS n%` (husk -V a, parsed by Tractor and by
Deadline's husk plugin with `ALF_PROGRESS ([0-9]+)`) at the start and after
every frame, never above 100: that format is ours to keep exact.

Within a frame, `within(done, total)` is the renderer's progress callback
(`tracer.render.render(progress=...)`, called from its worker threads after each
batch of tiles): the bar moves by the frame's share and shows `frame n%`, and
`alfred` prints a line whenever the whole run's percentage goes up, so a long
frame shows that it is alive. The last batch of a frame is left to `advance`.
"""

from __future__ import annotations

import sys
import threading

MODES = ("auto", "bar", "alfred", "none")


class Progress:
    """Shows nothing: the count of jobs done, and the share of the current one (`fraction`)."""

    def __init__(self, total: int, stream):
        self.total, self.done, self.stream = max(total, 1), 0, stream
        self.fraction = 0.0
        self.lock = threading.Lock()

    def start(self) -> None: ...

    def advance(self) -> None:
        with self.lock:
            self.done += 1
            self.fraction = 0.0

    def within(self, done: int, total: int) -> None:
        """The current job is `done` of `total` units through (tiles; any thread may call)."""
        if total <= 0 or not 0 <= done < total:
            return
        with self.lock:
            if done / total > self.fraction:
                self.fraction = done / total
                self.moved()

    def moved(self) -> None:
        """`fraction` went up (called with the lock held)."""

    def clear(self) -> None: ...
    def draw(self) -> None: ...
    def finish(self) -> None: ...

    @property
    def percent(self) -> int:
        return min(100, int(100 * (self.done + self.fraction) / self.total))


class AlfredProgress(Progress):
    """`ALF_PROGRESS n%` at the start and after every job; within a job, whenever n goes up."""

    def __init__(self, total: int, stream):
        super().__init__(total, stream)
        self.printed = -1

    def start(self) -> None:
        self._line()

    def advance(self) -> None:
        super().advance()
        self._line()

    def moved(self) -> None:
        if self.percent > self.printed:
            self._line()

    def _line(self) -> None:
        self.printed = self.percent
        print(f"ALF_PROGRESS {self.printed}%", file=self.stream, flush=True)


class BarProgress(Progress):
    """tqdm's bar: `[####......] 3/10 frames, frame 45%`, with elapsed time and ETA (from the frames'
    shares too); cleared before each log line. Redrawn within a frame when its whole percent changes."""

    FORMAT = "[{bar:30}] {desc}{postfix} {elapsed}<{remaining}"

    def __init__(self, total: int, stream):
        super().__init__(total, stream)
        self.bar = None
        self.shown = 0

    def start(self) -> None:
        from tqdm import tqdm
        self.bar = tqdm(total=self.total, file=self.stream, bar_format=self.FORMAT, ascii=".#", mininterval=0,
                        dynamic_ncols=True, leave=True, desc=self._frames())

    def _frames(self) -> str:
        return f"{self.done}/{self.total} frames"

    def advance(self) -> None:
        super().advance()
        if self.bar is not None:
            with self.lock:
                self.shown = 0
                self.bar.n = self.done
                self.bar.set_description_str(self._frames(), refresh=False)
                self.bar.set_postfix_str("", refresh=False)
                self.bar.refresh()

    def moved(self) -> None:
        share = int(100 * self.fraction)
        if self.bar is not None and share > self.shown:
            self.shown = share
            self.bar.n = self.done + self.fraction
            self.bar.set_postfix_str(f"frame {share}%", refresh=False)
            self.bar.refresh()

    def clear(self) -> None:
        if self.bar is not None:
            self.bar.clear()

    def draw(self) -> None:
        if self.bar is not None:
            self.bar.refresh()

    def finish(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def make_progress(mode: str, total: int, stream=None) -> Progress:
    stream = stream or sys.stderr
    if mode == "auto":
        mode = "bar" if getattr(stream, "isatty", lambda: False)() else "none"
    return {"bar": BarProgress, "alfred": AlfredProgress, "none": Progress}[mode](total, stream)
