"""A `tracer.scene.Scene` as one POV-Ray 3.7 SDL file (docs/pov_mapping.md has the field-by-field table).

`scene_to_sdl` is deterministic (same scene, same bytes) and writes only the
directives in `OWN_DIRECTIVES`; every outside name reaches the file through
`pov_export.names`. `export_warnings` lists what the SDL cannot carry.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

from pov_export.atmosphere import fog_sdl
from pov_export.bounds import scene_bounds
from pov_export.camera import camera_sdl
from pov_export.checks import scene_warnings
from pov_export.environment import (ENV_FILE, ambient_light, env_file_for, environment_files, environment_sdl,
                                    write_files)
from pov_export.literals import rgb
from pov_export.lights import lights_sdl
from pov_export.materials import declare_materials
from pov_export.meshes import meshes_sdl
from pov_export.names import NameTable, comment
from pov_export.shapes import shapes_sdl
from pov_export.stream import write_pieces
from tracer import atomic
from tracer.printable import printable
from tracer.scene import Scene

#: The only directives the writer emits; anything else in an SDL file did not come from us.
OWN_DIRECTIVES = ("version", "declare", "default")

PREAMBLE = """#version 3.7;
global_settings {{ assumed_gamma 1.0 max_trace_level {trace_level} adc_bailout 0 ambient_light {ambient} }}
#default {{ finish {{ ambient 0 emission 0 diffuse 1 specular 0 phong 0 reflection 0 }} }}
{environment}"""


def _generator() -> str:
    try:
        from importlib.metadata import version
        return f"whitted {version('whitted')} pov_export"
    except Exception:  # not installed as a distribution
        return "whitted pov_export"


def _header(scene: Scene, source_note: str) -> str:
    s = scene.settings
    frame = "Default" if scene.frame is None else repr(float(scene.frame))
    lines = [
        f"generator: {_generator()}",
        f"source: {scene.source or '(built in Python)'}",
        f"frame: {frame}",
        f"resolution: {s.width}x{s.height}, spp {s.spp} ({s.samples_per_axis}x{s.samples_per_axis}), "
        f"max depth {s.max_depth} (max_trace_level {s.max_depth + 1})",
    ]
    lines += [f"note: {line}" for line in source_note.splitlines() if line.strip()]
    return "\n".join(f"// {comment(line)}" for line in lines)


def sdl_chunks(scene: Scene, *, source_note: str = "", env_file: str = ENV_FILE) -> Iterator[str | bytes]:
    """The whole scene as SDL in pieces (see the module docstring): text, and the mesh data as ASCII
    bytes CHUNK rows at a time, so a large scene is written without being held in memory whole.
    env_file: the name the SDL reads a latlong dome's texels from (`pov_export.environment.environment_files`
    gives the pixels)."""
    names = NameTable()
    materials_text, materials = declare_materials(scene, names)
    prototypes, instances = meshes_sdl(scene, names, materials)
    sections = [
        _header(scene, source_note),
        PREAMBLE.format(trace_level=scene.settings.max_depth + 1,
                        ambient="rgb 0" if scene.environment is None else rgb(ambient_light(scene)),
                        environment=environment_sdl(scene, env_file)),
        fog_sdl(scene),
        camera_sdl(scene.camera, scene.settings.spp),
        lights_sdl(scene, scene_bounds(scene)),
        materials_text,
        prototypes,
        shapes_sdl(scene, materials),
        instances,
    ]
    first = True
    for section in sections:
        if not section:
            continue
        if not first:
            yield "\n\n"
        first = False
        if isinstance(section, str):
            yield section
        else:
            yield from section
    yield "\n"


def scene_to_sdl(scene: Scene, *, source_note: str = "", env_file: str = ENV_FILE) -> str:
    """The whole scene as one SDL text (`sdl_chunks` joined)."""
    return "".join(p if isinstance(p, str) else p.decode("ascii")
                   for p in sdl_chunks(scene, source_note=source_note, env_file=env_file))


def export_warnings(scene: Scene) -> list[str]:
    """Everything of `scene` the POV-Ray SDL cannot express, each naming its source path (one line each:
    control characters in names escaped, `tracer.printable`)."""
    _, materials = declare_materials(scene, NameTable())
    return [printable(w) for w in scene_warnings(scene, materials)]


def write_sdl(scene: Scene, path, *, source_note: str = "") -> Path:
    """Stream the SDL to `path` atomically (temporary file in the same directory, then rename; written
    from a second thread while the next pieces are formatted, `pov_export.stream`), and
    beside it the image files it reads (textures, `pov_export.textures`; a latlong dome:
    ``<stem>.env.exr``; float EXR). If the SDL cannot be written, neither are they."""
    from pov_export.textures import write_texture_files
    env_file = env_file_for(path)
    with atomic.atomic_path(path) as tmp:
        write_pieces(tmp, (piece.encode("ascii") if isinstance(piece, str) else piece
                           for piece in sdl_chunks(scene, source_note=source_note, env_file=env_file)))
        write_texture_files(scene, Path(path).parent)
        write_files(environment_files(scene, env_file), Path(path).parent)
    return Path(path)


def write_text_atomic(path, text: str) -> Path:
    """Write SDL text atomically (POV-Ray reads it as ASCII; the writer emits nothing else)."""
    return atomic.write_text_atomic(path, text, encoding="ascii")


_STRING = r'"(?:[^"\\\n]|\\.)*"'
_LINE_COMMENT = r"//[^\n]*"


def _strip_comments_and_strings(text: str) -> str:
    """SDL with comments (block comments nest in POV-Ray) and string literals blanked out."""
    outer = re.compile(rf"{_LINE_COMMENT}|{_STRING}|/\*")
    inner = re.compile(r"/\*|\*/")
    out, depth, i = [], 0, 0
    while i < len(text):
        if depth == 0:
            m = outer.search(text, i)
            if m is None:
                out.append(text[i:])
                break
            out.append(text[i:m.start()])
            if m.group() == "/*":
                depth = 1
            else:
                out.append(" ")
        else:
            m = inner.search(text, i)
            if m is None:
                break  # unterminated block comment: the rest is comment
            depth += 1 if m.group() == "/*" else -1
            if depth == 0:
                out.append(" ")
        i = m.end()
    return "".join(out)


def directives(text: str) -> list[str]:
    """The directive names (``version``, ``include``, ``fopen``...) an SDL text uses outside comments and strings."""
    return re.findall(r"#\s*([A-Za-z_]\w*)", _strip_comments_and_strings(text))
