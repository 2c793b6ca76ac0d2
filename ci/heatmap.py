"""Display images for the report: sRGB previews, fixed-scale heatmaps, strips.

The heatmap scale is fixed (0..vmax, e.g. Delta E 0..10, FLIP 0..1), never
auto-ranged per image, so two reports' heatmaps mean the same thing at the
same colour. The colormaps are OpenImageIO's built-in ``inferno`` and
``magma`` (``ImageBufAlgo.color_map``): matplotlib's perceptually uniform maps
(van der Walt and Smith, 2015), which OIIO stores as linear-light knots and
interpolates linearly; :func:`encode_srgb` turns them back into the familiar
8-bit colours (e.g. inferno's top knot, linear 0.9737, gives matplotlib's
0.9884). No matplotlib needed, and no colour table copied here.
"""

from __future__ import annotations

import warnings

import numpy as np
import OpenImageIO as oiio

__all__ = ["NAN_COLOUR", "encode_srgb", "heatmap", "strip"]

COLORMAPS = ("inferno", "magma")
#: The report's fixed scales: Delta E 2000 heatmaps 0..10, HDR-FLIP maps 0..1.
DE_SCALE = 10.0
FLIP_SCALE = 1.0
#: Colour of non-finite map values (pixels excluded from the comparison):
#: cyan appears in neither colormap, so it cannot be mistaken for an error level.
NAN_COLOUR = (0, 255, 255)
#: Strip layout: gap between panels, label band height and font size, in pixels.
GAP = 4
LABEL_BAND = 20
LABEL_SIZE = 14
BACKGROUND = 24


def encode_srgb(linear) -> np.ndarray:
    """Linear values -> 8-bit sRGB for display: clip to [0, 1], sRGB OETF, round.

    NaN becomes 0 (black). The OETF is the IEC 61966-2-1 piecewise curve, the
    same one OIIO's ``srgb_rec709_scene`` uses, so an encoded image reads
    back through :func:`ci.images.read_linear` to within 8-bit quantisation.
    """
    x = np.clip(np.nan_to_num(np.asarray(linear, dtype=np.float64), nan=0.0), 0.0, 1.0)
    encoded = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)
    return np.rint(encoded * 255.0).astype(np.uint8)


def heatmap(values, vmax: float, cmap: str = "inferno") -> np.ndarray:
    """Colour a per-pixel map on the fixed scale 0..``vmax``: uint8 (H, W, 3).

    0 (and below) gets the colormap's first colour, ``vmax`` and above its
    last; non-finite values get :data:`NAN_COLOUR`.
    """
    if cmap not in COLORMAPS:
        raise ValueError(f"unknown colormap {cmap!r}; choose one of {COLORMAPS}")
    if not (np.isfinite(vmax) and vmax > 0):
        raise ValueError(f"vmax must be a positive finite number, got {vmax!r}")
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"heatmap values must be 2-D (H, W), got shape {v.shape}")
    finite = np.isfinite(v)
    t = np.clip(np.where(finite, v, 0.0) / vmax, 0.0, 1.0).astype(np.float32)

    h, w = t.shape
    src = oiio.ImageBuf(oiio.ImageSpec(w, h, 1, oiio.FLOAT))
    src.set_pixels(oiio.ROI(), t[:, :, np.newaxis])  # 3-D: a 2-D array fills garbage
    coloured = oiio.ImageBufAlgo.color_map(src, 0, cmap)
    if coloured.has_error:
        raise RuntimeError(f"OpenImageIO color_map failed: {coloured.geterror()}")
    rgb = encode_srgb(coloured.get_pixels(oiio.FLOAT))
    rgb[~finite] = NAN_COLOUR
    return rgb


def strip(images, labels=None, gap: int = GAP) -> np.ndarray:
    """Put uint8 (H, W, 3) panels side by side with a ``gap`` between them.

    Panels of different heights are top-aligned on a dark background. With
    ``labels`` (one string per panel, None or "" for none) a band above the
    panels carries each label, drawn by OIIO's ``render_text`` with its
    bundled default font and clipped to the panel's width. If no font can be
    found the band stays empty and a warning says so.
    """
    images = [np.asarray(im) for im in images]
    if not images:
        raise ValueError("strip needs at least one image")
    for i, im in enumerate(images):
        if im.dtype != np.uint8 or im.ndim != 3 or im.shape[2] != 3:
            raise ValueError(f"strip panel {i} must be uint8 (H, W, 3), got {im.dtype} {im.shape}")
    if labels is not None and len(labels) != len(images):
        raise ValueError(f"{len(labels)} labels for {len(images)} images")

    band = LABEL_BAND if labels is not None and any(labels) else 0
    height = band + max(im.shape[0] for im in images)
    width = sum(im.shape[1] for im in images) + gap * (len(images) - 1)
    out = np.full((height, width, 3), BACKGROUND, dtype=np.uint8)
    x = 0
    lefts = []
    for im in images:
        out[band : band + im.shape[0], x : x + im.shape[1]] = im
        lefts.append(x)
        x += im.shape[1] + gap
    if band:
        _draw_labels(out, labels, lefts, [im.shape[1] for im in images], band)
    return out


def _draw_labels(out: np.ndarray, labels, lefts, widths, band: int) -> None:
    """Draw each label into the band above its panel, in place."""
    h, w, _ = out.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 3, oiio.UINT8))
    buf.set_pixels(oiio.ROI(), out)
    for label, left, width in zip(labels, lefts, widths):
        if not label:
            continue
        clip = oiio.ROI(left, left + width, 0, band, 0, 1, 0, 3)
        ok = oiio.ImageBufAlgo.render_text(
            buf, left + 3, band - 5, str(label), LABEL_SIZE, "", (1.0, 1.0, 1.0), roi=clip
        )
        if not ok:
            warnings.warn(f"strip labels not drawn: {buf.geterror()}", RuntimeWarning, stacklevel=3)
            return
    out[...] = buf.get_pixels(oiio.UINT8)
