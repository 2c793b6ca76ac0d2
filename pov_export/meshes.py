"""Mesh prototypes -> ``#declare``d ``mesh2`` (once each), instances -> ``object { Proto matrix <...> }``.

Per-corner normals and uvs are written face-varying (3 per triangle, explicit
``normal_indices``/``uv_indices``); a prototype with several materials gets a
``texture_list`` and one texture index per face; one with corner colours a ``texture_list`` of
its distinct (material, colour) corners and three texture indices per face, which POV-Ray
interpolates with the hit's barycentrics (docs/pov_mapping.md). Declarations are ASCII pieces of at
most CHUNK rows each, formatted a whole array at a time (`pov_export.literals.vector_rows`),
so a 2 M-triangle mesh streams to the file in seconds; a scene with COMPILED_FROM rows or more
is written by the compiled twin, `pov_export.rowtext`, which formats a smooth mesh's corners
that repeat their point's value once (the same text, in a third of the time).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from pov_export import literals
from pov_export.literals import ROW_SEP, matrix, vec
from pov_export.materials import MaterialRef
from pov_export.names import NameTable, comment
from tracer import meshfacts
from tracer.scene import MeshPrototype, Scene

#: Direction POV-Ray casts its inside test along for closed meshes (any generic direction).
INSIDE_VECTOR = (0.2718281828, 0.5772156649, 0.7853981634)
#: mesh2 vectors per output line.
_PER_LINE = 4
#: Vectors (or faces) formatted and written at a time: the SDL streams, whatever the mesh's size.
CHUNK = 1 << 16
#: Mesh rows (points, faces, per-corner values and their index triples) from which a scene's meshes
#: are written by `pov_export.rowtext`: about where its saving (0.3 of the interpreted path's 0.5 us
#: of CPU a row, measured on a 2-core EPYC) repays the compiled path's start in a process (Numba's
#: target registries and the cached functions: 0.65 s of CPU), which a small `whitted export` would
#: otherwise pay for nothing.
COMPILED_FROM = 2_500_000


def is_closed(proto: MeshPrototype) -> bool:
    """True when the mesh is watertight by position (`tracer.meshfacts.is_closed`, the tracer's rule):
    it has an inside, for POV-Ray's ``inside_vector`` as for the tracer's parity test."""
    return meshfacts.is_closed(proto.points[proto.triangles])


def _block(keyword: str, count: int, pieces: Iterable[bytes]) -> Iterator[bytes]:
    """``  keyword { count,`` then the rows, CHUNK items at a time, then `` }``."""
    yield f"  {keyword} {{ {count},\n    ".encode()
    for k, piece in enumerate(pieces):
        yield ROW_SEP + piece if k else piece
    yield b" }"


def _vector_block(keyword: str, vectors: np.ndarray, fmt=literals) -> Iterator[bytes]:
    """The block of `vectors`, formatted by `fmt` (`pov_export.literals`, or its twin `rowtext`)."""
    return _block(keyword, len(vectors), (fmt.vector_rows(vectors[k:k + CHUNK], _PER_LINE)
                                          for k in range(0, len(vectors), CHUNK)))


def _corner_vector_block(keyword: str, values: np.ndarray, corner_points: np.ndarray) -> Iterator[bytes]:
    """`_vector_block` of per-corner values by `rowtext`, each distinct value of a point formatted
    once (`rowtext.distinct_corner_rows`)."""
    from pov_export import rowtext      # Numba: loaded only by the exports that take the compiled path
    rows, order = rowtext.distinct_corner_rows(values, corner_points)
    items = rowtext.Items(values[rows])
    yield from _block(keyword, len(values), (items.rows(order[k:k + CHUNK], _PER_LINE)
                                             for k in range(0, len(values), CHUNK)))


def _index_block(keyword: str, triples: np.ndarray, texture: np.ndarray | None = None,
                 fmt=literals) -> Iterator[bytes]:
    return _block(keyword, len(triples), (
        fmt.index_rows(triples[k:k + CHUNK], None if texture is None else texture[k:k + CHUNK], _PER_LINE)
        for k in range(0, len(triples), CHUNK)))


def mesh_rows(proto: MeshPrototype) -> int:
    """The rows of a prototype's mesh2 blocks (points, faces, and per corner array its values and
    index triples)."""
    t = len(proto.triangles)
    return len(proto.points) + t + 4 * t * (int(proto.smooth) + int(len(proto.corner_uvs) > 0))


def mesh_interior(proto: MeshPrototype, materials: list[MaterialRef]) -> MaterialRef | None:
    """The material whose interior (IOR) a mesh gets (`tracer.meshfacts.interior_material`, the tracer's
    choice too: POV-Ray gives an object one interior), None when it has no transparent material."""
    k = meshfacts.interior_material(proto.material, np.array([m.interior is not None for m in materials]))
    return materials[k] if k >= 0 else None


def corner_textures(proto: MeshPrototype, materials: list[MaterialRef], has_uvs: bool,
                    names: NameTable) -> tuple[list[str], list[str], np.ndarray]:
    """(texture_list entries, declarations they need, (T,3) entry of each corner) for a prototype with
    corner colours: one texture per distinct (material, colour); a corner whose material has an image
    texture on a mesh with uvs takes that texture (it wins, as in the kernel)."""
    material = np.repeat(proto.material, 3)
    colour = proto.corner_colours.reshape(-1, 3).copy()
    imaged = np.array([m.uv_texture is not None for m in materials], dtype=bool)[material] & has_uvs
    colour[imaged] = -1.0
    keys, inverse = np.unique(np.column_stack([material, colour]), axis=0, return_inverse=True)
    entries, declarations = [], []
    for k, key in enumerate(keys):
        ref = materials[int(key[0])]
        if key[1] < 0:
            entries.append(f"texture {{ {ref.for_uvs(True)} }}")
            continue
        sdl, layered = ref.coloured(key[1:])
        if layered:   # two texture statements: only a declared identifier can stand in a texture_list
            ident = names.identifier("C", f"{proto.name} corner {k}")
            declarations.append(f"#declare {ident} = {sdl};")
            sdl = f"texture {{ {ident} }}"
        entries.append(sdl)
    return entries, declarations, inverse.reshape(-1, 3)


def prototype_chunks(proto: MeshPrototype, ident: str, materials: list[MaterialRef],
                     names: NameTable | None = None, compiled: bool = False) -> Iterator[bytes]:
    """``#declare ident = mesh2 {...}`` as ASCII pieces: per-corner normals and uvs face-varying, one
    texture per triangle, or per corner with corner colours (`names`: for the declarations they need);
    `compiled`: formatted by `rowtext` (the same text)."""
    fmt = literals
    if compiled:
        from pov_export import rowtext  # Numba: loaded only by the exports that take the compiled path
        fmt = rowtext
    t = len(proto.triangles)
    corners = np.arange(3 * t).reshape(t, 3)
    has_uvs = len(proto.corner_uvs) > 0
    # normal_indices and uv_indices are the same rows: made once when both are written
    shared = ([fmt.index_rows(corners[k:k + CHUNK], None, _PER_LINE) for k in range(0, t, CHUNK)]
              if proto.smooth and has_uvs else None)

    def corner_block(keyword: str) -> Iterator[bytes]:
        return _index_block(keyword, corners, fmt=fmt) if shared is None else _block(keyword, t, shared)

    def corner_values(keyword: str, values: np.ndarray) -> Iterator[bytes]:
        return (_corner_vector_block(keyword, values, proto.triangles.ravel()) if compiled
                else _vector_block(keyword, values))

    used = np.unique(proto.material)
    glass = mesh_interior(proto, materials)
    parts: list[Iterable[bytes]] = [_vector_block("vertex_vectors", proto.points, fmt)]
    if proto.smooth:
        parts.append(corner_values("normal_vectors", proto.corner_normals.reshape(-1, 3)))
    if has_uvs:
        parts.append(corner_values("uv_vectors", proto.corner_uvs.reshape(-1, 2)))
    coloured = len(proto.corner_colours) > 0
    declarations: list[str] = []
    if coloured:
        entries, declarations, tags = corner_textures(proto, materials, has_uvs, names or NameTable())
        parts.append([f"  texture_list {{ {len(entries)},\n    ".encode(), "\n    ".join(entries).encode(), b" }"])
        parts.append(_index_block("face_indices", proto.triangles, tags, fmt))
    elif len(used) > 1:
        entries = " ".join(f"texture {{ {materials[int(m)].for_uvs(has_uvs)} }}" for m in used)
        parts.append([f"  texture_list {{ {len(used)}, {entries} }}".encode()])
        parts.append(_index_block("face_indices", proto.triangles, np.searchsorted(used, proto.material), fmt))
    else:
        parts.append(_index_block("face_indices", proto.triangles, fmt=fmt))
    if proto.smooth:
        parts.append(corner_block("normal_indices"))
    if has_uvs:
        parts.append(corner_block("uv_indices"))
    if glass and is_closed(proto):
        # Solid for POV-Ray, so rays know when they are inside its interior. Opaque meshes stay
        # hollow on purpose: a solid around the camera joins every camera ray's interior list,
        # which zeroes POV-Ray's Fresnel at the exit faces of glass (see shapes.shell_around_camera).
        parts.append([f"  inside_vector {vec(INSIDE_VECTOR)}".encode()])
    if len(used) == 1 and not coloured:
        parts.append([f"  {materials[int(used[0])].object_modifiers(has_uvs)}".encode()])
    elif glass:
        parts.append([f"  interior {{ {glass.interior} }}".encode()])
    for declaration in declarations:
        yield declaration.encode() + b"\n"
    yield f"// mesh {comment(proto.name)}\n#declare {ident} = mesh2 {{\n".encode()
    for k, part in enumerate(parts):
        if k:
            yield b"\n"
        yield from part
    yield b"\n}"


def meshes_sdl(scene: Scene, names: NameTable, materials: list[MaterialRef]) -> tuple[Iterator[bytes] | None, str]:
    """(prototype declarations as ASCII pieces, None when no prototype is used; instances): each used
    prototype declared once, one object per instance."""
    m = scene.meshes
    used = sorted(set(int(k) for k in m.prototype))
    idents = {k: names.identifier("P", m.prototypes[k].name) for k in used}
    compiled = sum(mesh_rows(m.prototypes[k]) for k in used) >= COMPILED_FROM
    instances = "\n".join(f"// {comment(m.names[i])}\nobject {{ {idents[int(m.prototype[i])]} {matrix(m.xform[i])} }}"
                          for i in range(len(m)))

    def declarations() -> Iterator[bytes]:
        for n, k in enumerate(used):
            if n:
                yield b"\n\n"
            yield from prototype_chunks(m.prototypes[k], idents[k], materials, names, compiled)

    return (declarations() if used else None), instances
