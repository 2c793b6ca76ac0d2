"""The scene IR and the facts both renderers need are plain Python and numpy: importing every module of
`usd_io` and `pov_export` loads no module of ours that compiles Numba code (docs/architecture.md).

Two exceptions import the `numba` package itself, and compile nothing:
- `tracer.colour_science.import_colour`: the project rule "import numba before colour-science" (colour
  replaces a missing scipy with a mock, and numba imported after it breaks);
- `tracer/__init__.py`: it points numba's config at the kernel cache directory, which must happen before
  any kernel module is decorated.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: The only modules of ours that may import the numba package (see the module docstring).
_NUMBA_IMPORTERS = ("tracer/__init__.py", "tracer/colour_science.py")
#: Compiled on demand: `pov_export.meshes` imports it inside the function that writes the rows of a
#: scene of millions of mesh rows (`pov_export.meshes.COMPILED_FROM`), never at module level; the probe
#: leaves it out of the walk and checks that nothing else loaded it.
_ON_DEMAND = ("pov_export.rowtext",)

#: Run in a fresh interpreter: imports every module of the two packages, then reports (as JSON) the
#: `tracer` modules loaded, which of them compile Numba code (an @njit in the source, or a numba object
#: among the module's globals), and the first frame of our code that imported `numba`.
_PROBE = r'''
import importlib, json, pkgutil, sys, traceback
from pathlib import Path

root = Path(sys.argv[1]).resolve()
ON_DEMAND = json.loads(sys.argv[2])
first_numba = []

class Watch:
    """Records who imports numba first; finds nothing itself (the normal finders do the import)."""
    def find_spec(self, name, path=None, target=None):
        if name == "numba" and not first_numba:
            ours = [f for f in traceback.extract_stack()
                    if not f.filename.startswith("<") and Path(f.filename).resolve().is_relative_to(root)]
            first_numba.append(f"{Path(ours[-1].filename).resolve().relative_to(root)}:{ours[-1].lineno}"
                               if ours else "(not our code)")
        return None

sys.meta_path.insert(0, Watch())
loaded = []
for package in ("usd_io", "pov_export"):
    pkg = importlib.import_module(package)
    loaded.append(package)
    for info in pkgutil.walk_packages(pkg.__path__, package + "."):
        if info.name in ON_DEMAND:
            continue
        importlib.import_module(info.name)
        loaded.append(info.name)

def numba_globals(module):
    out = []
    for name, value in vars(module).items():
        origin = getattr(value, "__name__", "") if isinstance(value, type(sys)) else type(value).__module__
        owner = getattr(value, "__module__", "") or ""
        if any(str(m).split(".")[0] == "numba" for m in (origin, owner)):
            out.append(name)
    return out

offenders = {}
tracer_modules = sorted(n for n in sys.modules if n == "tracer" or n.startswith("tracer."))
for name in tracer_modules:
    module = sys.modules[name]
    source = Path(module.__file__).read_text() if getattr(module, "__file__", None) else ""
    why = (["@njit in its source"] if "@njit" in source else []) + [f"numba global {g}" for g in numba_globals(module)]
    if why:
        offenders[name] = why
print(json.dumps({"loaded": loaded, "tracer": tracer_modules, "offenders": offenders,
                  "first_numba": first_numba[0] if first_numba else None,
                  "on_demand_loaded": [n for n in ON_DEMAND if n in sys.modules]}))
'''


def _probe() -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run([sys.executable, "-c", _PROBE, str(ROOT), json.dumps(_ON_DEMAND)], capture_output=True,
                         text=True, env=env, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_usd_io_and_pov_export_load_no_numba_module_of_ours():
    report = _probe()
    assert "usd_io.geometry" in report["loaded"] and "pov_export.sdl" in report["loaded"]
    assert "tracer.scene" in report["tracer"]          # the probe sees the tracer modules they do load
    assert report["offenders"] == {}, f"modules with Numba code imported by usd_io/pov_export: {report['offenders']}"
    assert report["on_demand_loaded"] == [], f"loaded at import time: {report['on_demand_loaded']}"
    first = report["first_numba"]
    assert first is None or first.split(":")[0] in _NUMBA_IMPORTERS, (
        f"numba first imported from {first}, not by {' or '.join(_NUMBA_IMPORTERS)}")


def test_the_probe_finds_a_numba_module():
    """The detection itself: the kernel-side texture lookup (tracer.textures) is an offender when loaded."""
    probe = _PROBE.replace('for package in ("usd_io", "pov_export"):',
                           'importlib.import_module("tracer.textures")\nfor package in ():')
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run([sys.executable, "-c", probe, str(ROOT), "[]"], capture_output=True, text=True, env=env,
                         cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    offenders = json.loads(run.stdout.strip().splitlines()[-1])["offenders"]
    assert "@njit in its source" in offenders["tracer.textures"]
    assert "numba global njit" in offenders["tracer.vec"]
