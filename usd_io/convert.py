"""`load_scene`: one USD stage at one time code -> a `tracer.scene.Scene` plus warnings.

Geometry comes first (a broken transform is reported at the prim that has
it), then the world bounds (for the default camera and the lights' fade
distance), the camera, the lights (the default light needs the camera), the fog (from the
stage's RenderSettings prim, `usd_io.atmosphere`).
Everything is read at one `Usd.TimeCode`; any USD error met on the way, or a
scene invariant broken, becomes a UsdLoadError naming the file.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from pxr import Gf, Tf, Usd, UsdGeom

from tracer import scene as S
from tracer.builder import SceneBuilder
from usd_io.atmosphere import read_fog
from usd_io.camera import CONFORM_POLICY, choose_camera
from usd_io.emit import GeometryEmitter
from usd_io.instancer import require_no_cycle
from usd_io.lights import add_default_light, add_lights
from usd_io.materialx import Looks
from usd_io.materials import MaterialTable
from usd_io.render_settings import settings_prim
from usd_io.report import Report, UsdLoadError, stage_file
from usd_io.stage import choose_time, open_stage, tf_message
from usd_io.stage_cache import StageCache
from usd_io.subdiv_level import SubdivLevels
from usd_io.traverse import DRAWN_PURPOSES, walk
from usd_io.xforms import Transforms

FADE_FRACTION = 1e-4  # light fade distance per unit of the scene's bounding-box diagonal (docs/shading.md)


@dataclass(frozen=True)
class Conversion:
    """The scene, the warnings met on the way, the time code read (None = Default), the camera used."""

    scene: S.Scene
    warnings: tuple[str, ...]
    time: float | None
    camera_path: str | None


def load_scene(path, *, frame: float | None = None, camera: str | None = None, width: int = 320,
               height: int = 240, spp: int = 1, max_depth: int = 5,
               light_samples: int = S.Settings.light_samples,
               spectral_samples: int = S.Settings.spectral_samples, stage: Usd.Stage | None = None,
               conform: str = CONFORM_POLICY, settings: str | None = None,
               subdiv_level: int | None = None, aa: str = S.Settings.aa,
               aa_threshold: float = S.Settings.aa_threshold, aa_depth: int = S.Settings.aa_depth,
               light_adaptive: int = S.Settings.light_adaptive, cache: StageCache | None = None) -> Conversion:
    """Convert the USD file at `path`; raises UsdLoadError if it cannot be converted.

    frame: the time code to read (None: the stage's startTimeCode if it authors
    a time range, else Default). camera: the path of the Camera prim to render
    through (None: see `usd_io.camera`). stage: the stage already opened from
    `path` (`usd_io.stage.open_stage`), so a batch of frames opens it once.
    conform: the aspectRatioConformPolicy fitting the film window to the image.
    settings: the RenderSettings prim path (--settings; None: the stage's own,
    `usd_io.render_settings.settings_prim`) that disableDepthOfField and fog come from.
    spectral_samples: the wavelengths white light splits into at dispersive glass
    (`tracer.scene.Settings`). subdiv_level: how often subdivision surfaces are refined (None: about a
    pixel per refined face, capped; `usd_io.subdiv_level`). aa, aa_threshold, aa_depth, light_adaptive:
    the sampling of `tracer.scene.Settings`. cache: a `usd_io.stage_cache.StageCache` of `stage` that the
    batch's frames share (what time cannot change is converted once); the Scene is the same without it.
    """
    scene_settings = S.Settings(width=width, height=height, spp=spp, max_depth=max_depth,
                                light_samples=light_samples, spectral_samples=spectral_samples, aa=aa,
                                aa_threshold=aa_threshold, aa_depth=aa_depth, light_adaptive=light_adaptive)
    report = Report()
    if stage is None:
        stage = open_stage(path, report)
    if cache is not None and cache.stage is not stage:
        raise ValueError("load_scene: the cache belongs to another stage")
    try:
        return _convert(stage, str(path), report, scene_settings, frame, camera, conform,
                        settings_prim(stage, settings), subdiv_level, cache)
    except Tf.ErrorException as exc:
        raise UsdLoadError(f"USD failed while converting: {tf_message(exc)}", file=stage_file(stage)) from None
    except S.SceneError as exc:
        raise UsdLoadError(str(exc), file=stage_file(stage)) from None


def _convert(stage: Usd.Stage, source: str, report: Report, settings: S.Settings, frame, camera,
             conform: str, render_settings: Usd.Prim | None, subdiv_level: int | None = None,
             cache: StageCache | None = None) -> Conversion:
    time = choose_time(stage, frame, report)
    if time.IsDefault():
        cache = None   # what cannot vary over the time codes may still differ at Default (usd_io.stage_cache)
    # before USD computes any bounds: it would recurse until the stack overflows
    require_no_cycle(stage, cache)
    transforms = Transforms(time, cache)
    builder = SceneBuilder()
    found = walk(stage.GetPseudoRoot(), time, report, cache=cache)
    frame_bounds = functools.cache(lambda: world_bounds(stage, time, cache))   # once: the camera and the lights

    @functools.cache
    def chosen_camera():   # first asked for by a subdivision surface's default level, else after the geometry
        return choose_camera(stage, camera, time, transforms, settings.width, settings.height,
                             frame_bounds(), report, conform=conform, settings=render_settings, cache=cache)

    levels = SubdivLevels(subdiv_level, lambda: chosen_camera()[0], settings.width, settings.height, report)
    materials = MaterialTable(builder, time, report, Looks(stage, report), cache)
    GeometryEmitter(builder, materials, transforms, time, report, levels, cache).add(found)
    bounds = frame_bounds()
    scene_camera, camera_path = chosen_camera()
    fade = fade_distance(bounds)
    add_lights(found.lights, time, transforms, builder, fade, report, cache)
    if builder.light_count == 0 and not builder.has_environment:   # a dome alone lights the stage
        add_default_light(scene_camera, bounds, builder, fade, report, unsupported_only=bool(found.lights))
    atmosphere = read_fog(render_settings, time, report)
    scene = builder.build(scene_camera, settings, source=source, atmosphere=atmosphere,
                          frame=None if time.IsDefault() else time.GetValue(),
                          up_axis=str(UsdGeom.GetStageUpAxis(stage)),
                          meters_per_unit=float(UsdGeom.GetStageMetersPerUnit(stage)))
    return Conversion(scene, report.warnings(), scene.frame, camera_path)


def world_bounds(stage: Usd.Stage, time: Usd.TimeCode, stage_cache: StageCache | None = None) -> Gf.Range3d:
    """The world-space bounding box of everything drawn (purposes default and render). With a
    `usd_io.stage_cache.StageCache`, one UsdGeom.BBoxCache serves the batch, moved from time to time
    (`SetTime` keeps what USD found cannot vary, so only the varying prims are bounded again)."""
    if stage_cache is None:
        cache = UsdGeom.BBoxCache(time, list(DRAWN_PURPOSES))
    else:
        cache = stage_cache.fact("bounds", lambda: UsdGeom.BBoxCache(time, list(DRAWN_PURPOSES)))
        cache.SetTime(time)
    bounds = _bound(cache, stage.GetPseudoRoot())
    finite = bounds.IsEmpty() or np.all(np.isfinite([*bounds.GetMin(), *bounds.GetMax()]))
    return bounds if finite else Gf.Range3d()  # a NaN transform somewhere not drawn: no usable bounds


def _bound(cache: UsdGeom.BBoxCache, prim: Usd.Prim) -> Gf.Range3d:
    """The prim's world bounds; where USD cannot compute them (a PointInstancer whose prototype does not
    exist raises "Invalid prim: null prim"), the union of its children's, so one broken prim (reported
    where it is converted) leaves out only itself."""
    try:
        return cache.ComputeWorldBound(prim).ComputeAlignedRange()
    except Tf.ErrorException:
        out = Gf.Range3d()
        for child in prim.GetChildren():
            out.UnionWith(_bound(cache, child))
        return out


def fade_distance(bounds: Gf.Range3d) -> float:
    """FADE_FRACTION times the bounds' diagonal (FADE_FRACTION itself for empty or flat-zero bounds)."""
    diagonal = 0.0 if bounds.IsEmpty() else float(bounds.GetSize().GetLength())
    return FADE_FRACTION * diagonal if np.isfinite(diagonal) and diagonal > 0 else FADE_FRACTION
