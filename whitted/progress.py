"""Progress for a batch render: a bar on a terminal, Alfred/Tractor `ALF_PROGRESS n%` lines, or nothing.

`auto` is a bar when stderr is a terminal and nothing otherwise (farm logs stay
clean); `alfred` prints `ALF_PROGRESS n%` (husk -V a, parsed by Tractor and by
Deadline's husk plugin with `ALF_PROGRESS ([0-9]+)`) at the start and after
every frame, never above 100.
"""

from __future__ import annotations

import sys
import time

MODES = ("auto", "bar", "alfred", "none")


class Progress:
    def __init__(self, total: int, stream):
        self.total, self.done, self.stream = max(total, 1), 0, stream

    def start(self) -> None: ...
    def advance(self) -> None:
        self.done += 1
    def clear(self) -> None: ...
    def draw(self) -> None: ...
    def finish(self) -> None: ...

    @property
    def percent(self) -> int:
        return min(100, int(100 * self.done / self.total))


class AlfredProgress(Progress):
    def start(self) -> None:
        self._line()

    def advance(self) -> None:
        super().advance()
        self._line()

    def _line(self) -> None:
        print(f"ALF_PROGRESS {self.percent}%", file=self.stream, flush=True)


class BarProgress(Progress):
    WIDTH = 30

    def __init__(self, total: int, stream):
        super().__init__(total, stream)
        self.t0 = time.monotonic()
        self.shown = False

    def start(self) -> None:
        self.draw()

    def advance(self) -> None:
        super().advance()
        self.draw()

    def draw(self) -> None:
        filled = int(self.WIDTH * self.done / self.total)
        elapsed = time.monotonic() - self.t0
        eta = "" if not self.done or self.done >= self.total else \
            f" ETA {elapsed / self.done * (self.total - self.done):.0f}s"
        self.stream.write(f"\r\033[K[{'#' * filled}{'.' * (self.WIDTH - filled)}] {self.done}/{self.total} "
                          f"frames {elapsed:.0f}s{eta}")
        self.stream.flush()
        self.shown = True

    def clear(self) -> None:
        if self.shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self.shown = False

    def finish(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


def make_progress(mode: str, total: int, stream=None) -> Progress:
    stream = stream or sys.stderr
    if mode == "auto":
        mode = "bar" if getattr(stream, "isatty", lambda: False)() else "none"
    return {"bar": BarProgress, "alfred": AlfredProgress, "none": Progress}[mode](total, stream)
