"""Write an accuracy sweep (`ci.accuracy.Result`): accuracy.json, .csv and .md, and the plot as .png and .svg.

Every file is written atomically (`tracer.atomic`). The plot is matplotlib's (the optional extra
`plots`, imported only here, when a plot is written; without it the data files are still written and
the caller is told why there is no plot): mean Delta E 2000 against trace seconds, log-log, one line
per series (each knob's uniform levels, Whitted's adaptive ladders, POV-Ray's uniform and adaptive
points), the Pareto frontier of Whitted's points in black. Documents of schema /1 (no adaptive
settings) are still read.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from tracer.atomic import write_text_atomic

CSV_COLUMNS = ("engine", "series", "knob", "level", "spp", "max_depth", "light_samples", "spectral_samples",
               "aa", "aa_threshold", "aa_depth", "light_adaptive", "antialias", "trace_seconds", "jit_seconds",
               "rays", "camera_rays", "mean_de", "p99_de", "flip_mean", "rmse", "pareto")
#: the settings of schema /1 documents, which predate adaptive sampling
UNIFORM = {"aa": "stratified", "aa_threshold": 0.1, "aa_depth": 3, "light_adaptive": -1}

#: series colours (8-bit sRGB), distinct on white
COLOURS = {"spp": (31, 119, 180), "max-depth": (44, 160, 44), "light-samples": (255, 127, 14),
           "spectral-samples": (148, 103, 189), "grid spp x light-samples": (170, 170, 170),
           "povray spp": (214, 39, 40), "povray light-samples": (227, 119, 194),
           "adaptive aa": (23, 190, 207), "light-adaptive 0": (188, 189, 34), "light-adaptive 1": (140, 86, 75),
           "povray +AM2": (140, 20, 20), "povray +AM1": (255, 152, 150),
           "povray light-adaptive 0": (199, 21, 133), "povray light-adaptive 1": (120, 60, 160)}
#: series whose points are a ladder of two knobs: drawn as a line through them in order of time
LADDERS = ("adaptive aa", "povray +AM2", "povray +AM1")
PARETO_COLOUR = (0, 0, 0)


PLOTS_MISSING = "no plot: matplotlib is not installed (pip install 'whitted[plots]')"


def write_report(result, directory) -> dict[str, Path]:
    """Write the files into `directory` (created, its parent must exist); returns their paths by kind.

    Without matplotlib there is no "png"/"svg" entry and `doc["warnings"]` says why (PLOTS_MISSING)."""
    d = Path(directory)
    doc = result.as_dict() if hasattr(result, "as_dict") else result
    d.mkdir(exist_ok=True)
    paths = {"json": d / "accuracy.json", "csv": d / "accuracy.csv", "md": d / "accuracy.md"}
    try:
        write_plots(doc, d / "accuracy.png", d / "accuracy.svg")
        paths.update(png=d / "accuracy.png", svg=d / "accuracy.svg")
    except ImportError as exc:
        if exc.name != "matplotlib":
            raise
        doc = {**doc, "warnings": [*doc.get("warnings", []), PLOTS_MISSING]}
    write_text_atomic(paths["json"], json.dumps(_finite(doc), indent=1, sort_keys=False) + "\n")
    write_text_atomic(paths["csv"], to_csv(doc))
    write_text_atomic(paths["md"], to_markdown(doc, image="accuracy.png" if "png" in paths else None))
    return paths


def _finite(x):
    """NaN/inf -> None, so the JSON is strict."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def to_csv(doc: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for p in doc["points"]:
        s = {**UNIFORM, **p["settings"]}
        w.writerow([p["engine"], p["series"], p["knob"], p["level"], s["spp"], s["max_depth"], s["light_samples"],
                    s["spectral_samples"], s["aa"], f"{s['aa_threshold']:g}", s["aa_depth"], s["light_adaptive"],
                    " ".join(p.get("antialias", [])), f"{p['trace_seconds']:.6g}",
                    "" if p["jit_seconds"] is None else f"{p['jit_seconds']:.4g}",
                    "" if p["rays"] is None else p["rays"],
                    "" if p.get("camera_rays") is None else p["camera_rays"], f"{p['mean_de']:.6g}",
                    f"{p['p99_de']:.6g}", f"{p['flip_mean']:.6g}", f"{p['rmse']:.6g}", int(bool(p["pareto"]))])
    return buf.getvalue()


def _g(v, fmt=".3g"):
    return "-" if v is None else format(v, fmt)


def to_markdown(doc: dict, image: str | None = None, heading: int = 1) -> str:
    h = "#" * heading
    w, hh = doc["resolution"]
    ref = doc["reference"]
    lines = [f"{h} Accuracy against time: `{doc['scene']}`", "",
             f"{w}x{hh}, trace time = median of {doc['repeats']} renders (JIT excluded), error against the "
             f"reference. Base: {_settings(doc['base'])}. Machine: {doc['machine']}.", ""]
    if ref["kind"] == "auto":
        verdict = "converged" if ref["converged"] else "**not converged**"
        lines.append(f"Reference: Whitted at {_settings(ref['settings'])} ({ref['trace_seconds']:.1f} s trace); "
                     f"against the level below ({_settings(ref['previous_settings'])}) mean Delta E "
                     f"{ref['convergence_mean_de']:.4f}, p99 {ref['convergence_p99_de']:.3f}: {verdict} "
                     f"(tolerance {ref['tolerance_de']:g}). Errors below the convergence figure are not resolved.")
    else:
        lines.append(f"Reference: the image `{ref['path']}` (no convergence check).")
    lines.append("")
    for k in doc["knobs"]:
        state = "swept" if k["swept"] else "not swept"
        lines.append(f"- `{k['knob']}`: {state}: {k['reason']}")
    lines.append("")
    if image:
        lines += [f"![mean Delta E against trace time]({image})", ""]
    lines += ["| engine | series | settings | trace s | JIT s | M rays | mean dE | p99 dE | FLIP | RMSE | Pareto |",
              "|---|---|---|---:|---:|---:|---:|---:|---:|---:|:-:|"]
    for p in doc["points"]:
        lines.append(f"| {p['engine']} | {p['series']} | {p['label']} | {p['trace_seconds']:.3f} | "
                     f"{_g(p['jit_seconds'], '.2f')} | {_mrays(p['rays'])} | "
                     f"{p['mean_de']:.3f} | {p['p99_de']:.2f} | {p['flip_mean']:.4f} | {p['rmse']:.4f} | "
                     f"{'*' if p['pareto'] else ''} |")
    lines.append("")
    lines += ["Trace time to reach a mean Delta E (the cheapest measured point of each kind of sampling):", "",
              reach_table(doc)]
    t = doc.get("target")
    if t is not None:
        lines.append(target_line(t))
        lines.append("")
    for wline in doc.get("warnings", []):
        lines.append(f"> warning: {wline}")
    return "\n".join(lines).rstrip() + "\n"


#: the error levels the "time to reach" table reports (mean Delta E 2000)
REACH_LEVELS = (1.0, 0.5, 0.25)
#: its families of points, in the table's order: (engine, adaptive)
FAMILIES = (("whitted", False, "Whitted uniform"), ("whitted", True, "Whitted adaptive"),
            ("povray", False, "POV-Ray uniform"), ("povray", True, "POV-Ray adaptive"))


def time_to_reach(doc: dict, levels=REACH_LEVELS) -> list[dict]:
    """For each family (uniform or adaptive sampling, each engine) and each level, the cheapest
    measured point with mean Delta E <= level: {"family", "level", "seconds", "label"} (seconds None:
    no point of the family reaches it). Measured points only, no interpolation."""
    rows = []
    for engine, adaptive, name in FAMILIES:
        pts = [p for p in doc["points"] if p["engine"] == engine and is_adaptive(p) == adaptive
               and p["trace_seconds"]]
        if not pts:
            continue
        for level in levels:
            ok = [p for p in pts if p["mean_de"] <= level]
            best = min(ok, key=lambda p: (p["trace_seconds"], p["mean_de"])) if ok else None
            rows.append({"family": name, "level": level, "seconds": None if best is None else best["trace_seconds"],
                         "label": None if best is None else best["label"]})
    return rows


def reach_table(doc: dict, levels=REACH_LEVELS) -> str:
    """Markdown: the trace seconds each family needs to reach each level (the setting that does)."""
    rows = time_to_reach(doc, levels)
    lines = ["| sampling | " + " | ".join(f"mean dE <= {lv:g}" for lv in levels) + " |",
             "|---|" + "---|" * len(levels)]
    for name in dict.fromkeys(r["family"] for r in rows):
        cells = [f"{r['seconds']:.3f} s ({r['label']})" if r["seconds"] is not None else "not reached"
                 for r in rows if r["family"] == name]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _mrays(rays) -> str:
    return "-" if rays is None else f"{rays / 1e6:.2f}"


def _settings(s: dict) -> str:
    return (f"spp {s['spp']}, depth {s['max_depth']}, light samples {s['light_samples']}, "
            f"spectral {s['spectral_samples']}")


def target_line(t: dict) -> str:
    p = t["point"]
    if p is None:
        return f"target mean Delta E <= {t['mean_de']:g}: no measured setting reaches it"
    return (f"target mean Delta E <= {t['mean_de']:g}: cheapest measured setting {render_flags(p['settings'])} "
            f"(trace {p['trace_seconds']:.3f}s, mean dE {p['mean_de']:.3f}, p99 {p['p99_de']:.2f})")


def render_flags(settings: dict) -> str:
    """The `whitted render` options of a point's settings."""
    s = {**UNIFORM, **settings}
    aa = (f"--aa adaptive --aa-threshold {s['aa_threshold']:g} --aa-depth {s['aa_depth']}" if s["aa"] == "adaptive"
          else f"--spp {s['spp']}")
    light = f" --light-adaptive {s['light_adaptive']}" if s["light_adaptive"] >= 0 else ""
    return (f"{aa} --max-depth {s['max_depth']} --light-samples {s['light_samples']}{light} "
            f"--spectral-samples {s['spectral_samples']}")


# --------------------------------------------------------------------------- #
# the plot (matplotlib, the optional extra "plots")
# --------------------------------------------------------------------------- #

FLOOR = 1e-4                    # errors are drawn at least this large (a log axis has no 0)
PLOT_SIZE = (9.0, 5.6)          # inches; 100 dpi PNG: 900 x 560 pixels


def plot_series(doc: dict) -> list[dict]:
    """What the figure draws, one entry per series in first-seen order: its name for the legend, colour,
    engine, whether it is the spp x light-samples grid (markers only), whether it samples adaptively,
    and its (seconds, mean dE) points (a ladder's in order of time)."""
    pts = [p for p in doc["points"] if p["trace_seconds"] and p["trace_seconds"] > 0]
    out = []
    for name in dict.fromkeys(p["series"] for p in pts):
        sp = [p for p in pts if p["series"] == name]
        if name in LADDERS:
            sp.sort(key=lambda p: p["trace_seconds"])
        pov = sp[0]["engine"] == "povray"
        colour = "#{:02x}{:02x}{:02x}".format(*COLOURS.get(name, (90, 90, 90)))
        out.append({"name": name.replace("povray", "POV-Ray") if pov else name, "povray": pov,
                    "grid": name.startswith("grid"), "colour": colour, "adaptive": is_adaptive(sp[0]),
                    "xy": [(p["trace_seconds"], max(p["mean_de"], FLOOR)) for p in sp]})
    return out


def is_adaptive(point: dict) -> bool:
    """Whether a point samples adaptively: adaptive AA, adaptive area lights or POV-Ray's +AM1/+AM2."""
    s = {**UNIFORM, **point["settings"]}
    return (s["aa"] == "adaptive" or s["light_adaptive"] >= 0
            or any(o.startswith("+AM") for o in point.get("antialias", [])))


def pareto_points(doc: dict) -> list[tuple[float, float]]:
    """Whitted's Pareto frontier (doc["pareto"], cheapest first) as (seconds, mean dE)."""
    whitted = {p["label"]: p for p in doc["points"] if p["engine"] == "whitted" and p["trace_seconds"]}
    return [(whitted[lbl]["trace_seconds"], max(whitted[lbl]["mean_de"], FLOOR))
            for lbl in doc["pareto"] if lbl in whitted]


def write_plots(doc: dict, png: Path, svg: Path) -> None:
    """Mean Delta E 2000 against trace seconds, log-log: a line per series, Whitted's uniform knobs solid
    with circles and its adaptive ladders solid with triangles, POV-Ray's uniform points dashed with
    squares and its adaptive ones dash-dotted with down triangles, the spp x light-samples grid as
    diamonds, Whitted's Pareto frontier as a black staircase, the reference's convergence level
    dotted. Written as PNG and SVG (atomically)."""
    import matplotlib
    matplotlib.use("Agg")   # files only, no display
    from matplotlib.figure import Figure

    from tracer.atomic import atomic_path
    fig = Figure(figsize=PLOT_SIZE, dpi=100, layout="constrained")
    ax = fig.add_subplot()
    series = plot_series(doc)
    for s in series:
        xs, ys = zip(*s["xy"])
        marker = ("v" if s["adaptive"] else "s") if s["povray"] else "D" if s["grid"] else "^" if s["adaptive"] else "o"
        line = "none" if s["grid"] else ("-." if s["adaptive"] else "--") if s["povray"] else "-"
        ax.plot(xs, ys, linestyle=line, marker=marker,
                markersize=4 if s["grid"] else 6, linewidth=2, color=s["colour"], label=s["name"])
    front = pareto_points(doc)
    if front:
        xs, ys = zip(*front)
        ax.step(xs, ys, where="post", color="black", linewidth=1.2, marker="o", markersize=3,
                label="Pareto frontier (Whitted)")
    converged = doc["reference"].get("convergence_mean_de")
    if converged:
        ax.axhline(max(converged, FLOOR), color="#960000", linestyle=":", linewidth=1.2,
                   label="reference convergence")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("trace seconds (median, JIT excluded)")
    ax.set_ylabel("mean Delta E 2000 against the reference")
    ax.set_title(f"{Path(doc['scene']).name}  {doc['resolution'][0]}x{doc['resolution'][1]}")
    ax.grid(True, which="major", color="#c8c8c8", linewidth=0.8)
    ax.grid(True, which="minor", color="#e6e6e6", linewidth=0.5)
    if series or front:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False, fontsize=9)
    else:
        ax.text(0.5, 0.5, "no points", transform=ax.transAxes, ha="center")
    with matplotlib.rc_context({"svg.fonttype": "none"}):   # SVG text stays text: selectable, searchable
        for path, fmt in ((png, "png"), (svg, "svg")):
            with atomic_path(path) as tmp:
                fig.savefig(tmp, format=fmt, metadata={"Date": None} if fmt == "svg" else None)   # reproducible
