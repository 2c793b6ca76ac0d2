"""Mesh prototypes -> ``#declare``d ``mesh2`` (once each), instances -> ``object { Proto matrix <...> }``.

Per-corner normals and uvs are written face-varying (3 per triangle, explicit
``normal_indices``/``uv_indices``); a prototype with several materials gets a
``texture_list`` and one texture index per face. Declarations are ASCII pieces of at
most CHUNK rows each, formatted a whole array at a time (`pov_export.literals.vector_rows`),
so a 2 M-triangle mesh streams to the file in seconds.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np
from numba import njit

from pov_export.literals import ROW_SEP, index_rows, matrix, vec, vector_items, vector_rows
from pov_export.materials import MaterialRef
from pov_export.names import NameTable, comment
from tracer import meshfacts
from tracer.scene import MeshPrototype, Scene
from tracer.vec import JIT

#: Direction POV-Ray casts its inside test along for closed meshes (any generic direction).
INSIDE_VECTOR = (0.2718281828, 0.5772156649, 0.7853981634)
#: mesh2 vectors per output line.
_PER_LINE = 4
#: Vectors (or faces) formatted and written at a time: the SDL streams, whatever the mesh's size.
CHUNK = 1 << 16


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


def _vector_block(keyword: str, vectors: np.ndarray) -> Iterator[bytes]:
    return _block(keyword, len(vectors), (vector_rows(vectors[k:k + CHUNK], _PER_LINE)
                                          for k in range(0, len(vectors), CHUNK)))


def distinct_corner_rows(values: np.ndarray, corner_points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, order) with values[rows][order] == values: per-corner values (3T, d) with each point's
    corners that agree with its first corner (a smooth normal, a uv away from seams) sharing that
    corner's row, so that it is formatted once. Equal floats have one text (0 and -0 both write "0")."""
    order = np.empty(len(values), dtype=np.int64)
    first = np.full(int(corner_points.max()) + 1 if len(values) else 0, -1, dtype=np.int64)
    return _distinct(np.ascontiguousarray(values, dtype=np.float64), corner_points, first, order), order


@njit(**JIT)
def _distinct(values, corner_points, first, order):
    """`distinct_corner_rows` in one pass: first[p] becomes point p's first corner, order[c] corner c's
    row; returns the rows."""
    rows = np.empty(len(values), dtype=np.int64)
    count = 0
    for c in range(len(values)):
        f = first[corner_points[c]]
        if f >= 0:
            same = True
            for k in range(values.shape[1]):
                if values[c, k] != values[f, k]:
                    same = False
                    break
            if same:
                order[c] = order[f]
                continue
        else:
            first[corner_points[c]] = c
        rows[count] = c
        order[c] = count
        count += 1
    return rows[:count]


def _corner_vector_block(keyword: str, values: np.ndarray, corner_points: np.ndarray) -> Iterator[bytes]:
    """`_vector_block` of per-corner values, each distinct value of a point formatted once
    (`distinct_corner_rows`)."""
    rows, order = distinct_corner_rows(values, corner_points)
    items = vector_items(values[rows])
    yield from _block(keyword, len(values), (items.rows(order[k:k + CHUNK], _PER_LINE)
                                             for k in range(0, len(values), CHUNK)))


def _index_block(keyword: str, triples: np.ndarray, texture: np.ndarray | None = None) -> Iterator[bytes]:
    return _block(keyword, len(triples), (
        index_rows(triples[k:k + CHUNK], None if texture is None else texture[k:k + CHUNK], _PER_LINE)
        for k in range(0, len(triples), CHUNK)))


def mesh_interior(proto: MeshPrototype, materials: list[MaterialRef]) -> MaterialRef | None:
    """The material whose interior (IOR) a mesh gets (`tracer.meshfacts.interior_material`, the tracer's
    choice too: POV-Ray gives an object one interior), None when it has no transparent material."""
    k = meshfacts.interior_material(proto.material, np.array([m.interior is not None for m in materials]))
    return materials[k] if k >= 0 else None


def prototype_chunks(proto: MeshPrototype, ident: str, materials: list[MaterialRef]) -> Iterator[bytes]:
    """``#declare ident = mesh2 {...}`` as ASCII pieces: per-corner normals and uvs face-varying, one
    texture per triangle."""
    t = len(proto.triangles)
    corners = np.arange(3 * t).reshape(t, 3)
    corner_points = proto.triangles.ravel()
    has_uvs = len(proto.corner_uvs) > 0
    # normal_indices and uv_indices are the same rows: made once when both are written
    shared = ([index_rows(corners[k:k + CHUNK], None, _PER_LINE) for k in range(0, t, CHUNK)]
              if proto.smooth and has_uvs else None)

    def corner_block(keyword: str) -> Iterator[bytes]:
        return _index_block(keyword, corners) if shared is None else _block(keyword, t, shared)

    used = np.unique(proto.material)
    glass = mesh_interior(proto, materials)
    parts: list[Iterable[bytes]] = [_vector_block("vertex_vectors", proto.points)]
    if proto.smooth:
        parts.append(_corner_vector_block("normal_vectors", proto.corner_normals.reshape(-1, 3), corner_points))
    if has_uvs:
        parts.append(_corner_vector_block("uv_vectors", proto.corner_uvs.reshape(-1, 2), corner_points))
    if len(used) > 1:
        entries = " ".join(f"texture {{ {materials[int(m)].for_uvs(has_uvs)} }}" for m in used)
        parts.append([f"  texture_list {{ {len(used)}, {entries} }}".encode()])
        parts.append(_index_block("face_indices", proto.triangles, np.searchsorted(used, proto.material)))
    else:
        parts.append(_index_block("face_indices", proto.triangles))
    if proto.smooth:
        parts.append(corner_block("normal_indices"))
    if has_uvs:
        parts.append(corner_block("uv_indices"))
    if glass and is_closed(proto):
        # Solid for POV-Ray, so rays know when they are inside its interior. Opaque meshes stay
        # hollow on purpose: a solid around the camera joins every camera ray's interior list,
        # which zeroes POV-Ray's Fresnel at the exit faces of glass (see shapes.shell_around_camera).
        parts.append([f"  inside_vector {vec(INSIDE_VECTOR)}".encode()])
    if len(used) == 1:
        parts.append([f"  {materials[int(used[0])].object_modifiers(has_uvs)}".encode()])
    elif glass:
        parts.append([f"  interior {{ {glass.interior} }}".encode()])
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
    instances = "\n".join(f"// {comment(m.names[i])}\nobject {{ {idents[int(m.prototype[i])]} {matrix(m.xform[i])} }}"
                          for i in range(len(m)))

    def declarations() -> Iterator[bytes]:
        for n, k in enumerate(used):
            if n:
                yield b"\n\n"
            yield from prototype_chunks(m.prototypes[k], idents[k], materials)

    return (declarations() if used else None), instances
