"""Images in and out through OpenImageIO, written atomically (temp file, then rename).

EXR holds linear scene-referred Rec.709 (`colorInteropID` lin_rec709_scene, which
OIIO reads back as `oiio:ColorSpace`), half or float, with render metadata.
PNG/JPEG/TIFF (8-bit) are display images: clipped to [0, 1] and sRGB-encoded by
OIIO's colour conversion.

No file is written from pixels that are NaN or infinite, or (linear formats) beyond
the largest 32-bit float: `ImageError` says how many and where. A half EXR whose
pixels exceed half's largest value (65504) is written as 32-bit float instead, with
an `ImageWarning` (docs/robustness.md, "Non-finite and huge pixels").
"""

from __future__ import annotations

import functools
import os
import warnings
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from tracer.atomic import atomic_path
from tracer.errors import InputError
from tracer.printable import printable

LINEAR = "lin_rec709_scene"
SRGB = "srgb_rec709_scene"
DISPLAY_FORMATS = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".tga"}
LINEAR_FORMATS = {".exr", ".hdr"}


#: Largest finite half float (IEEE binary16) and 32-bit float.
HALF_MAX = 65504.0
FLOAT_MAX = float(np.finfo(np.float32).max)


class ImageError(InputError, OSError):
    """An image that cannot be written or read (the message names the file, control characters escaped)."""

    def __init__(self, message: str):
        super().__init__(printable(message))


class ImageWarning(UserWarning):
    """An image written differently from what was asked (a half EXR written as float); names the file."""


def check_pixels(path, rgb: np.ndarray, limit: float | None = FLOAT_MAX) -> float:
    """The largest absolute pixel value of `rgb`; ImageError naming `path` if any value is NaN or
    infinite, or beyond `limit` (None: no limit) where the file format would turn it into infinity."""
    rgb = np.asarray(rgb)
    bad = ~np.isfinite(rgb)
    if bad.any():
        pixels = np.argwhere(bad.reshape(*rgb.shape[:2], -1).any(axis=2)) if rgb.ndim >= 2 else None
        where = "" if pixels is None else f" (the first at x={pixels[0][1]}, y={pixels[0][0]})"
        count = int(bad.sum()) if pixels is None else len(pixels)
        raise ImageError(f"{path}: {count} pixels are NaN or infinite{where}: not written")
    peak = float(np.max(np.abs(rgb))) if rgb.size else 0.0
    if limit is not None and peak > limit:
        raise ImageError(f"{path}: pixel values reach {peak:.3g}, beyond the largest 32-bit float "
                         f"({limit:.3g}) an image file can hold: not written (are a light's intensity "
                         "and exposure far too high?)")
    return peak


def is_supported(path: str | os.PathLike) -> bool:
    return Path(path).suffix.lower() in DISPLAY_FORMATS | LINEAR_FORMATS


def _to_buffer(rgb: np.ndarray, window: tuple[int, int, int, int] | None = None) -> oiio.ImageBuf:
    """A float buffer of `rgb`; window (x, y, full width, full height): the pixels are the data window
    of a larger image (a tile), at offset (x, y)."""
    rgb = np.ascontiguousarray(rgb, dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) image, got shape {rgb.shape}")
    h, w, _ = rgb.shape
    spec = oiio.ImageSpec(w, h, 3, oiio.FLOAT)
    x, y = 0, 0
    if window is not None:
        x, y, spec.full_width, spec.full_height = window
        spec.x, spec.y, spec.full_x, spec.full_y = x, y, 0, 0
    buf = oiio.ImageBuf(spec)
    buf.set_pixels(oiio.ROI(x, x + w, y, y + h, 0, 1, 0, 3), rgb)
    return buf


def encode_display(rgb: np.ndarray) -> np.ndarray:
    """Linear (H,W,3) -> sRGB-encoded float in [0,1], through OIIO's colour conversion."""
    clipped = np.clip(np.nan_to_num(rgb, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    out = oiio.ImageBufAlgo.colorconvert(_to_buffer(clipped), LINEAR, SRGB)
    if out.has_error:
        raise ImageError(f"colour conversion to sRGB failed: {out.geterror()}")
    return out.get_pixels(oiio.FLOAT)


def write_image(path: str | os.PathLike, rgb: np.ndarray, metadata: dict | None = None,
                half: bool = True, window: tuple[int, int, int, int] | None = None, warn=None) -> Path:
    """Write a linear image; the format follows the extension. Atomic: no partial file on failure.

    window (x, y, full width, full height): `rgb` is a tile of a larger image at (x, y); formats with
    data windows (EXR) record it.
    A half EXR whose pixels exceed HALF_MAX is written as float and says so: through `warn(text)` when
    given, else as an ImageWarning. Pixels that are not finite, or (linear formats) beyond FLOAT_MAX,
    are an ImageError (see the module docstring)."""
    path = _check_target(path)
    if path.suffix.lower() in LINEAR_FORMATS:
        peak = check_pixels(path, rgb)
        half = half and path.suffix.lower() == ".exr"
        if half and peak > HALF_MAX:
            text = (f"{path}: pixel values reach {peak:.3g}, beyond half float's largest value "
                    f"{HALF_MAX:g}: written as 32-bit float EXR instead")
            text = printable(text)
            if warn is None:
                warnings.warn(ImageWarning(text), stacklevel=2)
            else:
                warn(text)
            half = False
        buf = _to_buffer(rgb, window)
        fmt = oiio.HALF if half else oiio.FLOAT
        colourspace = LINEAR
    else:
        check_pixels(path, rgb, limit=None)
        buf = _to_buffer(encode_display(rgb), window)
        fmt = oiio.UINT8
        colourspace = SRGB
    return _write_atomic(buf, path, fmt, colourspace, metadata)


def write_display(path: str | os.PathLike, rgb8: np.ndarray) -> Path:
    """Write an already display-encoded uint8 (H,W,3) picture (a heatmap, a strip) as PNG/JPEG."""
    path = _check_target(path)
    if path.suffix.lower() not in DISPLAY_FORMATS:
        raise ImageError(f"{path}: a display picture needs a display format (.png, .jpg)")
    rgb8 = np.ascontiguousarray(rgb8, dtype=np.uint8)
    h, w, c = rgb8.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, c, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, c), rgb8)
    return _write_atomic(buf, path, oiio.UINT8, SRGB, None)


def _check_target(path) -> Path:
    path = Path(path)
    if path.suffix.lower() not in DISPLAY_FORMATS | LINEAR_FORMATS:
        raise ImageError(f"{path}: unsupported image format {path.suffix!r} (use .exr, .png, .jpg or .tif)")
    if not path.parent.is_dir():
        raise ImageError(f"{path}: output directory {path.parent} does not exist")
    return path


#: OpenImageIO from 3.2 writes an EXR's ``oiio:ColorSpace`` as OpenEXR's standard ``colorInteropID``
#: attribute, looking the name up in its colour configuration: building that configuration costs
#: about 50 ms, a twentieth of a small frame's whole render. Our names are already Color Interop
#: Forum IDs, so writing ``colorInteropID`` directly gives the same bytes without the lookup
#: (tests/tracer/test_image.py compares the two files); an older OpenImageIO gets oiio:ColorSpace.
EXR_INTEROP_ID = oiio.VERSION >= 30200


def _colour_space_attribute(path: Path) -> str:
    """The header attribute that names the colour space of the file at `path`."""
    exr = path.suffix.lower() == ".exr"
    return "colorInteropID" if exr and EXR_INTEROP_ID else "oiio:ColorSpace"


def _write_atomic(buf: oiio.ImageBuf, path: Path, fmt, colourspace: str, metadata: dict | None) -> Path:
    """Write `buf` to a temporary file beside `path`, then rename it into place."""
    buf.specmod().attribute(_colour_space_attribute(path), colourspace)
    for key, value in (metadata or {}).items():
        buf.specmod().attribute(key, value)
    with atomic_path(path) as tmp:
        buf.set_write_format(fmt)
        if not buf.write(tmp):
            raise ImageError(f"{path}: {buf.geterror() or 'write failed'}")
    return path


@functools.cache
def _color_config() -> oiio.ColorConfig:
    """OIIO's default colour configuration (built once; it parses OCIO data)."""
    return oiio.ColorConfig()


def _file_colorspace(spec: oiio.ImageSpec) -> str:
    """The colour space of the file's pixels: its ``oiio:ColorSpace`` tag when the reader set one
    (PNG/JPEG: sRGB, or linear for a PNG with gAMA 1.0); untagged float data is linear, integer sRGB."""
    tagged = spec.get_string_attribute("oiio:ColorSpace")
    if tagged:
        return tagged
    is_float = spec.format.basetype in (oiio.FLOAT, oiio.HALF, oiio.DOUBLE)
    return LINEAR if is_float else SRGB


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Read an image file as linear Rec.709 float32 (H, W, 3), decoding display encodings.

    Only the first subimage and the colour channels are used: alpha is dropped, a
    one- or two-channel (Y, YA) image is replicated to RGB. Raises ImageError naming
    the file when it is missing, cannot be decoded, or its colour space cannot be converted.
    """
    path = Path(path)
    if not path.is_file():
        raise ImageError(f"{path}: no such image file")
    buf = oiio.ImageBuf(str(path))
    # read as float so the colour conversion does not quantise to the file's 8 bits
    if not buf.read(subimage=0, miplevel=0, force=True, convert=oiio.FLOAT) or buf.has_error:
        raise ImageError(f"{path}: cannot read image: {buf.geterror() or 'unknown error'}")
    source = _file_colorspace(buf.nativespec())
    if not _color_config().equivalent(source, LINEAR):
        converted = oiio.ImageBufAlgo.colorconvert(buf, source, LINEAR)
        if converted.has_error:
            raise ImageError(f"{path}: cannot convert colour space {source!r} to {LINEAR}: "
                             f"{converted.geterror()}")
        buf = converted
    pixels = buf.get_pixels(oiio.FLOAT)
    if pixels.ndim == 2:
        pixels = pixels[:, :, np.newaxis]
    if pixels.shape[2] < 3:
        pixels = np.repeat(pixels[:, :, :1], 3, axis=2)
    return np.ascontiguousarray(pixels[:, :, :3], dtype=np.float32)


#: UsdUVTexture sourceColorSpace tokens.
TEXTURE_COLORSPACES = ("auto", "raw", "sRGB")


def read_texture(path: str | os.PathLike, colorspace: str = "auto", alpha: bool = False) -> tuple[np.ndarray, bool]:
    """A texture file as linear float64 (H, W, 3), row 0 at the top, and whether it was sRGB-decoded;
    with `alpha`, (H, W, 4): the alpha channel (as stored, never colour-converted; 1 without one) last.

    colorspace is UsdUVTexture's sourceColorSpace: ``sRGB`` decodes the stored values with the sRGB
    transfer function (through OIIO's colour conversion), ``raw`` keeps them, ``auto`` means sRGB
    for 8-bit integer files and raw for anything else (16-bit, half, float), as Hydra does.
    Integer files are normalised to [0, 1] first. Any file tag (PNG gAMA, EXR colour space) is
    ignored: the shader's sourceColorSpace decides. Alpha is dropped, 1- or 2-channel images
    (Y, YA) become grey RGB. Raises ImageError naming the file when it cannot be read.
    """
    if colorspace not in TEXTURE_COLORSPACES:
        raise ValueError(f"unknown sourceColorSpace {colorspace!r} (expected one of {TEXTURE_COLORSPACES})")
    path = Path(path)
    if not path.is_file():
        raise ImageError(f"{path}: no such image file")
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise ImageError(f"{path}: cannot read image: {oiio.geterror() or 'unknown format'}")
    try:
        spec = inp.spec()
        pixels = inp.read_image(0, 0, 0, min(spec.nchannels, 4), oiio.FLOAT)
    finally:
        inp.close()
    if pixels is None:
        raise ImageError(f"{path}: cannot read image: {oiio.geterror() or 'unknown error'}")
    pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, -1)
    n = pixels.shape[2]
    a = pixels[:, :, n - 1].copy() if n in (2, 4) else np.ones(pixels.shape[:2], dtype=np.float32)
    if pixels.shape[2] < 3:
        pixels = np.repeat(pixels[:, :, :1], 3, axis=2)
    rgb = np.ascontiguousarray(pixels[:, :, :3])
    srgb = colorspace == "sRGB" or (colorspace == "auto" and spec.format.basetype == oiio.UINT8)
    if srgb:
        converted = oiio.ImageBufAlgo.colorconvert(_to_buffer(rgb), SRGB, LINEAR)
        if converted.has_error:
            raise ImageError(f"{path}: cannot decode sRGB: {converted.geterror()}")
        rgb = converted.get_pixels(oiio.FLOAT)
    if not np.all(np.isfinite(rgb)):
        raise ImageError(f"{path}: the image contains NaN or infinite values")
    if alpha:
        if not np.all(np.isfinite(a)):
            raise ImageError(f"{path}: the alpha channel contains NaN or infinite values")
        return np.concatenate([rgb, a[:, :, None]], axis=2).astype(np.float64), srgb
    return rgb.astype(np.float64), srgb
