"""Which effects a scene calls for, and the trace depth it can actually reach.

The renderer simulates only what is listed here; `whitted render` prints both
the effects that ran and those skipped, with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracer.dispersion import dispersion_off, kernel_dispersion
from tracer.depth_of_field import dof_requested, kernel_depth_of_field, pupil_diameter
from tracer.environment import environment_off, kernel_environment
from tracer.fog import FOG_OFF, kernel_fog
from tracer.material_terms import material_terms
from tracer.scene import ORTHOGRAPHIC, Scene
from tracer.soft_shadows import has_area_lights, kernel_soft_shadows
from tracer.textures import kernel_textures, textures_off, used_textures
from tracer.vertex_colours import has_vertex_colours, kernel_vertex_colours, vertex_colours_off


#: The kernel's effect arguments, in the order `tracer.kernel.render_tiles` takes them after `cm`.
KERNEL_ARGS = ("shadows", "refraction", "fog", "environment", "textures", "depth_of_field",
               "soft_shadows", "dispersion", "vertex_colours")
#: The effects that keep a kernel specialisation of their own: off, their argument is None, and
#: Numba prunes every `if <arg> is not None:` branch at compile time, so each combination of them is
#: one kernel in the on-disk cache. Every other effect is a run-time switch: off, its argument is a
#: value of the same type that says so (`on` False, or data that selects nothing), so scenes with
#: and without it share one kernel. Chosen by measurement (README, "Only the effects a scene calls for").
SPECIALISED = ("textures", "soft_shadows", "dispersion")


@dataclass(frozen=True)
class Effects:
    shadows: bool
    reflection: bool
    refraction: bool
    depth: int                 # the max depth the kernel runs with (<= settings.max_depth)
    reasons: tuple = ()        # (effect, "on"/"off", why) for the command line
    forced: bool = False       # every effect on (`--effects all`), whatever the scene calls for
    fog: bool = False          # scene.atmosphere is set (tracer.fog)
    environment: bool = False  # a DomeLight: escaping rays see it, local shading adds rho * Lbar
    textures: bool = False     # image textures on meshes with texture coordinates
    depth_of_field: bool = False   # thin-lens camera (tracer.depth_of_field)
    soft_shadows: bool = False  # area lights sampled N x N (tracer.soft_shadows)
    dispersion: bool = False   # white light splits into bands at dispersive glass (tracer.dispersion)
    vertex_colours: bool = False   # displayColor per vertex or face on meshes (tracer.vertex_colours)
    specialised: tuple = SPECIALISED   # the effects passed as None when off (their own kernels)

    @property
    def active(self) -> tuple[str, ...]:
        return tuple(name for name, on, _ in self.reasons if on)

    @property
    def skipped(self) -> tuple[tuple[str, str], ...]:
        return tuple((name, why) for name, on, why in self.reasons if not on)

    @property
    def signature(self) -> tuple[str, ...]:
        """The specialised effects compiled into the kernel (one cached kernel per distinct signature);
        the run-time switches are in every kernel."""
        return tuple(name for name in KERNEL_ARGS if name in self.specialised and getattr(self, name))


def analyse(scene: Scene, force_all: bool = False) -> Effects:
    """Derive the effect set from the materials, lights and settings of `scene`.

    force_all: every effect on and the full settings.max_depth (`whitted render --effects all`), for
    comparing the specialised kernel with the general one; effects the scene does not call for then
    run with neutral data and change no pixel.
    """
    terms = material_terms(scene.materials)
    used = _used_materials(scene)
    transparent = bool(np.any(terms.transparent[used]))
    mirror = bool(np.any((terms.gloss[used] > 0.0) & ~terms.transparent[used]))
    has_geometry = len(scene.shapes) + len(scene.meshes) > 0
    shadows = len(scene.lights) > 0 and has_geometry
    depth = scene.settings.max_depth if (transparent or mirror) else 0
    from tracer.dispersion import dispersive_materials
    dispersive = bool(np.any(dispersive_materials(scene) & used))
    dispersion = dispersive and depth > 0
    soft = shadows and has_area_lights(scene)
    n = scene.settings.light_samples
    cam = scene.camera
    dof = dof_requested(cam) and cam.projection != ORTHOGRAPHIC
    dof_why = (f"thin lens f/{cam.f_stop:g} (pupil {pupil_diameter(cam):g}) focused at {cam.focus_distance:g}"
               if dof else f"orthographic camera {cam.name}" if dof_requested(cam)
               else "fStop or focusDistance is 0: pinhole camera")
    n_tex = len(used_textures(scene))
    colours = has_vertex_colours(scene)
    fog = scene.atmosphere is not None
    env = scene.environment
    environment = env is not None
    env_why = ("no DomeLight" if env is None else
               f"DomeLight {env.name}: latlong {env.texture_path}, ambient Lbar" if env.texture is not None else
               f"DomeLight {env.name}: constant colour, ambient Lbar")
    reasons = [
        ("shadows", shadows, "every light casts shadow rays" if shadows else
         ("no lights" if len(scene.lights) == 0 else "no geometry")),
        ("reflection", mirror or transparent,
         "mirror or glass materials" if (mirror or transparent) else
         "no material with roughness < 0.5 or opacity < 1"),
        ("refraction", transparent, "materials with opacity < 1" if transparent else "every material is opaque"),
        ("soft_shadows", soft, f"area lights, {n} x {n} samples each" if soft else
         ("no lights with a radius, size or angle" if shadows else "no shadows")),
        ("depth", depth > 0, f"max depth {depth}" if depth > 0 else
         "depth 0: no surface spawns secondary rays" if scene.settings.max_depth > 0 else "--max-depth 0"),
        ("fog", fog, f"constant fog, distance {scene.atmosphere.distance:g}" if fog else "no atmosphere"),
        ("environment", environment, env_why),
        ("textures", n_tex > 0, f"{n_tex} image texture(s) on meshes with texture coordinates" if n_tex else
         "no image texture on a mesh with texture coordinates"),
        ("depth_of_field", dof, dof_why),
        ("dispersion", dispersion,
         f"glass with dispersion != 1: {scene.settings.spectral_samples} spectral samples" if dispersion else
         "--max-depth 0" if dispersive else "no transparent material with dispersion != 1"),
        ("vertex_colours", colours, "meshes with displayColor per vertex or face" if colours else
         "no mesh with displayColor per vertex or face"),
    ]
    if force_all:
        reasons = [(name, True, why if on else f"forced on (--effects all); {why}")
                   for name, on, why in reasons]
        return Effects(shadows=True, reflection=True, refraction=True, fog=True, environment=True, textures=True,
                       depth_of_field=True, soft_shadows=True, dispersion=True, vertex_colours=True,
                       depth=scene.settings.max_depth, reasons=tuple(reasons), forced=True)
    return Effects(shadows=shadows, reflection=mirror or transparent, refraction=transparent, fog=fog,
                   environment=environment, textures=n_tex > 0,
                   depth_of_field=dof, soft_shadows=soft, dispersion=dispersion,
                   vertex_colours=colours, depth=depth, reasons=tuple(reasons))


def kernel_args(scene: Scene, packed, effects: Effects, sources=None, warnings: list | None = None) -> tuple:
    """The effect arguments of `tracer.kernel.render_tiles`, in KERNEL_ARGS order: an effect that is
    on (or forced) gets its data (neutral with `effects.forced` where the scene has none); one that
    is off gets None if it is specialised (`effects.specialised`), else its switched-off value.
    sources: the triangle order `tracer.pack.pack` recorded (textures need it; recomputed if None);
    warnings: a list that collects what the renderers will not agree on (light samples)."""
    force = effects.forced

    def arg(name, on, off):
        if getattr(effects, name) or force:
            return on()
        return None if name in effects.specialised else off()

    return (arg("shadows", lambda: True, lambda: False),
            arg("refraction", lambda: True, lambda: False),
            arg("fog", lambda: kernel_fog(scene, packed, force=force), lambda: FOG_OFF),
            arg("environment", lambda: kernel_environment(scene, packed, force=force), environment_off),
            arg("textures", lambda: kernel_textures(scene, packed, force=force, sources=sources),
                lambda: textures_off(len(scene.materials))),
            arg("depth_of_field", lambda: kernel_depth_of_field(scene, packed, force=force),
                lambda: kernel_depth_of_field(scene, packed, force=True)),
            arg("soft_shadows", lambda: kernel_soft_shadows(scene, packed, force=force, warnings=warnings),
                lambda: kernel_soft_shadows(scene, packed, force=True)),
            arg("dispersion", lambda: kernel_dispersion(scene, packed, force=force),
                lambda: dispersion_off(scene, packed)),
            arg("vertex_colours", lambda: kernel_vertex_colours(scene, packed, force, sources), vertex_colours_off))


def _used_materials(scene: Scene) -> np.ndarray:
    """Boolean mask of the materials some geometry actually uses."""
    used = np.zeros(len(scene.materials), dtype=bool)
    used[scene.shapes.material] = True
    drawn = set(int(p) for p in scene.meshes.prototype)
    for i, proto in enumerate(scene.meshes.prototypes):
        if i in drawn:
            used[proto.material] = True
    return used
