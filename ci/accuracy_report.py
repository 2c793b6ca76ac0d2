"""Write an accuracy sweep (`ci.accuracy.Result`): accuracy.json, accuracy.csv, accuracy.md, accuracy.png.

Every file is written atomically (`tracer.atomic`). The plot is drawn with numpy and written with
OpenImageIO (matplotlib is not a dependency): mean Delta E 2000 against trace seconds, log-log, one
line per knob, POV-Ray's points beside Whitted's, the Pareto frontier of Whitted's points in black.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from tracer.atomic import write_text_atomic

CSV_COLUMNS = ("engine", "series", "knob", "level", "spp", "max_depth", "light_samples", "spectral_samples",
               "trace_seconds", "jit_seconds", "rays", "mean_de", "p99_de", "flip_mean", "rmse", "pareto")

#: series colours (8-bit sRGB), distinct on white
COLOURS = {"spp": (31, 119, 180), "max-depth": (44, 160, 44), "light-samples": (255, 127, 14),
           "spectral-samples": (148, 103, 189), "grid spp x light-samples": (170, 170, 170),
           "povray spp": (214, 39, 40), "povray light-samples": (227, 119, 194)}
PARETO_COLOUR = (0, 0, 0)


def write_report(result, directory) -> dict[str, Path]:
    """Write the four files into `directory` (created, its parent must exist); returns their paths."""
    d = Path(directory)
    doc = result.as_dict() if hasattr(result, "as_dict") else result
    d.mkdir(exist_ok=True)
    paths = {"json": d / "accuracy.json", "csv": d / "accuracy.csv", "md": d / "accuracy.md",
             "png": d / "accuracy.png"}
    png = plot(doc)
    from tracer.image import write_display
    write_text_atomic(paths["json"], json.dumps(_finite(doc), indent=1, sort_keys=False) + "\n")
    write_text_atomic(paths["csv"], to_csv(doc))
    write_text_atomic(paths["md"], to_markdown(doc, image="accuracy.png"))
    write_display(paths["png"], png)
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
        s = p["settings"]
        w.writerow([p["engine"], p["series"], p["knob"], p["level"], s["spp"], s["max_depth"], s["light_samples"],
                    s["spectral_samples"], f"{p['trace_seconds']:.6g}",
                    "" if p["jit_seconds"] is None else f"{p['jit_seconds']:.4g}",
                    "" if p["rays"] is None else p["rays"], f"{p['mean_de']:.6g}", f"{p['p99_de']:.6g}",
                    f"{p['flip_mean']:.6g}", f"{p['rmse']:.6g}", int(bool(p["pareto"]))])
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
    t = doc.get("target")
    if t is not None:
        lines.append(target_line(t))
        lines.append("")
    for wline in doc.get("warnings", []):
        lines.append(f"> warning: {wline}")
    return "\n".join(lines).rstrip() + "\n"


def _mrays(rays) -> str:
    return "-" if rays is None else f"{rays / 1e6:.2f}"


def _settings(s: dict) -> str:
    return (f"spp {s['spp']}, depth {s['max_depth']}, light samples {s['light_samples']}, "
            f"spectral {s['spectral_samples']}")


def target_line(t: dict) -> str:
    p = t["point"]
    if p is None:
        return f"target mean Delta E <= {t['mean_de']:g}: no measured setting reaches it"
    s = p["settings"]
    return (f"target mean Delta E <= {t['mean_de']:g}: cheapest measured setting --spp {s['spp']} --max-depth "
            f"{s['max_depth']} --light-samples {s['light_samples']} --spectral-samples {s['spectral_samples']} "
            f"(trace {p['trace_seconds']:.3f}s, mean dE {p['mean_de']:.3f}, p99 {p['p99_de']:.2f})")


# --------------------------------------------------------------------------- #
# the plot, drawn with numpy
# --------------------------------------------------------------------------- #

W, H = 880, 600
LEFT, RIGHT, TOP, BOTTOM = 80, 250, 40, 60
FLOOR = 1e-4


class Canvas:
    def __init__(self, w: int, h: int):
        self.px = np.full((h, w, 3), 255, np.uint8)
        self.texts: list = []

    def line(self, x0, y0, x1, y1, colour, width=1, dash=0):
        n = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
        ts = np.linspace(0.0, 1.0, n)
        if dash:
            ts = ts[(np.arange(n) // dash) % 2 == 0]
        xs = np.rint(x0 + (x1 - x0) * ts).astype(int)
        ys = np.rint(y0 + (y1 - y0) * ts).astype(int)
        r = width // 2
        for dx in range(-r, width - r):
            for dy in range(-r, width - r):
                self._put(xs + dx, ys + dy, colour)

    def _put(self, xs, ys, colour):
        h, w, _ = self.px.shape
        ok = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
        self.px[ys[ok], xs[ok]] = colour

    def marker(self, x, y, colour, shape="circle", size=4):
        yy, xx = np.mgrid[-size:size + 1, -size:size + 1]
        if shape == "circle":
            m = xx * xx + yy * yy <= size * size
        elif shape == "square":
            m = np.ones_like(xx, bool)
        else:   # diamond
            m = np.abs(xx) + np.abs(yy) <= size
        self._put((xx[m] + int(round(x))), (yy[m] + int(round(y))), colour)

    def text(self, x, y, s, size=13, colour=(0, 0, 0)):
        self.texts.append((int(x), int(y), str(s), size, colour))

    def render(self) -> np.ndarray:
        import OpenImageIO as oiio
        h, w, _ = self.px.shape
        buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.UINT8))
        buf.set_pixels(oiio.ROI(), self.px)
        for x, y, s, size, colour in self.texts:
            if not oiio.ImageBufAlgo.render_text(buf, x, y, s, size, "", tuple(c / 255.0 for c in colour)):
                break     # no font: the plot keeps its lines and markers
        return buf.get_pixels(oiio.UINT8).astype(np.uint8)


def _decades(lo: float, hi: float) -> tuple[float, float]:
    a, b = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
    if b - a < 1:
        b = a + 1
    return float(a), float(b)


def plot(doc: dict) -> np.ndarray:
    """The error-against-time figure as uint8 (H, W, 3) sRGB."""
    pts = [p for p in doc["points"] if p["trace_seconds"] and p["trace_seconds"] > 0]
    c = Canvas(W, H)
    x0, x1, y0, y1 = LEFT, W - RIGHT, TOP, H - BOTTOM
    if not pts:
        c.text(x0, H // 2, "no points")
        return c.render()
    ts = [p["trace_seconds"] for p in pts]
    es = [max(p["mean_de"], FLOOR) for p in pts]
    lx0, lx1 = _decades(min(ts), max(ts))
    ly0, ly1 = _decades(min(es), max(es))

    def X(t):
        return x0 + (math.log10(t) - lx0) / (lx1 - lx0) * (x1 - x0)

    def Y(e):
        return y1 - (math.log10(max(e, FLOOR)) - ly0) / (ly1 - ly0) * (y1 - y0)

    grey, light = (120, 120, 120), (228, 228, 228)
    for d in range(int(lx0), int(lx1) + 1):
        for m in range(1, 10):
            v = m * 10.0 ** d
            if lx0 <= math.log10(v) <= lx1:
                x = X(v)
                c.line(x, y0, x, y1, light if m > 1 else (200, 200, 200))
                c.line(x, y1, x, y1 + (6 if m == 1 else 3), grey)
        if lx0 <= d <= lx1:
            c.text(X(10.0 ** d) - 14, y1 + 22, _tick(10.0 ** d), 13, grey)
    for d in range(int(ly0), int(ly1) + 1):
        for m in range(1, 10):
            v = m * 10.0 ** d
            if ly0 <= math.log10(v) <= ly1:
                y = Y(v)
                c.line(x0, y, x1, y, light if m > 1 else (200, 200, 200))
                c.line(x0 - (6 if m == 1 else 3), y, x0, y, grey)
        if ly0 <= d <= ly1:
            c.text(x0 - 52, Y(10.0 ** d) + 5, _tick(10.0 ** d), 13, grey)
    c.line(x0, y1, x1, y1, (0, 0, 0))
    c.line(x0, y0, x0, y1, (0, 0, 0))
    c.text(x0 + (x1 - x0) // 2 - 90, H - 12, "trace seconds (log)", 14)
    c.text(8, y0 - 14, "mean Delta E 2000 (log)", 14)
    c.text(x0 + 120, 22, f"{Path(doc['scene']).name}  {doc['resolution'][0]}x{doc['resolution'][1]}", 15)

    series = list(dict.fromkeys(p["series"] for p in pts))
    legend = []
    for sname in series:
        sp = [p for p in pts if p["series"] == sname]
        colour = COLOURS.get(sname, (90, 90, 90))
        pov = sp[0]["engine"] == "povray"
        is_grid = sname.startswith("grid")
        if not is_grid:
            sp_sorted = sp   # in level order
            for a, b in zip(sp_sorted, sp_sorted[1:]):
                c.line(X(a["trace_seconds"]), Y(a["mean_de"]), X(b["trace_seconds"]), Y(b["mean_de"]), colour,
                       width=2, dash=6 if pov else 0)
        for p in sp:
            c.marker(X(p["trace_seconds"]), Y(p["mean_de"]), colour, "square" if pov else
                     "diamond" if is_grid else "circle", 3 if is_grid else 4)
        legend.append((sname if not pov else sname.replace("povray", "POV-Ray"), colour,
                       "square" if pov else "diamond" if is_grid else "circle", pov))
    front = [next(p for p in pts if p["label"] == lbl and p["engine"] == "whitted")
             for lbl in doc["pareto"] if any(p["label"] == lbl and p["engine"] == "whitted" for p in pts)]
    for a, b in zip(front, front[1:]):   # staircase: a point holds until a cheaper-error one is reached
        c.line(X(a["trace_seconds"]), Y(a["mean_de"]), X(b["trace_seconds"]), Y(a["mean_de"]), PARETO_COLOUR, 1)
        c.line(X(b["trace_seconds"]), Y(a["mean_de"]), X(b["trace_seconds"]), Y(b["mean_de"]), PARETO_COLOUR, 1)
    for p in front:
        c.marker(X(p["trace_seconds"]), Y(p["mean_de"]), PARETO_COLOUR, "circle", 2)
    legend.append(("Pareto frontier (Whitted)", PARETO_COLOUR, "circle", False))
    ref = doc["reference"]
    if ref.get("convergence_mean_de"):
        y = Y(ref["convergence_mean_de"])
        if y0 <= y <= y1:
            c.line(x0, y, x1, y, (150, 0, 0), 1, dash=3)
            legend.append(("reference convergence", (150, 0, 0), None, True))
    lx = W - RIGHT + 20
    for i, (name, colour, shape, dashed) in enumerate(legend):
        y = TOP + 10 + 22 * i
        c.line(lx, y, lx + 28, y, colour, 2, dash=5 if dashed else 0)
        if shape:
            c.marker(lx + 14, y, colour, shape, 4)
        c.text(lx + 36, y + 5, name, 13)
    return c.render()


def _tick(v: float) -> str:
    return f"{v:g}" if 1e-3 <= v < 1e4 else f"1e{int(round(math.log10(v)))}"
