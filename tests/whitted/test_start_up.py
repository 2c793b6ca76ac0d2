"""A plain render loads only the libraries it uses: the others are imported where they are needed,
because each one is start-up time that every `whitted render` process pays (benchmarks/start_up.py)."""

import json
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
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    loaded = json.loads(out.stdout.splitlines()[-1])
    assert loaded == [], {name: NOT_ON_A_PLAIN_RENDER[name] for name in loaded}

