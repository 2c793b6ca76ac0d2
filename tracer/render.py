"""Render a `Scene`: pack it, build the BVHs, run the compiled kernel, report times and counts."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from tracer import kernel
from tracer.depth_of_field import dof_warning
from tracer.effects import Effects, analyse, kernel_args
from tracer.pack import camera_media, no_camera_media, pack
from tracer.scene import Scene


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


def compile_kernel(scene: Scene, packed=None, effects: Effects | None = None, fx: tuple | None = None) -> float:
    """Compile (or load from the on-disk cache) the kernel specialised for this scene's types and
    effects; seconds taken. fx: the effect arguments (`tracer.effects.kernel_args`), if made."""
    effects = analyse(scene) if effects is None else effects
    if fx is None:
        sources = None             # unknown for a given `packed`: kernel_args recomputes them
        if packed is None:
            sources = []
            packed = pack(scene, None, sources)
        fx = kernel_args(scene, packed, effects, sources)
    t0 = time.perf_counter()
    image = np.zeros((1, 1, 3))
    counters = np.zeros((1, kernel.N_COUNTERS), dtype=np.int64)
    kernel.render_rows(packed, no_camera_media(), *fx, 1, 1, 1, 0, 0, 0, image, counters)   # zero rows: types only
    return time.perf_counter() - t0


def render(scene: Scene, *, effects: Effects | None = None, rows: tuple[int, int] | None = None,
           all_effects: bool = False) -> RenderResult:
    """Render the whole image (or rows [r0, r1) of it; other rows stay black).

    effects: the effect set to compile in (default: what `tracer.effects.analyse` finds the scene
    calls for); all_effects: every effect on (`--effects all`), for comparison.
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
    t_build = time.perf_counter() - t0
    t_jit = compile_kernel(scene, packed, effects, fx)
    image = np.zeros((s.height, s.width, 3))
    counters = np.zeros((s.height, kernel.N_COUNTERS), dtype=np.int64)
    r0, r1 = rows if rows is not None else (0, s.height)
    t0 = time.perf_counter()
    kernel.render_rows(packed, media, *fx, s.width, s.height, s.samples_per_axis, effects.depth, r0, r1, image,
                       counters)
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
    return RenderResult(image=image, effects=effects, stats=stats, warnings=tuple(warnings))
