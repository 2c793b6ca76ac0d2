"""A plain render loads only the libraries it uses: the others are imported where they are needed,
because each one is start-up time that every `whitted render` process pays (benchmarks/start_up.py)."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: Libraries a render of a stage without MaterialX looks, colour temperatures, --dask, reports or
#: plots never needs, and who imports each one when it is needed.
NOT_ON_A_PLAIN_RENDER = {
    "MaterialX": "usd_io.materialx.Looks._read and usd_io.mtlx_surface, for a stage with MaterialX looks",
    "colour": "tracer.colour_science.import_colour, for a colour temperature or a spectrum",
    "dask": "whitted.dask_executor, for --dask",
    "distributed": "whitted.dask_executor, for --dask",
    "jinja2": "ci.report, for the HTML report",
    "matplotlib": "the accuracy plots",
}

#: A fresh interpreter: what `whitted render` imports, the demo scene converted, then the
#: libraries above that are loaded.
_PROBE = r"""
import json, sys
import whitted.cli, usd_io, tracer.render, tracer.image
usd_io.load_scene(sys.argv[1], width=8, height=6)
print(json.dumps(sorted(name for name in json.loads(sys.argv[2]) if name in sys.modules)))
"""


def test_a_plain_render_imports_none_of_the_libraries_it_does_not_use():
    out = subprocess.run([sys.executable, "-c", _PROBE, str(ROOT / "scenes" / "whitted.usda"),
                          json.dumps(sorted(NOT_ON_A_PLAIN_RENDER))],
                         cwd=ROOT, capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    loaded = json.loads(out.stdout.splitlines()[-1])
    assert loaded == [], {name: NOT_ON_A_PLAIN_RENDER[name] for name in loaded}



#: A fresh interpreter: import_render_path with the collector on (or off), then what it did, as JSON.
_START = r"""
import gc, json, sys
if sys.argv[1] == "off":
    gc.disable()
collections = []
gc.callbacks.append(lambda phase, info: collections.append(info["generation"]) if phase == "start" else None)
from whitted.start_up import import_render_path
collections.clear()            # only what the call itself ran
import_render_path(renders_here=True)
during, frozen = len(collections), gc.get_freeze_count()
import_render_path(renders_here=True)
print(json.dumps(dict(collections=during, frozen=frozen, again=gc.get_freeze_count() - frozen,
                      enabled=gc.isenabled(), renderer="tracer.render" in sys.modules)))
"""


def _start_up(collector: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _START, collector], cwd=ROOT, capture_output=True, text=True,
                         check=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return json.loads(out.stdout.splitlines()[-1])


def test_the_render_path_is_imported_without_a_collection_and_frozen():
    seen = _start_up("on")
    assert seen["collections"] == 0                  # the collector is paused while the libraries load
    assert seen["frozen"] > 100_000                  # what they made: numpy, usd-core, Numba, the tracer
    assert seen["again"] == 0                        # once per process
    assert seen["enabled"] and seen["renderer"]


def test_a_collector_switched_off_stays_off():
    seen = _start_up("off")
    assert not seen["enabled"] and seen["renderer"]
