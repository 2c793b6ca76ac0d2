"""UsdUVTexture shaders -> rows of the scene's texture table (docs/usd_mapping.md, Textures).

A UsdPreviewSurface input among `tracer.scene.MAP_INPUTS` (diffuseColor, specularColor,
emissiveColor, roughness, metallic, opacity, normal) connected (directly or through material
interface inputs) to an output of a UsdUVTexture becomes a texture row: the file, resolved
relative to the layer that authored it, is decoded once to linear RGB(A) by OpenImageIO
(`tracer.image.read_texture`: sourceColorSpace sRGB / raw / auto = sRGB for 8-bit files, alpha
never converted), with wrapS / wrapT, scale and bias. The output picks the channels: `rgb` for a
colour (or a normal), `r`, `g`, `b` or `a` replicated to grey (a scalar input, or a grey colour),
with that channel's scale and bias. A normal map's row is signed (its texels keep their sign).
Its `st` input names the mesh primvar (the `varname` of a UsdPrimvarReader_float2; `st` when
it cannot be found, with a warning), optionally through a UsdTransform2d (`uv_transform`).

The value used where the texture cannot apply (a surface without texture coordinates, a file
that cannot be read) is the texture's authored `fallback` (its channels), else the surface
input's own value, else UsdPreviewSurface's fallback. A missing or unreadable file warns once,
naming the shader prim and the path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import Usd, UsdShade

from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.image import ImageError, read_texture
from usd_io.assets import asset_file
from usd_io.report import Report, UsdLoadError
from usd_io.values import describe, same_kind

WRAPS = {"repeat": S.WRAP_REPEAT, "mirror": S.WRAP_MIRROR, "clamp": S.WRAP_CLAMP, "black": S.WRAP_BLACK}
CHANNELS = {"rgb": None, "r": 0, "g": 1, "b": 2, "a": 3}
DEFAULT_VARNAME = "st"
#: Inputs whose value is one float (the texture's channel r, g, b or a).
SCALAR_INPUTS = ("roughness", "metallic", "opacity")


@dataclass(frozen=True)
class Binding:
    """What drives one surface input: a texture row (-1: none could be read), the constant value
    (a colour tuple, or a float for a scalar input) used where it cannot apply, and the primvar
    its coordinates come from."""

    row: int
    colour: tuple | float
    varname: str


def _source(inp: UsdShade.Input | None):
    """(attribute, is_output) that produces the input's value (interface connections followed), or None."""
    sources = inp.GetValueProducingAttributes() if inp else []
    if not sources:
        return None
    return sources[0], UsdShade.Utils.GetType(sources[0].GetName()) == UsdShade.AttributeType.Output


class TextureReader:
    """Adds each UsdUVTexture to the builder once (by shader prim) and says which row drives an input."""

    def __init__(self, builder: SceneBuilder, time: Usd.TimeCode, report: Report, cache=None):
        self._builder, self._time, self._report = builder, time, report
        self._cache = cache   # a usd_io.stage_cache.StageCache: files decoded in earlier frames
        self._rows: dict = {}
        self._decoded: dict = {}

    def binding(self, shader: UsdShade.Shader, name: str, fallback) -> Binding | None:
        """The texture driving `shader`'s input `name`, or None if that input is not driven by a
        UsdUVTexture. fallback: the input's own value when it is not authored."""
        src = _source(shader.GetInput(name))
        if src is None or not src[1]:
            return None
        attr = src[0]
        tex = UsdShade.Shader(attr.GetPrim())
        if tex.GetShaderId() != "UsdUVTexture":
            return None
        output = UsdShade.Utils.GetBaseNameAndType(attr.GetName())[0]
        own = shader.GetInput(name).GetAttr().Get(self._time)
        if own is not None and not same_kind(own, fallback):   # a string where a colour belongs, say
            self._report.note(f"UsdPreviewSurface input {name} holds {describe(own)}, not a value of its type: "
                              "its fallback is used", str(shader.GetPath()), noun="shader")
            own = None
        path = str(tex.GetPath())
        scalar = name in SCALAR_INPUTS
        channel = CHANNELS.get(output)
        if output in CHANNELS and scalar and channel is None:
            self._report.note(f"UsdUVTexture output rgb drives the float input {name}: its r channel is used",
                              path, noun="shader")
            channel = 0
        value = self._fallback(tex, own if own is not None else fallback, scalar, channel)
        if output not in CHANNELS:
            self._report.note(f"UsdUVTexture output {output} is not supported (only rgb, r, g, b, a): "
                              f"the fallback {_fmt(value)} is used for {name}", path, noun="shader")
            return Binding(-1, value, DEFAULT_VARNAME)
        signed = name == "normal"
        key = (str(tex.GetPrim().GetPrimInPrototype().GetPath()) if tex.GetPrim().IsInstanceProxy() else path,
               channel, signed)
        if key not in self._rows:
            self._rows[key] = self._add(tex, path, channel, value, signed)
        return Binding(self._rows[key], value, self._varname(tex, path))

    def _fallback(self, tex: UsdShade.Shader, own, scalar: bool, channel):
        """The texture's authored fallback (the channel a scalar input reads, or rgb / the channel
        replicated), else `own` (the input's value)."""
        authored = self._vec(tex, "fallback", 4, short_ok=True)
        if authored is not None:
            c = 0 if channel is None else channel
            if scalar:
                return authored[c] if c < len(authored) else 1.0
            return tuple(authored[:3]) if channel is None else (authored[c] if c < len(authored) else 1.0,) * 3
        return float(own) if scalar else tuple(float(c) for c in own)

    # -- one texture --------------------------------------------------------
    def _add(self, tex: UsdShade.Shader, path: str, channel, value, signed: bool) -> int:
        file_path = self._file(tex)
        space = self._token(tex, "sourceColorSpace", "auto")
        if space not in ("auto", "raw", "sRGB"):
            self._report.note(f"unknown sourceColorSpace {space!r} (auto used)", path, noun="shader")
            space = "auto"
        wraps = []
        for axis in ("wrapS", "wrapT"):
            token = self._token(tex, axis, "useMetadata")
            if token == "useMetadata":
                token = "black"   # the file's own wrap metadata is not read: USD's default without it
            elif token not in WRAPS:
                self._report.note(f"unknown {axis} {token!r} (black used)", path, noun="shader")
                token = "black"
            wraps.append(token)
        scale = self._vec(tex, "scale", 4, short_ok=True) or (1.0, 1.0, 1.0, 1.0)
        bias = self._vec(tex, "bias", 4, short_ok=True) or (0.0, 0.0, 0.0, 0.0)
        scale, bias = _channel_part(scale, channel, 1.0), _channel_part(bias, channel, 0.0)
        return self.file_row(file_path, space, channel, wraps, scale, bias, path, value,
                             uv_transform=self._uv_transform(tex), signed=signed)

    def file_row(self, file_path: str, space: str, channel, wraps, scale, bias, name: str, colour,
                 uv_transform=None, signed: bool = False) -> int:
        """A texture row for an image file (decoded once per colour space; `channel` None: rgb, else that
        channel, 3 = alpha, replicated; wraps: two `WRAPS` tokens), or -1 after one warning naming `name`
        and the file. colour: the fallback used instead (for the message)."""
        if not file_path:
            self._report.warn(f"texture {name}: no file authored: the fallback {_fmt(colour)} is used")
            return -1
        try:
            pixels, srgb = self._decode(file_path, space)
        except ImageError as exc:
            why = str(exc).removeprefix(f"{file_path}: ")
            self._report.warn(f"texture {name}: cannot read {file_path} ({why}): the fallback "
                              f"{_fmt(colour)} is used")
            return -1
        if signed and srgb and channel is None:
            self._report.warn(f"texture {name}: normal map {file_path} is decoded as sRGB (sourceColorSpace "
                              f"{space}); normal maps are data: author sourceColorSpace = \"raw\"")
        pixels = pixels[:, :, :3] if channel is None else np.repeat(pixels[:, :, channel:channel + 1], 3, axis=2)
        return self._builder.texture(pixels, WRAPS[wraps[0]], WRAPS[wraps[1]], scale, bias, path=file_path,
                                     name=name, uv_transform=uv_transform, signed=signed)

    def _decode(self, file_path: str, space: str) -> tuple[np.ndarray, bool]:
        """(H, W, 4) linear RGB and alpha, and whether it was sRGB-decoded; once per (file, colour space),
        and with a stage cache once per file version for all the frames of a batch."""
        key = (file_path, space)
        if key not in self._decoded:
            def decode():
                try:
                    return read_texture(file_path, space, alpha=True)
                except ImageError as exc:
                    return exc
            self._decoded[key] = decode() if self._cache is None else \
                self._cache.from_file(("texture", space), file_path, self._report, lambda report: decode())
        value = self._decoded[key]
        if isinstance(value, ImageError):
            raise value
        return value

    def _file(self, tex: UsdShade.Shader) -> str:
        """The texture file's path (usd_io.assets: resolved, else anchored to the authoring layer)."""
        src = _source(tex.GetInput("file"))
        if src is None or src[1]:
            return ""
        return asset_file(src[0], self._time)

    def _transform2d(self, tex: UsdShade.Shader) -> UsdShade.Shader | None:
        """The UsdTransform2d between the texture's st and its primvar reader, or None."""
        src = _source(tex.GetInput("st"))
        node = UsdShade.Shader(src[0].GetPrim()) if src and src[1] else None
        return node if node is not None and node.GetShaderId() == "UsdTransform2d" else None

    def _uv_transform(self, tex: UsdShade.Shader):
        """(2, 3) affine st -> A st + t of the UsdTransform2d on the texture's st (the UsdPreviewSurface
        spec's order: in * scale, rotated by `rotation` degrees counter-clockwise, + translation), or
        None. A non-finite input or a zero scale warns once, naming the prim, and the transform is not
        applied."""
        node = self._transform2d(tex)
        if node is None:
            return None
        values = {}
        for name, default in (("scale", (1.0, 1.0)), ("rotation", 0.0), ("translation", (0.0, 0.0))):
            src = _source(node.GetInput(name))
            value = src[0].Get(self._time) if src and not src[1] else None
            value = default if value is None else value
            arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
            if not np.all(np.isfinite(arr)):
                self._report.warn(f"{node.GetPath()}: UsdTransform2d input {name} is not finite ({value}): "
                                  "the texture is looked up without the transform")
                return None
            values[name] = arr
        if np.prod(values["scale"][:2]) == 0.0:   # POV-Ray's matrix must be inverted; st collapses anyway
            self._report.warn(f"{node.GetPath()}: UsdTransform2d input scale is singular "
                              f"(({', '.join(f'{v:g}' for v in values['scale'])})): "
                              "the texture is looked up without the transform")
            return None
        return transform2d(values["scale"], float(values["rotation"][0]), values["translation"])

    def _varname(self, tex: UsdShade.Shader, path: str) -> str:
        """The primvar name of the texture's st input (a UsdPrimvarReader_float2's varname, directly or
        through a UsdTransform2d's `in`)."""
        node = self._transform2d(tex)
        src = _source((node if node is not None else tex).GetInput("in" if node is not None else "st"))
        reader = UsdShade.Shader(src[0].GetPrim()) if src and src[1] else None
        if reader is None or reader.GetShaderId() != "UsdPrimvarReader_float2":
            what = "not connected" if reader is None else f"connected to {reader.GetShaderId() or reader.GetPath()}"
            self._report.note(f"UsdUVTexture st is {what} (only UsdPrimvarReader_float2 is supported): "
                              f"primvars:{DEFAULT_VARNAME} is used", path, noun="shader")
            return DEFAULT_VARNAME
        name = self._token(reader, "varname", "")
        if not name:
            self._report.note(f"UsdPrimvarReader_float2 without varname: primvars:{DEFAULT_VARNAME} is used",
                              str(reader.GetPath()), noun="shader")
            return DEFAULT_VARNAME
        return name

    def _token(self, shader: UsdShade.Shader, name: str, default: str) -> str:
        src = _source(shader.GetInput(name))
        value = src[0].Get(self._time) if src and not src[1] else None
        return default if value is None else str(value)

    def _vec(self, shader: UsdShade.Shader, name: str, n: int, short_ok: bool = False):
        """The first n components of an authored vector input, or None when unauthored (short_ok: at
        least 3 components are enough: a float3 where USD declares float4)."""
        src = _source(shader.GetInput(name))
        value = src[0].Get(self._time) if src and not src[1] else None
        if value is None:
            return None
        out = tuple(float(c) for c in tuple(value)[:n])
        if len(out) < (3 if short_ok else n) or not np.all(np.isfinite(out)):
            raise UsdLoadError.at(shader.GetPrim(), f"input {name} is not a finite float{n}+ ({value})")
        return out


def transform2d(scale, rotation_degrees: float, translation) -> np.ndarray:
    """(2, 3) [A | t] of UsdTransform2d: st' = R(rotation) diag(scale) st + translation."""
    th = np.radians(rotation_degrees)
    c, s = np.cos(th), np.sin(th)
    a = np.array([[c, -s], [s, c]]) @ np.diag([float(scale[0]), float(scale[-1])])
    return np.column_stack([a, [float(translation[0]), float(translation[-1])]])


def _channel_part(vec4, channel, missing: float) -> tuple:
    """The rgb part of a float4 scale/bias, or its component `channel` (3 = alpha) replicated."""
    if channel is None:
        return tuple(vec4[:3])
    return (vec4[channel] if channel < len(vec4) else missing,) * 3


def _fmt(value) -> str:
    """A fallback for a message: a colour '(r, g, b)' or a float."""
    if isinstance(value, (int, float)):
        return f"{value:.4g}"
    return "colour ({:.4g}, {:.4g}, {:.4g})".format(*value)
