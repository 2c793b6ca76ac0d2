"""`whitted.cli.run` (the console script) ends the process without the interpreter's teardown: its exit
status, what it printed and the exit handlers registered while it ran are kept; an exception ends the
usual way. Each case runs in a fresh interpreter with `main` replaced by a stand-in."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: A fresh interpreter: whitted.cli.run() with main() replaced by the body given in argv[1].
_RUN = r"""
import atexit, sys
import whitted.cli as cli
def main():
    atexit.register(lambda: print("handler ran", flush=True))     # as a library's clean-up would
    print("printed, not flushed", end="")
    exec(sys.argv[1])
    return int(sys.argv[2])
cli.main = main
cli.run()
"""


def _run(body: str, code: int = 0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _RUN, body, str(code)], cwd=ROOT, capture_output=True,
                          text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))


def test_the_status_the_output_and_the_exit_handlers_are_kept():
    done = _run("pass", 3)
    assert done.returncode == 3
    assert done.stdout == "printed, not flushedhandler ran\n"
    assert done.stderr == ""


#: A module global whose finaliser prints: it runs only when the interpreter tears its modules down.
_LATE = "class Late:\n    def __del__(self):\n        print('torn down', flush=True)\ncli.late = Late()\n"


def test_the_interpreter_is_not_torn_down():
    done = _run(_LATE)
    assert done.returncode == 0
    assert "torn down" not in done.stdout


def test_an_exception_ends_the_usual_way():
    done = _run(_LATE + "raise RuntimeError('a bug')")
    assert done.returncode == 1
    assert "RuntimeError: a bug" in done.stderr
    assert done.stdout == "printed, not flushedhandler ran\ntorn down\n"     # the teardown ran
