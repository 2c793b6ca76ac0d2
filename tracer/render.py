"""Render a `Scene`: pack it, build the BVHs, run the compiled kernel, report times and counts."""

from __future__ import annotations

import threading
import time
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np

from tracer import kernel
from tracer.adaptive import kernel_aa
from tracer.depth_of_field import dof_warning
from tracer.effects import Effects, analyse, kernel_args
from tracer.pack import camera_media, no_camera_media, pack
from tracer.records import kernel_records
from tracer.scene import Scene
from tracer.threads import thread_count


@dataclass(frozen=True)
class RenderStats:
    build_seconds: float      # packing + BVH construction
    jit_seconds: float        # compiling or loading the cached kernel
    trace_seconds: float
    camera_rays: int
    secondary_rays: int
    shadow_rays: int
    nonfinite_samples: int    # samples dropped for NaN/inf (0 on every scene in the suite)
    media_overflow: int       # rays nested deeper than kernel.MAX_MEDIA transparent objects
    energy_gain: int = 0      # scattering events whose children outweigh their parent (0 always)
    bad_rays: int = 0         # secondary rays with a zero or non-finite direction, not traced (0 always)

    @property
    def rays(self) -> int:
        return self.camera_rays + self.secondary_rays + self.shadow_rays

    @property
    def rays_per_second(self) -> float:
        return self.rays / self.trace_seconds if self.trace_seconds > 0 else 0.0


@dataclass(frozen=True)
class RenderResult:
    image: np.ndarray                 # (H,W,3) float64, linear Rec.709
    effects: Effects
    stats: RenderStats
    warnings: tuple = field(default=())
    split: np.ndarray | None = None   # adaptive AA: (H,W) int32 samples each pixel's splits traced


def compile_kernel(scene: Scene, packed=None, effects: Effects | None = None, fx: tuple | None = None,
                   records=None, aa=False) -> float:
    """Compile (or load from the on-disk cache) the kernel specialised for this scene's types and
    effects; seconds taken. fx: the effect arguments (`tracer.effects.kernel_args`), records: the
    kernel's records (`tracer.records.kernel_records`), if made; aa: the anti-aliasing argument
    (`tracer.adaptive.kernel_aa`; False: the scene settings')."""
    effects = analyse(scene) if effects is None else effects
    if fx is None:
        sources = None             # unknown for a given `packed`: kernel_args recomputes them
        if packed is None:
            sources = []
            packed = pack(scene, None, sources)
        fx = kernel_args(scene, packed, effects, sources)
    R = kernel_records(packed) if records is None else records
    if aa is False:
        aa = kernel_aa(scene.settings)
    t0 = time.perf_counter()
    image = np.zeros((1, 1, 3))
    counters = np.zeros((1, kernel.N_COUNTERS), dtype=np.int64)
    kernel.render_tiles(*R, no_camera_media(), *fx, aa, 1, 1, 1, 0, 0, 0, 0, 0, image,   # no tiles: types only
                        np.zeros((1, 1), dtype=np.int32), counters, np.zeros(1, dtype=np.int64))
    return time.perf_counter() - t0


def run_kernel(R, media, fx, width: int, height: int, n_sub: int, depth: int, rows: tuple[int, int],
               image: np.ndarray, cancelled=None, progress=None, threads: int | None = None, aa=None,
               split: np.ndarray | None = None, timeline: list | None = None) -> np.ndarray:
    """Render rows [r0, r1) of `image`; returns the per-tile counters (tiles, N_COUNTERS).

    aa: None (n_sub x n_sub stratified samples a pixel) or `tracer.adaptive.AdaptiveAA`, which
    writes the samples each pixel's splits took into split (H, W) int32.

    `threads` worker threads (default: Numba's thread count, which `--threads` sets) each take the
    next batch of tiles until none is left (dynamic scheduling: an uneven image keeps every thread
    busy to the end); a batch is sized from the tiles done so far to take about BATCH_SECONDS, and
    to at most a 1 / (GUIDED_SHARE threads) share of the tiles left (guided self-scheduling), so the
    last batches are small and the threads finish together. The calling thread only watches: it asks `cancelled` (None, or a callable) every WATCH_SECONDS
    and, when it says True or when the calling thread is interrupted (Ctrl-C, or SIGTERM turned into
    KeyboardInterrupt), raises the kernel's stop flag, which every worker reads before each batch of
    at most `tracer.kernel.BATCH` camera rays: the render stops within about a batch's time,
    whatever the samples per pixel (`Cancelled`, or the interrupt
    re-raised; the image is then incomplete). progress: None, or a callable given (tiles done, tiles
    in all) after each batch. Tiles are independent, so the image does not depend on the thread
    count or the batches. timeline: None, or a list given one `Batch` per batch rendered, to see
    where the threads wait (benchmarks/speed.py's threads section)."""
    r0, r1 = rows
    if split is None:
        split = np.zeros((1, 1) if aa is None else image.shape[:2], dtype=np.int32)
    n_tiles = kernel.tile_count(width, r0, r1)
    counters = np.zeros((max(n_tiles, 1), kernel.N_COUNTERS), dtype=np.int64)
    stop = np.zeros(1, dtype=np.int64)
    threads = thread_count(threads)
    lock = threading.Lock()
    state = {"next": 0, "done": 0, "busy": 0.0, "error": None}

    def take():
        with lock:
            if stop[0] or state["error"] is not None or state["next"] >= n_tiles:
                return None
            per_tile = state["busy"] / state["done"] if state["done"] else None
            batch = 1 if per_tile is None else int(min(max(BATCH_SECONDS / max(per_tile, 1e-9), 1), 4096))
            # guided: never more than a share of what is left, so that the last batches are small and
            # the threads finish together (tiles differ in cost: a batch sized by the first, cheap
            # tiles of a sky took the whole frame on one thread while the other waited)
            batch = max(1, min(batch, (n_tiles - state["next"]) // (GUIDED_SHARE * threads)))
            t0 = state["next"]
            state["next"] = min(t0 + batch, n_tiles)
            return t0, state["next"]

    began = time.perf_counter()

    def work(worker):
        _name_os_thread(b"whitted-tiles")
        try:
            while (span := take()) is not None:
                start, cpu = time.perf_counter(), time.thread_time()
                kernel.render_tiles(*R, media, *fx, aa, width, height, n_sub, depth, r0, r1, span[0], span[1], image,
                                    split, counters, stop)
                end = time.perf_counter()
                if timeline is not None:
                    timeline.append(Batch(worker, start - began, end - began, *span, time.thread_time() - cpu))
                with lock:
                    state["busy"] += end - start
                    state["done"] += span[1] - span[0]
                    done = state["done"]
                if progress is not None and not stop[0]:
                    progress(done, n_tiles)
        except BaseException as exc:     # noqa: BLE001  (re-raised in the calling thread)
            with lock:
                state["error"] = exc
            stop[0] = 1

    workers = [threading.Thread(target=work, args=(k,), daemon=True, name=f"whitted-tiles-{k}") for k in range(threads)]
    for t in workers:
        t.start()
    try:
        while any(t.is_alive() for t in workers):
            for t in workers:
                t.join(WATCH_SECONDS)
            if cancelled is not None and not stop[0] and cancelled():
                stop[0] = 1
    except BaseException:
        stop[0] = 1
        raise
    finally:
        for t in workers:
            t.join()
    if state["error"] is not None:
        raise state["error"]
    if stop[0]:
        raise Cancelled(f"render cancelled after {state['done']} of {n_tiles} tiles")
    return counters


def _name_os_thread(name: bytes) -> None:
    """Name the calling OS thread (Linux prctl PR_SET_NAME), so `top -H` and /proc show the render's
    threads; nothing where that is not available."""
    try:
        import ctypes
        ctypes.CDLL(None).prctl(15, ctypes.c_char_p(name[:15]), 0, 0, 0)
    except (OSError, AttributeError):
        pass


#: One batch of `run_kernel`'s timeline: the worker (0..threads-1), its start and end (seconds since
#: the workers were started), tiles [first, end), and the thread CPU seconds it took.
Batch = namedtuple("Batch", "worker start end first last cpu")


#: How often the calling thread of `run_kernel` asks whether to stop.
WATCH_SECONDS = 0.05


#: Wall time a batch of tiles aims at: about the longest a cancelled render keeps running.
BATCH_SECONDS = 0.05
#: A batch takes at most 1 / (GUIDED_SHARE * threads) of the tiles left (guided self-scheduling).
GUIDED_SHARE = 2


class Cancelled(Exception):
    """The render was asked to stop between tiles; the image is incomplete."""


def render(scene: Scene, *, effects: Effects | None = None, rows: tuple[int, int] | None = None,
           all_effects: bool = False, cancelled=None, progress=None, timeline: list | None = None) -> RenderResult:
    """Render the whole image (or rows [r0, r1) of it; other rows stay black).

    effects: the effect set to compile in (default: what `tracer.effects.analyse` finds the scene
    calls for); all_effects: every effect on (`--effects all`), for comparison; cancelled: None or
    a callable asked between batches of tiles, True stops the render (`Cancelled`); progress: None
    or a callable given (tiles done, tiles in all) as the frame goes; timeline: None or a list given
    the frame's batches of tiles (both `run_kernel`'s).
    """
    s = scene.settings
    if effects is None:
        effects = analyse(scene, force_all=all_effects)
    t0 = time.perf_counter()
    warnings = []
    sources = []
    packed = pack(scene, warnings, sources)
    media = camera_media(packed, scene)
    fx = kernel_args(scene, packed, effects, sources, warnings)
    if dof_warning(scene):
        warnings.append(dof_warning(scene))
    R = kernel_records(packed)
    aa = kernel_aa(s)
    if aa is not None and media.map.size > 1:
        warnings.append("adaptive anti-aliasing needs one set of camera media for the whole film, but this "
                        "orthographic film crosses a transparent object: stratified sampling used")
        aa = None
    t_build = time.perf_counter() - t0
    t_jit = compile_kernel(scene, packed, effects, fx, R, aa)
    image = np.zeros((s.height, s.width, 3))
    split = np.zeros((s.height, s.width) if aa is not None else (1, 1), dtype=np.int32)
    t0 = time.perf_counter()
    counters = run_kernel(R, media, fx, s.width, s.height, s.samples_per_axis, effects.depth,
                          rows if rows is not None else (0, s.height), image, cancelled, progress, aa=aa, split=split,
                          timeline=timeline)
    t_trace = time.perf_counter() - t0
    c = counters.sum(axis=0)
    stats = RenderStats(build_seconds=t_build, jit_seconds=t_jit, trace_seconds=t_trace,
                        camera_rays=int(c[kernel.C_CAMERA]), secondary_rays=int(c[kernel.C_SECONDARY]),
                        shadow_rays=int(c[kernel.C_SHADOW]), nonfinite_samples=int(c[kernel.C_NONFINITE]),
                        media_overflow=int(c[kernel.C_MEDIA_OVERFLOW]),
                        energy_gain=int(c[kernel.C_ENERGY_GAIN]), bad_rays=int(c[kernel.C_BAD_RAY]))
    if stats.nonfinite_samples:
        warnings.append(f"{stats.nonfinite_samples} samples were NaN or infinite and were dropped")
    if stats.media_overflow:
        warnings.append(f"{stats.media_overflow} rays entered more than {kernel.MAX_MEDIA} nested "
                        "transparent objects; the deepest were ignored")
    if stats.energy_gain:
        warnings.append(f"{stats.energy_gain} scattering events gained energy (a bug: please report)")
    if stats.bad_rays:
        warnings.append(f"{stats.bad_rays} rays had a zero or non-finite direction and were not traced")
    return RenderResult(image=image, effects=effects, stats=stats, warnings=tuple(warnings),
                        split=split if aa is not None else None)
