"""Mesh prototypes -> ``#declare``d ``mesh2`` (once each), instances -> ``object { Proto matrix <...> }``.

Per-corner normals and uvs are written face-varying (3 per triangle, explicit
``normal_indices``/``uv_indices``); a prototype with several materials gets a
``texture_list`` and one texture index per face.
"""

from __future__ import annotations

import numpy as np

from pov_export.literals import matrix, vec
from pov_export.materials import MaterialRef
from pov_export.names import NameTable, comment
from tracer.scene import MeshPrototype, Scene

#: Direction POV-Ray casts its inside test along for closed meshes (any generic direction).
INSIDE_VECTOR = (0.2718281828, 0.5772156649, 0.7853981634)
#: mesh2 vectors per output line.
_PER_LINE = 4


def is_closed(proto: MeshPrototype) -> bool:
    """True when every edge is shared by exactly two triangles (a closed surface has an inside)."""
    tri = proto.triangles
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool(np.all(counts == 2))


def _vector_block(keyword: str, vectors: np.ndarray) -> str:
    items = [vec(v) for v in vectors]
    rows = [", ".join(items[k:k + _PER_LINE]) for k in range(0, len(items), _PER_LINE)]
    return f"  {keyword} {{ {len(items)},\n    " + ",\n    ".join(rows) + " }"


def _index_block(keyword: str, triples: np.ndarray, texture: np.ndarray | None = None) -> str:
    if texture is None:
        items = [f"<{a}, {b}, {c}>" for a, b, c in triples]
    else:
        items = [f"<{a}, {b}, {c}>, {k}" for (a, b, c), k in zip(triples, texture)]
    rows = [", ".join(items[k:k + _PER_LINE]) for k in range(0, len(items), _PER_LINE)]
    return f"  {keyword} {{ {len(items)},\n    " + ",\n    ".join(rows) + " }"


def mesh_interior(proto: MeshPrototype, materials: list[MaterialRef]) -> MaterialRef | None:
    """The material whose interior (IOR) a mesh gets: its first transparent one (POV: one interior per object)."""
    for m in np.unique(proto.material):
        if materials[int(m)].interior:
            return materials[int(m)]
    return None


def prototype_sdl(proto: MeshPrototype, ident: str, materials: list[MaterialRef]) -> str:
    """``#declare ident = mesh2 {...}``: per-corner normals and uvs face-varying, one texture per triangle."""
    t = len(proto.triangles)
    corners = np.arange(3 * t).reshape(t, 3)
    parts = [_vector_block("vertex_vectors", proto.points)]
    if proto.smooth:
        parts.append(_vector_block("normal_vectors", proto.corner_normals.reshape(-1, 3)))
    if len(proto.corner_uvs):
        parts.append(_vector_block("uv_vectors", proto.corner_uvs.reshape(-1, 2)))
    used = np.unique(proto.material)
    has_uvs = len(proto.corner_uvs) > 0
    if len(used) > 1:
        entries = " ".join(f"texture {{ {materials[int(m)].for_uvs(has_uvs)} }}" for m in used)
        parts.append(f"  texture_list {{ {len(used)}, {entries} }}")
        parts.append(_index_block("face_indices", proto.triangles, np.searchsorted(used, proto.material)))
    else:
        parts.append(_index_block("face_indices", proto.triangles))
    if proto.smooth:
        parts.append(_index_block("normal_indices", corners))
    if len(proto.corner_uvs):
        parts.append(_index_block("uv_indices", corners))
    if is_closed(proto) and mesh_interior(proto, materials):
        # Solid for POV-Ray, so rays know when they are inside its interior. Opaque meshes stay
        # hollow on purpose: a solid around the camera joins every camera ray's interior list,
        # which zeroes POV-Ray's Fresnel at the exit faces of glass (see shapes.shell_around_camera).
        parts.append(f"  inside_vector {vec(INSIDE_VECTOR)}")
    if len(used) == 1:
        parts.append(f"  {materials[int(used[0])].object_modifiers(has_uvs)}")
    else:
        glass = mesh_interior(proto, materials)
        if glass:
            parts.append(f"  interior {{ {glass.interior} }}")
    return f"// mesh {comment(proto.name)}\n#declare {ident} = mesh2 {{\n" + "\n".join(parts) + "\n}"


def meshes_sdl(scene: Scene, names: NameTable, materials: list[MaterialRef]) -> tuple[str, str]:
    """(prototype declarations, instances): each used prototype declared once, one object per instance."""
    m = scene.meshes
    used = sorted(set(int(k) for k in m.prototype))
    idents = {k: names.identifier("P", m.prototypes[k].name) for k in used}
    declarations = "\n\n".join(prototype_sdl(m.prototypes[k], idents[k], materials) for k in used)
    instances = "\n".join(f"// {comment(m.names[i])}\nobject {{ {idents[int(m.prototype[i])]} {matrix(m.xform[i])} }}"
                          for i in range(len(m)))
    return declarations, instances
