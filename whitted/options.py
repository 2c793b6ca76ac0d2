"""The options of `whitted render` and `whitted export`, as one frozen value built once from argparse.

Everything below the command line (the plan, the job runner, the executors,
a Dask worker) reads a `RenderOptions`, never an argparse Namespace: its
fields are typed and documented here, it cannot change under a running
batch, and it pickles to a worker as it is. `from_args` is the one place
that reads a Namespace; `export` has no batch options, so those keep their
defaults there.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

DEFAULT_RESOLUTION = (640, 480)   # without --res and without a RenderSettings resolution

# Namespace attribute -> field, where argparse's name is not the field's.
_RENAMED = {"scene": "scenes", "output": "outputs", "res": "resolution"}


@dataclass(frozen=True)
class RenderOptions:
    scenes: tuple[str, ...]
    outputs: tuple[str, ...] = ()                # -o templates; empty: the RenderSettings' products
    resolution: tuple[int, int] | None = None    # --res; None: the RenderSettings', else 640 x 480
    spp: int = 1
    max_depth: int = 5
    light_samples: int | None = None             # None: tracer.scene.Settings' default
    spectral_samples: int = 8
    aa: str = "stratified"                       # --aa stratified | adaptive (tracer.scene.Settings.aa)
    aa_threshold: float = 0.1
    aa_depth: int = 3
    light_adaptive: int | None = None            # None: the full grid
    target: float | None = None                  # --target DE: the sampling is chosen for it (whitted.targeting)
    target_frontier: str | None = None           # --target-frontier: an accuracy.json to choose from
    subdiv_level: int | None = None              # None: about a pixel per refined face (usd_io.subdiv_level)
    camera: str | None = None
    frame: float | None = None
    frames: str | None = None                    # usdrecord's --frames SPEC
    frame_count: int | None = None               # husk's -n
    frame_inc: float | None = None               # husk's -i
    settings: str | None = None                  # --settings: the RenderSettings prim path
    threads: int | None = None
    all_effects: bool = False                    # --effects all
    engine: str = "whitted"
    timeout: float = 3600.0
    skip_existing: bool = False
    stats: str | None = None
    progress: str = "auto"
    tile_count: tuple[int, int] | None = None
    tile_index: int | None = None
    tile_suffix: str = "_tile%d"
    dask: str | None = None
    kernel_cache: str | None = None
    output_root: str | None = None               # --output-root: every output must resolve inside it
    verbose: bool = False
    quiet: bool = False

    @classmethod
    def from_args(cls, args) -> "RenderOptions":
        """The options of a parsed `render` or `export` command line."""
        given = {_RENAMED.get(name, name): value for name, value in vars(args).items()}
        if "effects" in given:
            given["all_effects"] = given.pop("effects") == "all"
        if isinstance(given.get("scenes"), str):                 # export: one scene
            given["scenes"] = (given["scenes"],)
        for name in ("scenes", "outputs", "resolution", "tile_count"):
            if given.get(name) is not None:
                given[name] = tuple(given[name])
        if given.get("outputs") is None:
            given["outputs"] = ()
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in given.items() if k in names})

    def load_options(self) -> dict:
        """The keyword arguments of usd_io.load_scene these options set (the job adds frame, camera, size)."""
        extra = {} if self.light_samples is None else {"light_samples": self.light_samples}
        return dict(spp=self.spp, max_depth=self.max_depth, spectral_samples=self.spectral_samples,
                    subdiv_level=self.subdiv_level, aa=self.aa, aa_threshold=self.aa_threshold,
                    aa_depth=self.aa_depth, light_adaptive=-1 if self.light_adaptive is None else self.light_adaptive,
                    **extra)
