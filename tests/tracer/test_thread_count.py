"""The renderer's and the builder's thread count (`tracer.threads.thread_count`) is Numba's, which
`--threads` sets, read without starting Numba's own thread pool, which nothing of ours runs on.
Each case is a fresh interpreter: the pool, once started, stays for the process."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: A fresh interpreter: the scene of argv[1] rendered at 8x6 (after numba.set_num_threads(argv[2]) if
#: given), then the count tracer.threads gives and whether Numba's pool was started.
_PROBE = r"""
import json, sys
import numba
from numba.np.ufunc import parallel
import usd_io
from tracer.render import render
from tracer.threads import thread_count
if sys.argv[2] != "-":
    numba.set_num_threads(int(sys.argv[2]))
render(usd_io.load_scene(sys.argv[1], width=8, height=6).scene)
print(json.dumps(dict(count=thread_count(None), given=thread_count(3), pool=parallel._is_initialized,
                      cores=numba.config.NUMBA_NUM_THREADS)))
"""


def _probe(set_to: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _PROBE, str(ROOT / "scenes" / "whitted.usda"), set_to],
                         cwd=ROOT, capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return json.loads(out.stdout.splitlines()[-1])


def test_a_render_does_not_start_numbas_thread_pool():
    seen = _probe("-")
    assert seen["pool"] is False
    assert seen["count"] == seen["cores"] and seen["given"] == 3


def test_numbas_thread_count_once_set_is_the_count():
    seen = _probe("1")
    assert seen["pool"] is True
    assert seen["count"] == 1 and seen["given"] == 3
