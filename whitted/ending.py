"""How the `whitted` process ends: its exit handlers run, the interpreter's teardown does not.

After the command's work the interpreter tears itself down: it clears every
module and runs full garbage collections over the million objects numpy,
usd-core and Numba made, 0.4-0.5 s of CPU time and up to a second of wall
time on a busy machine, after the last image is already written. Nothing of
ours needs that teardown: files are closed when written, the Dask client and
cluster are closed by their executor, and the libraries' own clean-ups are
exit handlers (atexit), which still run. The process then ends with os._exit,
after flushing stdout and stderr, as a multiprocessing child does.
"""

from __future__ import annotations

import atexit
import os
import sys

#: The exit status Python gives when flushing stdout or stderr fails at exit (a closed pipe).
EXIT_FLUSH_FAILED = 120


class Ending:
    """The last exit handler: flush the standard streams and end the process with `code`.

    Registered before the command runs, so that it runs after every handler registered later (atexit
    runs them last in, first out): the libraries imported by the command clean up first. Python's
    exit has joined the non-daemon threads before any handler runs."""

    def __init__(self):
        self.code = 0

    def __call__(self) -> None:
        code = self.code
        for stream in (sys.stdout, sys.stderr):
            try:
                if stream is not None:
                    stream.flush()
            except (OSError, ValueError):
                code = code or EXIT_FLUSH_FAILED
        os._exit(code)


def run_then_end(command) -> None:
    """Exit with `command()`'s status without the interpreter's teardown. An exception (a traceback,
    an interrupt, argparse's SystemExit) leaves the usual exit in place: those are not the fast path."""
    ending = Ending()
    atexit.register(ending)
    try:
        ending.code = command()
    except BaseException:
        atexit.unregister(ending)
        raise
    sys.exit(ending.code)
