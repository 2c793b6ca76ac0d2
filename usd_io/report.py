"""How a conversion reports problems: the error that stops it, the warnings that do not.

A conversion either fails with one `UsdLoadError` (naming the file, the prim
when there is one, and what is wrong) or succeeds with a tuple of warnings.
Warnings about many prims with the same problem are gathered into one line
("unsupported prim type BasisCurves: /a, /b (2 prims) skipped"), so a large
stage gives a short, readable report. Every message is one line: control characters in
file and prim names are escaped (`tracer.printable`).
"""

from __future__ import annotations

from pxr import Usd

from tracer.printable import printable
from tracer.errors import InputError

_MAX_LISTED = 10  # items named in one grouped warning; the rest are counted


class UsdLoadError(InputError):
    """A USD file that cannot be converted: names the file, the prim (if any) and the problem."""

    def __init__(self, problem: str, *, file: str | None = None, prim: str | None = None):
        self.problem, self.file, self.prim = problem, file, prim
        super().__init__(printable(": ".join(part for part in (file, prim, problem) if part)))

    @classmethod
    def at(cls, prim: Usd.Prim, problem: str) -> "UsdLoadError":
        """The error for `problem` at `prim`, naming the stage's root layer file."""
        return cls(problem, file=stage_file(prim.GetStage()), prim=str(prim.GetPath()))


def stage_file(stage: Usd.Stage) -> str:
    """The file a stage was opened from (its root layer's real path, else its identifier)."""
    layer = stage.GetRootLayer()
    return layer.realPath or layer.identifier


class Report:
    """Collects warnings in first-seen order; grouped warnings list their items once each."""

    def __init__(self):
        self._entries: dict[tuple, list[str]] = {}

    def warn(self, message: str) -> None:
        """A one-off warning (repeats of the same text are dropped)."""
        self._entries.setdefault((message,), [])

    def note(self, problem: str, item: str, *, noun: str = "prim", tail: str = "") -> None:
        """Add `item` (usually a prim path) to the one warning about `problem`."""
        items = self._entries.setdefault((problem, noun, tail), [])
        if item not in items:
            items.append(item)

    def warnings(self) -> tuple[str, ...]:
        out = []
        for key, items in self._entries.items():
            if len(key) == 1:
                out.append(printable(key[0]))
                continue
            problem, noun, tail = key
            listed = ", ".join(items[:_MAX_LISTED])
            if len(items) > _MAX_LISTED:
                listed += f", ... ({len(items) - _MAX_LISTED} more)"
            count = f"{len(items)} {noun}{'' if len(items) == 1 else 's'}"
            out.append(printable(f"{problem}: {listed} ({count})" + (f" {tail}" if tail else "")))
        return tuple(out)


class Recording:
    """A Report's stand-in that passes every warning on to it and keeps the calls, so that a result
    reused later (`usd_io.stage_cache`) brings its warnings with it (`replay`)."""

    def __init__(self, report: Report):
        self._report = report
        self.calls: list[tuple[str, tuple, dict]] = []

    def warn(self, message: str) -> None:
        self.calls.append(("warn", (message,), {}))
        self._report.warn(message)

    def note(self, problem: str, item: str, **kw) -> None:
        self.calls.append(("note", (problem, item), kw))
        self._report.note(problem, item, **kw)


def replay(calls: list[tuple[str, tuple, dict]], report: Report) -> None:
    """Make the calls a `Recording` kept on `report`, in order."""
    for name, args, kw in calls:
        getattr(report, name)(*args, **kw)
