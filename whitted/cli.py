"""The `whitted` command line: parse arguments, call the packages, report, set the exit code.

The top of the command line's layers (docs/architecture.md): it builds the
parser, turns a `render` or `export` command line into `RenderOptions` once,
and hands them down; nothing imports it. Exit codes (whitted.errors): 0 done,
1 the render (or export) failed, 2 usage error (bad options, an output path
that cannot be written), 130 interrupted.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from whitted.argtypes import (aa_depth, aa_threshold, non_negative_int, perfect_square, positive, prim_path,
                              spectral_samples, subdiv_level)
from whitted.batch_args import (BATCH_EPILOG, add_batch_options, add_stitch_parser, check_batch_options,
                                cmd_stitch)
from whitted.ending import run_then_end
from whitted.errors import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, UsageError, input_errors
from whitted.options import DEFAULT_RESOLUTION, RenderOptions
from whitted.outputs import check_output
from whitted.reporter import Reporter, one_line
from whitted.start_up import import_render_path

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_USAGE", "UsageError", "build_parser", "main", "run"]

DESCRIPTION = """\
Whitted renders USD stages (.usd, .usda, .usdc, .usdz) with a Numba-compiled
Whitted ray tracer, and writes the same scene as POV-Ray SDL so that POV-Ray
can render it too.

examples:
  whitted render scenes/whitted.usda -o out/whitted.exr
  whitted render shot.usdc -o shot.png --res 1280 720 --spp 16 --camera /World/Cam
  whitted render scenes/whitted.usda -o pov.exr --engine povray
  whitted export scenes/whitted.usda -o whitted.pov
  whitted render shot.usda -o 'out/shot.####.exr' --frames 1:24 --skip-existing
"""

RENDER_HELP = """\
Render a USD stage to an image, or many frames of many stages (see batch rendering below). The format follows the output's
extension: .exr is linear scene-referred Rec.709 (half float, with render
metadata); .png/.jpg/.tif are sRGB-encoded display images.

It prints the effects simulated and skipped, the time split (load, JIT, build,
trace, write) and rays per second. Exit code 0 done, 1 render failed, 2 usage.
"""


def _scene_options(p: argparse.ArgumentParser, many: bool = False) -> None:
    if many:
        p.add_argument("scene", nargs="+", help="the USD stages to read (.usd, .usda, .usdc, .usdz), or "
                                                "directories of them")
    else:
        p.add_argument("scene", help="the USD stage to read (.usd, .usda, .usdc, .usdz)")
    p.add_argument("-o", "--output", required=not many, action="append",
                   help="output file; give -o more than once to write the same image in several formats"
                        + ("; a template (out/shot.####.exr, $F4, {stem}) for several frames or scenes; "
                           "default: the RenderSettings' products" if many else ""))
    p.add_argument("--res", nargs=2, type=positive(int), metavar=("W", "H"), default=None,
                   help="image resolution in pixels (default: the RenderSettings' resolution, else 640 480)")
    p.add_argument("--spp", type=perfect_square, default=1,
                   help="samples per pixel, a perfect square n*n: stratified n x n, box filter (default 1)")
    p.add_argument("--max-depth", type=non_negative_int, default=5,
                   help="bounces after the camera hit; 0 turns reflection and refraction off. "
                        "POV-Ray gets max_trace_level = N + 1 (default 5)")
    p.add_argument("--light-samples", type=positive(int), default=None, metavar="N",
                   help="area lights (SphereLight radius, RectLight, DiskLight, DistantLight angle) are sampled "
                        "on an N x N grid per shading point, N per axis; a power of two (1, 2, 4, 8, 16) keeps "
                        "POV-Ray's grid average uniform; 1 lights from the centre (default 4)")
    p.add_argument("--spectral-samples", type=spectral_samples, default=8, metavar="N",
                   help="wavelengths white light splits into at glass with whitted:dispersion != 1 "
                        "(2 to 64); POV-Ray gets dispersion_samples N (default 8)")
    p.add_argument("--aa", choices=("stratified", "adaptive"), default="stratified",
                   help="anti-aliasing: 'stratified' takes --spp samples in every pixel (the reference); "
                        "'adaptive' samples pixel corners and splits a pixel in four, up to --aa-depth times, "
                        "where its corners differ by --aa-threshold or more (POV-Ray's +AM2; --spp is unused). "
                        "POV-Ray gets +AM2 +A T +R D+1 (default stratified)")
    p.add_argument("--aa-threshold", type=aa_threshold, default=0.1, metavar="T",
                   help="adaptive: the contrast that splits, the sum over r, g, b of the difference of "
                        "colours encoded with gamma 2.5, as POV-Ray's +A (default 0.1)")
    p.add_argument("--aa-depth", type=aa_depth, default=3, metavar="D",
                   help="adaptive: at most D splits, 2^D + 1 samples per pixel edge (default 3)")
    p.add_argument("--light-adaptive", type=non_negative_int, default=None, metavar="L",
                   help="area lights: POV-Ray's 'adaptive L': the grid's corners first, a region split in four "
                        "where it is shallower than L levels or its corners' light differs (default: the full "
                        "N x N grid)")
    if many:
        p.add_argument("--target", type=positive(float), default=None, metavar="DE",
                       help="choose the sampling (stratified --spp or adaptive --aa, light samples) as the cheapest "
                            "setting whose mean Delta E 2000 against a converged image is at most DE: from a pilot "
                            "of the first frame at low resolution, or from --target-frontier; the last frame is "
                            "held back and checked. Overrides --spp, --aa*, --light-samples")
        p.add_argument("--target-frontier", default=None, metavar="JSON",
                       help="with --target: choose from this accuracy.json (`whitted accuracy --report`) "
                            "instead of a pilot")
    p.add_argument("--subdiv-level", type=subdiv_level, default=None, metavar="N",
                   help="refine subdivision surfaces N times, 0 (the cage) to 8 (default: so that a refined face "
                        "covers about a pixel, at most 4, with a warning when capped)")
    p.add_argument("--camera", metavar="PATH", type=prim_path,
                   help="prim path of the camera (default: the stage's only camera, "
                        "else a camera framing the scene, with a warning)")
    p.add_argument("-f", "--frame", type=float, help="time code to render (default: the stage's start time "
                                                     "code, or the default time if it has no time samples)")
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
                       formatter_class=argparse.RawDescriptionHelpFormatter, epilog=BATCH_EPILOG)
    _scene_options(r, many=True)
    r.add_argument("--threads", type=positive(int), help="render threads (default: all cores)")
    r.add_argument("--effects", choices=("auto", "all"), default="auto",
                   help="auto: compile in only the effects the scene calls for (default); all: every effect "
                        "on, for comparison (same image, slower)")
    r.add_argument("--engine", choices=("whitted", "povray"), default="whitted",
                   help="renderer: Whitted's own tracer, or POV-Ray on the exported SDL (default whitted)")
    r.add_argument("--timeout", type=positive(float), default=3600.0,
                   help="seconds before a POV-Ray render is killed (default 3600)")

    c = sub.add_parser("compare", help="render a scene with Whitted and POV-Ray and compare them",
                       description="Render one scene with both engines, print the comparison statistics and "
                                   "PASS/WARN/FAIL against the cross-renderer gates (the scene's entry in the "
                                   "manifest beside it, else the defaults), and write a strip picture: "
                                   "Whitted | POV-Ray | Delta E 2000 heatmap (0-10) | HDR-FLIP map (0-1). "
                                   "Exit 0 PASS or WARN, 1 FAIL.")
    c.add_argument("scene", help="the USD stage")
    c.add_argument("-o", "--output", help="strip picture (default: STEM.compare.png in the current directory)")
    c.add_argument("--res", nargs=2, type=positive(int), metavar=("W", "H"), help="resolution (default 320 240)")
    c.add_argument("--spp", type=perfect_square, help="samples per pixel (default 16)")
    c.add_argument("--max-depth", type=non_negative_int, help="bounces after the camera hit (default 5)")
    c.add_argument("--spectral-samples", type=spectral_samples, metavar="N",
                   help="wavelengths at dispersive glass (default 8)")
    c.add_argument("--camera", metavar="PATH", type=prim_path, help="camera prim path")
    c.add_argument("--frame", type=float, help="time code")
    c.add_argument("--manifest", help="manifest to take the scene's gates from (default: the one beside it)")
    c.add_argument("-v", "--verbose", action="store_true", help="print every statistic")
    c.add_argument("-q", "--quiet", action="store_true", help="print only the verdict")

    g = sub.add_parser("regress", help="run the cross-renderer regression suite and write a report",
                       description="Render every scene of a manifest with Whitted and POV-Ray, gate each "
                                   "against POV-Ray (cross tier) and against its stored baseline (self tier), "
                                   "and write summary.json, junit.xml and index.html into --report. "
                                   "Exit 0 when nothing fails, 1 when any scene fails.")
    g.add_argument("scenes", nargs="?", default="scenes", help="scenes directory or manifest (default scenes)")
    g.add_argument("--report", required=True, metavar="DIR", help="report directory (created)")
    g.add_argument("-j", "--jobs", type=positive(int), default=1, help="scenes rendered at once (default 1)")
    g.add_argument("--only", action="append", metavar="NAME", help="run only this scene (repeatable)")
    g.add_argument("--update-baselines", action="store_true",
                   help="rewrite the self-regression baselines with this run's Whitted renders and say which changed")
    g.add_argument("-q", "--quiet", action="store_true", help="print only the totals")
    g.set_defaults(verbose=False)

    add_batch_options(r)
    add_stitch_parser(sub)

    a = sub.add_parser("accuracy", help="show what accuracy costs in time: sweep the quality knobs of a scene",
                       description="Sweep each quality knob the scene uses (one at a time around spp 16, depth 5, "
                                   "light samples 4, spectral samples 8; plus an spp x light-samples grid), time "
                                   "every point (median trace seconds, JIT apart) and score it against a "
                                   "reference (mean and p99 Delta E 2000, HDR-FLIP, linear RMSE). Writes "
                                   "accuracy.json, accuracy.csv, accuracy.md, accuracy.png and accuracy.svg "
                                   "(the plots need the extra whitted[plots]: matplotlib) into --report. "
                                   "Exit 0 done, 1 a render failed, 2 usage error.")
    a.add_argument("scene", help="the USD stage")
    a.add_argument("--knobs", metavar="LIST", default=None,
                   help="comma-separated knobs to sweep: spp, max-depth, light-samples, spectral-samples "
                        "(default: all; a knob the scene does not use is skipped with the reason)")
    a.add_argument("--reference", default="auto", metavar="auto|PATH",
                   help="auto: a Whitted render past the sweep's top, checked for convergence (default); "
                        "or an EXR of the sweep's resolution")
    a.add_argument("--reference-scale", type=positive(int), default=2, metavar="N",
                   help="how far past the sweep's top the auto reference goes: spp N*N times the "
                        "top, light and spectral samples N x, depth + N + 1; its convergence check renders "
                        "the level at N/2 (default 2)")
    a.add_argument("--pov", action="store_true",
                   help="also render POV-Ray at 1/4/9/16 spp (and its area-light grids on soft-shadow scenes)")
    a.add_argument("--res", nargs=2, type=positive(int), metavar=("W", "H"), default=(160, 120),
                   help="resolution (default 160 120)")
    a.add_argument("--repeats", type=positive(int), default=3, help="timed renders per point (default 3)")
    a.add_argument("--target", type=positive(float), metavar="DE",
                   help="print the cheapest measured settings with mean Delta E <= DE")
    a.add_argument("--report", required=True, metavar="DIR", help="report directory (created)")
    a.add_argument("--camera", metavar="PATH", type=prim_path, help="camera prim path")
    a.add_argument("--frame", type=float, help="time code")
    a.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    a.set_defaults(verbose=False)

    e = sub.add_parser("export", help="write a USD stage as POV-Ray 3.7 SDL",
                       description="Write one frame of a USD stage as a self-contained POV-Ray 3.7 scene file. "
                                   "The SDL renders what `whitted render` renders, with the same numbers.")
    _scene_options(e)
    return parser


def cmd_render(args, report: Reporter) -> int:
    """One frame or a batch: whitted.plan finds every usage error first, whitted.batch renders."""
    options = RenderOptions.from_args(args)
    check_batch_options(options)              # before the tracer's import: --kernel-cache
    import_render_path(renders_here=options.engine == "whitted" and not options.dask)
    from whitted import batch
    return batch.run(options, report)


def cmd_export(args, report: Reporter) -> int:
    from pov_export.sdl import export_warnings, write_sdl
    from usd_io import load_scene
    options = RenderOptions.from_args(args)
    if len(options.outputs) != 1:
        raise UsageError("export writes one .pov file: give -o once")
    out = Path(options.outputs[0])
    check_output(out, {".pov"})
    width, height = options.resolution or DEFAULT_RESOLUTION
    conv = load_scene(options.scenes[0], frame=options.frame, camera=options.camera, width=width, height=height,
                      **options.load_options())
    for w in conv.warnings:
        report.warn(w)
    for w in export_warnings(conv.scene):
        report.warn(w)
    write_sdl(conv.scene, out)
    report.info(f"wrote {out}")
    return EXIT_OK


def cmd_compare(args, report: Reporter) -> int:
    from ci import heatmap
    from ci.gates import FAIL
    from ci.manifest import DEFAULT_GATES, DEFAULT_SETTINGS, SceneCase, load_manifest
    from ci.heatmap import DE_SCALE, FLIP_SCALE
    from ci.suite import render_both, tier_result
    from tracer.image import write_display
    scene = Path(args.scene)
    out = Path(args.output) if args.output else Path(f"{scene.stem}.compare.png")
    check_output(out, {".png", ".jpg", ".jpeg"})
    case = None
    manifest = Path(args.manifest) if args.manifest else scene.parent / "manifest.toml"
    if manifest.is_file():
        case = next((c for c in load_manifest(manifest) if c.path == scene.resolve()), None)
    if case is None:
        if args.manifest:
            raise UsageError(f"{scene} is not in {manifest}")
        case = SceneCase(name=scene.stem, path=scene, description="", effects=(),
                         settings=dict(DEFAULT_SETTINGS), gates={t: dict(g) for t, g in DEFAULT_GATES.items()})
    overrides = {k: v for k, v in (("spp", args.spp), ("max_depth", args.max_depth),
                                   ("spectral_samples", args.spectral_samples),
                                   ("camera", args.camera), ("frame", args.frame)) if v is not None}
    if args.res:
        overrides.update(width=args.res[0], height=args.res[1])
    r = render_both(case, **overrides)
    for w in r.warnings:
        report.warn(w)
    if r.povray is None:
        for p in r.problems:
            report.error(p)
        return EXIT_FAILED
    entry, cmp = tier_result(r.povray, r.whitted, case.gates["cross"], r.problems)
    st = entry["stats"]
    keys = list(st) if args.verbose else ["mean", "median", "p95", "p99", "max", "over_1", "over_2_3", "over_5",
                                          "over_10", "solid_5", "solid_10", "flip_mean"]
    for k in keys:
        v = st.get(k)
        report.info(f"  {k:>12}: {'-' if v is None else f'{v:.5g}'}")
    t = r.times
    pov_t = t.get("povray_trace")
    report.info(f"  Whitted trace {t['whitted_trace']:.2f}s, POV-Ray trace "
                f"{'-' if pov_t is None else f'{pov_t:.2f}s'}{' (cached)' if t.get('povray_cached') else ''}")
    for line in entry["broken"] + entry["warned"]:
        report.info(f"  {line}")
    panels = [heatmap.encode_srgb(r.whitted), heatmap.encode_srgb(r.povray),
              heatmap.heatmap(cmp.de2000, DE_SCALE, "inferno"), heatmap.heatmap(cmp.flip, FLIP_SCALE, "magma")]
    write_display(out, heatmap.strip(panels, ["Whitted", "POV-Ray", "Delta E 0-10", "FLIP 0-1"]))
    print(one_line(f"{entry['status']} {scene}  (strip: {out})"))
    return EXIT_FAILED if entry["status"] == FAIL else EXIT_OK


def cmd_regress(args, report: Reporter) -> int:
    from ci.regress import exit_status, run_suite
    from ci.report import write_report
    report_dir = Path(args.report)
    if not report_dir.parent.is_dir():
        raise UsageError(f"{report_dir}: parent directory {report_dir.parent} does not exist")
    command = "whitted " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "whitted regress"
    try:
        summary = run_suite(args.scenes, report_dir, jobs=args.jobs, only=args.only,
                            update_baselines=args.update_baselines, command=command,
                            progress=(lambda s: None) if args.quiet else report.info)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    paths = write_report(summary, report_dir)
    t = summary["totals"]
    print(one_line(f"{t['PASS']} passed, {t['FAIL']} failed, {t['WARN']} warned in {t['seconds']:.0f}s; "
                   f"report: {paths['html']}"))
    return exit_status(summary)


def cmd_accuracy(args, report: Reporter) -> int:
    from ci.accuracy import AccuracyError, check_reference_file, parse_knobs, run
    from ci.accuracy_report import PLOTS_MISSING, target_line, write_report
    report_dir = Path(args.report)
    if not report_dir.parent.is_dir():
        raise UsageError(f"{report_dir}: parent directory {report_dir.parent} does not exist")
    if report_dir.exists() and not report_dir.is_dir():
        raise UsageError(f"{report_dir}: exists and is not a directory")
    if not Path(args.scene).is_file():
        raise UsageError(f"{args.scene}: no such scene file")
    width, height = args.res
    try:
        knobs = parse_knobs(args.knobs)
        ref_image = None if args.reference == "auto" else check_reference_file(args.reference, width, height)
        result = run(args.scene, knobs=knobs, reference=args.reference, reference_image=ref_image, pov=args.pov,
                     width=width, height=height, repeats=args.repeats, target=args.target, camera=args.camera,
                     reference_scale=args.reference_scale,
                     frame=args.frame, progress=report.info)
    except AccuracyError as exc:
        raise UsageError(str(exc)) from None
    for w in result.warnings:
        report.warn(w)
    paths = write_report(result, report_dir)
    if "png" not in paths:
        report.warn(PLOTS_MISSING)
    if result.target is not None:
        print(target_line(result.target))
    print(one_line(f"{len(result.points)} points in {result.seconds:.0f}s; report: {paths['md']}"))
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    report = Reporter(args.quiet, args.verbose)
    command = {"render": cmd_render, "export": cmd_export, "compare": cmd_compare,
               "regress": cmd_regress, "stitch": cmd_stitch,
               "accuracy": cmd_accuracy}[args.command]
    try:
        return command(args, report)
    except UsageError as exc:
        report.error(str(exc))
        return EXIT_USAGE
    except KeyboardInterrupt:
        report.error("interrupted")
        return EXIT_INTERRUPTED
    except Exception as exc:
        from ci.manifest import ManifestError
        if isinstance(exc, ManifestError):
            report.error(str(exc))
            return EXIT_USAGE
        if isinstance(exc, input_errors()):
            report.error(str(exc))
            return EXIT_FAILED
        raise


def run() -> None:
    """The `whitted` console script: main(), then the process ends without the interpreter's teardown
    (whitted.ending); in-process callers use main()."""
    run_then_end(main)


if __name__ == "__main__":
    run()
