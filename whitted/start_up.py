"""A `whitted render` process's start-up: the libraries a render uses, imported with the garbage collector paused.

Importing numpy, usd-core, Numba and the tracer makes about a million objects
that live as long as the process. Python's cyclic garbage collector, counting
those allocations, ran some 290 collections (two of them full) during a warm
64x48 render: 0.2 s of CPU time, a tenth of the process, that found nothing
worth freeing. So the imports run with the collector paused, and what they
made is frozen (`gc.freeze`: moved to the permanent generation, which later
collections skip); the collector is then on as before for the frames.
"""

from __future__ import annotations

import atexit
import gc
import importlib

#: What every `render` process imports: the batch runner (numpy), the USD reader (usd-core, and the
#: tracer's scene with Numba), the image writer (OpenImageIO); RENDERER: what a local Whitted render adds.
RENDER_PATH = ("whitted.batch", "usd_io", "tracer.image")
RENDERER = ("tracer.render",)

_frozen = False


def import_render_path(renders_here: bool) -> None:
    """Import the modules a `render` command uses (and, if `renders_here`, the Whitted renderer: not
    for POV-Ray or a Dask client) with the garbage collector paused, then freeze what they made.

    Once per process: a later call (the command run again in the same process) imports nothing new
    and freezes nothing. The collector is left as it was found, on or off."""
    global _frozen
    if _frozen:
        return
    was_on = gc.isenabled()
    gc.disable()
    try:
        for name in RENDER_PATH + (RENDERER if renders_here else ()):
            importlib.import_module(name)
    finally:
        gc.freeze()
        _frozen = True
        # at exit the frozen objects go back to the collector, so the interpreter's last collection
        # finalises them (nanobind, OpenImageIO's bindings, reports objects it never saw freed as leaks)
        atexit.register(gc.unfreeze)
        if was_on:
            gc.enable()
