"""The `whitted` command line: parse arguments, call the packages, report, set the exit code.

Exit codes: 0 done, 1 the render (or export) failed, 2 usage error (bad options,
an output path that cannot be written), 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

DESCRIPTION = """\
Whitted renders USD stages (.usd, .usda, .usdc, .usdz) with a Numba-compiled
Whitted ray tracer, and writes the same scene as POV-Ray SDL so that POV-Ray
can render it too.

examples:
  whitted render scenes/whitted.usda -o out/whitted.exr
  whitted render shot.usdc -o shot.png --res 1280 720 --spp 16 --camera /World/Cam
  whitted render scenes/whitted.usda -o pov.exr --engine povray
  whitted export scenes/whitted.usda -o whitted.pov
"""

RENDER_HELP = """\
Render one frame of a USD stage to an image. The format follows the output's
extension: .exr is linear scene-referred Rec.709 (half float, with render
metadata); .png/.jpg/.tif are sRGB-encoded display images.

It prints the effects simulated and skipped, the time split (load, JIT, build,
trace, write) and rays per second. Exit code 0 done, 1 render failed, 2 usage.
"""


class UsageError(Exception):
    """A command-line problem found before any work (exit code 2)."""


def _positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}")
        if value <= 0:
            raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
        return value
    return parse


def _non_negative_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}")
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {text!r}")
    return value


def _spp(text):
    n = _positive(int)(text)
    root = int(round(n ** 0.5))
    if root * root != n:
        raise argparse.ArgumentTypeError(f"samples per pixel must be a perfect square (1, 4, 9, 16, ...), got {n}")
    return n


def _scene_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="the USD stage to read (.usd, .usda, .usdc, .usdz)")
    p.add_argument("-o", "--output", required=True, action="append",
                   help="output file; give -o more than once to write the same image in several formats")
    p.add_argument("--res", nargs=2, type=_positive(int), metavar=("W", "H"), default=(640, 480),
                   help="image resolution in pixels (default 640 480)")
    p.add_argument("--spp", type=_spp, default=1,
                   help="samples per pixel, a perfect square n*n: stratified n x n, box filter (default 1)")
    p.add_argument("--max-depth", type=_non_negative_int, default=5,
                   help="bounces after the camera hit; 0 turns reflection and refraction off. "
                        "POV-Ray gets max_trace_level = N + 1 (default 5)")
    p.add_argument("--camera", metavar="PATH", help="prim path of the camera (default: the stage's only camera, "
                                                    "else a camera framing the scene, with a warning)")
    p.add_argument("--frame", type=float, help="time code to render (default: the stage's start time code, "
                                               "or the default time if it has no time samples)")
    p.add_argument("-v", "--verbose", action="store_true", help="print every warning and more detail")
    p.add_argument("-q", "--quiet", action="store_true", help="print only errors")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="whitted", description=DESCRIPTION,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    from whitted import __version__
    parser.add_argument("--version", action="version", version=f"whitted {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    r = sub.add_parser("render", help="render a USD stage to an image", description=RENDER_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    _scene_options(r)
    r.add_argument("--threads", type=_positive(int), help="render threads (default: all cores)")
    r.add_argument("--engine", choices=("whitted", "povray"), default="whitted",
                   help="renderer: Whitted's own tracer, or POV-Ray on the exported SDL (default whitted)")
    r.add_argument("--timeout", type=_positive(float), default=3600.0,
                   help="seconds before a POV-Ray render is killed (default 3600)")

    e = sub.add_parser("export", help="write a USD stage as POV-Ray 3.7 SDL",
                       description="Write one frame of a USD stage as a self-contained POV-Ray 3.7 scene file. "
                                   "The SDL renders what `whitted render` renders, with the same numbers.")
    _scene_options(e)
    return parser


class Reporter:
    """Prints progress and warnings to stderr according to -q/-v."""

    def __init__(self, quiet: bool, verbose: bool, stream=None):
        self.quiet, self.verbose = quiet, verbose
        self.stream = stream or sys.stderr

    def info(self, text: str) -> None:
        if not self.quiet:
            print(text, file=self.stream)

    def detail(self, text: str) -> None:
        if self.verbose and not self.quiet:
            print(text, file=self.stream)

    def warn(self, text: str) -> None:
        if not self.quiet:
            print(f"warning: {text}", file=self.stream)

    def error(self, text: str) -> None:
        print(f"error: {text}", file=self.stream)


def _check_output(path: Path, allowed: set[str]) -> None:
    if path.suffix.lower() not in allowed:
        raise UsageError(f"{path}: unsupported output format {path.suffix or '(none)'!r}; "
                         f"use one of {', '.join(sorted(allowed))}")
    if not path.parent.is_dir():
        raise UsageError(f"{path}: output directory {path.parent} does not exist")
    if not os.access(path.parent, os.W_OK):
        raise UsageError(f"{path}: output directory {path.parent} is not writable")


def _load(args, report: Reporter):
    from usd_io import load_scene
    t0 = time.perf_counter()
    conv = load_scene(args.scene, frame=args.frame, camera=args.camera, width=args.res[0],
                      height=args.res[1], spp=args.spp, max_depth=args.max_depth)
    seconds = time.perf_counter() - t0
    for w in conv.warnings:
        report.warn(w)
    return conv, seconds


def _render_metadata(scene, seconds: float, engine: str) -> dict:
    import datetime

    from whitted import __version__
    cam = scene.camera
    return {
        "Software": f"whitted {__version__} ({engine})",
        "DateTime": datetime.datetime.now().strftime("%Y:%m:%d %H:%M:%S"),
        "whitted:source": scene.source,
        "whitted:frame": "default" if scene.frame is None else repr(scene.frame),
        "whitted:render_seconds": float(seconds),
        "whitted:spp": scene.settings.spp,
        "whitted:max_depth": scene.settings.max_depth,
        "whitted:camera": cam.name,
        "whitted:camera_eye": " ".join(repr(float(v)) for v in cam.eye),
        "whitted:camera_basis": " ".join(repr(float(v)) for v in (*cam.right, *cam.up, *cam.forward)),
    }


def cmd_render(args, report: Reporter) -> int:
    from tracer.image import DISPLAY_FORMATS, LINEAR_FORMATS
    outs = [Path(o) for o in args.output]
    for out in outs:
        _check_output(out, DISPLAY_FORMATS | LINEAR_FORMATS)
    if args.threads:
        import numba
        numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    conv, t_load = _load(args, report)
    scene = conv.scene
    if args.engine == "povray":
        return _render_povray(args, scene, outs, t_load, report)
    from tracer.render import render
    result = render(scene)
    fx = result.effects
    report.info(f"effects: {', '.join(fx.active) or 'none (local shading only)'}")
    for name, why in fx.skipped:
        report.info(f"  skipped {name}: {why}")
    for w in result.warnings:
        report.warn(w)
    t_write = _write_all(outs, result.image, _render_metadata(scene, result.stats.trace_seconds, "whitted"),
                         report)
    st = result.stats
    report.info(f"time: load {t_load:.2f}s, jit {st.jit_seconds:.2f}s, build {st.build_seconds:.2f}s, "
                f"trace {st.trace_seconds:.2f}s, write {t_write:.2f}s")
    report.info(f"rays: {st.rays:,} ({st.camera_rays:,} camera, {st.secondary_rays:,} secondary, "
                f"{st.shadow_rays:,} shadow), {st.rays_per_second / 1e6:.2f} M rays/s")
    return EXIT_FAILED if st.nonfinite_samples else EXIT_OK


def _write_all(outs: list[Path], image, metadata: dict, report: Reporter) -> float:
    """Write the image to every output; seconds taken."""
    from tracer.image import write_image
    t0 = time.perf_counter()
    for out in outs:
        write_image(out, image, metadata)
        report.info(f"wrote {out}")
    return time.perf_counter() - t0


def _render_povray(args, scene, outs: list[Path], t_load: float, report: Reporter) -> int:
    from pov_export.povray import render_povray
    from pov_export.sdl import export_warnings
    for w in export_warnings(scene):
        report.warn(w)
    res = render_povray(scene, threads=args.threads, timeout=args.timeout)
    t_write = _write_all(outs, res.image, _render_metadata(scene, res.wall_seconds, "povray"), report)
    trace = f"{res.trace_seconds:.2f}s" if res.trace_seconds is not None else "not reported"
    report.info(f"time: load {t_load:.2f}s, povray process {res.wall_seconds:.2f}s "
                f"(POV-Ray trace time {trace}), write {t_write:.2f}s")
    return EXIT_OK


def cmd_export(args, report: Reporter) -> int:
    from pov_export.sdl import export_warnings, write_sdl
    if len(args.output) != 1:
        raise UsageError("export writes one .pov file: give -o once")
    out = Path(args.output[0])
    _check_output(out, {".pov"})
    conv, t_load = _load(args, report)
    for w in export_warnings(conv.scene):
        report.warn(w)
    write_sdl(conv.scene, out)
    report.info(f"wrote {out}")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    report = Reporter(args.quiet, args.verbose)
    command = {"render": cmd_render, "export": cmd_export}[args.command]
    try:
        return command(args, report)
    except UsageError as exc:
        report.error(str(exc))
        return EXIT_USAGE
    except KeyboardInterrupt:
        report.error("interrupted")
        return EXIT_INTERRUPTED
    except Exception as exc:  # every failure becomes one message and exit 1
        if _is_known_failure(exc):
            report.error(str(exc))
            return EXIT_FAILED
        raise


def _is_known_failure(exc: Exception) -> bool:
    """Errors the packages raise for bad input (each carries its own clear message)."""
    names = {cls.__name__ for cls in type(exc).__mro__}
    return bool(names & {"UsdLoadError", "SceneError", "ImageError", "PovrayError", "PovrayNotFound",
                         "PovrayParseError", "PovrayTimeout", "PovrayFailed"})


if __name__ == "__main__":
    sys.exit(main())
