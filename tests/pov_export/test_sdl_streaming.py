"""Mesh data is written a whole array at a time and streamed in chunks: the text is the one
`num`/`vec` give number by number, by the interpreted path (`pov_export.literals`) and its compiled
twin (`pov_export.rowtext`) alike, every float reads back exactly, chunk boundaries do not show,
and a failed write leaves nothing behind."""

import re

import numpy as np
import pytest

import povscenes
from pov_export import meshes, render_povray, scene_to_sdl, stream, write_sdl
from pov_export import literals, rowtext
from pov_export.literals import num, vec
from pov_export.sdl import sdl_chunks
from povtest import needs_povray, unexpected_warnings
from tracer.builder import SceneBuilder, look_at_camera
from tracer.scene import MeshPrototype, Settings

EDGES = [0.0, -0.0, 1.0, -3.0, 0.1, 1 / 3, 1e-4, np.nextafter(1e-4, 0.0), np.nextafter(1e-4, 1.0), 1e-5,
         -1.25e-5, 1e-7, 5e-324, -1e-300, 1e15, 9999999999999998.0, 1e16, 2.0 ** 53 + 2, 1e22,
         1.7976931348623157e308, 123456789012345.6]


#: The two writers of mesh rows, which must write the same text.
FORMATTERS = pytest.mark.parametrize("fmt", [literals, rowtext], ids=["interpreted", "compiled"])


def one_by_one(vectors, per_line=4) -> str:
    """The reference text: `vec` per vector, `per_line` to a row."""
    items = [vec(v) for v in vectors]
    return ",\n    ".join(", ".join(items[k:k + per_line]) for k in range(0, len(items), per_line))


def random_floats(n, seed=3):
    """Finite float64s from random bit patterns: every exponent, both signs, subnormals."""
    bits = np.random.default_rng(seed).integers(0, 2 ** 64, size=2 * n, dtype=np.uint64)
    v = bits.view(np.float64)
    return v[np.isfinite(v)][:n]


@pytest.mark.parametrize("d, n", [(3, 1), (3, 7), (2, 9), (3, 4000), (2, 4002)])
@FORMATTERS
def test_vector_rows_is_the_text_vec_writes(d, n, fmt):
    values = np.concatenate([EDGES, random_floats(n * d)])[:n * d].reshape(n, d)
    assert fmt.vector_rows(values).decode() == one_by_one(values)


@FORMATTERS
def test_small_magnitudes_where_orjson_and_repr_notations_differ(fmt):
    rng = np.random.default_rng(11)
    values = rng.choice([-1.0, 1.0], 6000) * 10.0 ** rng.uniform(-11.0, -3.5, 6000)
    values[::5] += 10.0    # 10.0000x: a small tail inside a longer number stays as it is
    assert fmt.vector_rows(values.reshape(-1, 3)).decode() == one_by_one(values.reshape(-1, 3))


@pytest.mark.parametrize("share", [0.01, 0.5])   # few integral values (each written by num), many (.0 stripped)
@FORMATTERS
def test_integral_values_lose_their_point_zero(share, fmt):
    rng = np.random.default_rng(13)
    values = rng.normal(size=(20000, 3))
    pick = rng.random(values.shape) < share
    values[pick] = rng.choice([0.0, -0.0, 1.0, -3.0, 1e17, 2.0 ** 60], pick.sum())
    assert fmt.vector_rows(values).decode() == one_by_one(values)


@FORMATTERS
def test_every_number_reads_back_exactly(fmt):
    values = np.concatenate([EDGES, random_floats(30000)]).reshape(-1, 3)
    text = fmt.vector_rows(values).decode()
    tokens = re.findall(r"[^<>,\s]+", text)
    assert np.array_equal(np.array([float(t) for t in tokens]), (values + 0.0).ravel())
    assert all(t == num(float(t)) for t in tokens[:len(EDGES)])


@FORMATTERS
def test_a_non_finite_number_is_refused_like_num(fmt):
    with pytest.raises(ValueError, match="cannot write a non-finite number to SDL: nan"):
        fmt.vector_rows(np.array([[0.0, np.nan, 1.0]]))
    with pytest.raises(ValueError, match="cannot write a non-finite number to SDL: inf"):
        fmt.vector_rows(np.array([[np.inf, 0.0, 1.0]]))


@FORMATTERS
def test_index_rows_with_and_without_texture_indices(fmt):
    tri = np.arange(21).reshape(7, 3)
    tags = np.array([0, 1, 2, 0, 1, 2, 10])
    plain = [f"<{a}, {b}, {c}>" for a, b, c in tri]
    tagged = [f"<{a}, {b}, {c}>, {k}" for (a, b, c), k in zip(tri, tags)]
    join = lambda items: ",\n    ".join(", ".join(items[k:k + 4]) for k in range(0, len(items), 4))  # noqa: E731
    assert fmt.index_rows(tri).decode() == join(plain)
    assert fmt.index_rows(tri, tags).decode() == join(tagged)


def _big_mesh_scene(triangles: int):
    rng = np.random.default_rng(5)
    b = SceneBuilder()
    red, blue = b.material("/red", diffuse=(0.8, 0.1, 0.1)), b.material("/blue", diffuse=(0.1, 0.1, 0.8))
    points = rng.normal(size=(triangles + 2, 3))
    tri = np.stack([np.arange(triangles), np.arange(triangles) + 1, np.arange(triangles) + 2], axis=1)
    b.mesh(points, tri, material=np.where(np.arange(triangles) % 3, red, blue), name="/Big",
           corner_normals=rng.normal(size=(triangles, 3, 3)), corner_uvs=rng.random((triangles, 3, 2)))
    b.point_light((0, 0, 10))
    return b.build(look_at_camera((0, 0, 10), (0, 0, 0)))


@FORMATTERS
def test_empty_arrays_write_nothing(fmt):
    assert fmt.vector_rows(np.zeros((0, 3))) == b"" == fmt.index_rows(np.zeros((0, 3), dtype=int))
    assert fmt.index_rows(np.zeros((0, 3), dtype=int), np.zeros(0, dtype=int)) == b""


@FORMATTERS
def test_numbers_in_every_notation_orjson_and_repr_write_differently(fmt):
    """Exponents of one, two and three digits, both signs, negative values, an integral value with and
    without its zeros, next to positional ones: `pov_export.rowtext` rewrites each as num does."""
    values = np.array([[-1.5e-7, 2e-5, -0.00012], [1e16, -1.25e+100, 5e-324], [-0.0, 100.0, -120000.0],
                       [1e15, -9.5e15, 0.5], [-1e-4, 1.2345e-4, 7e-10]])
    assert fmt.vector_rows(values).decode() == one_by_one(values)
    assert fmt.vector_rows(values, per_line=2).decode() == one_by_one(values, per_line=2)


def test_corners_that_agree_with_their_points_first_corner_share_its_row():
    # points 0 1 2 | 0 2 3: point 0's second corner (3) agrees, point 2's (4) does not; -0 equals 0
    values = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [1.0, -0.0], [3.5, 0.0], [4.0, 0.0]])
    rows, order = rowtext.distinct_corner_rows(values, np.array([0, 1, 2, 0, 2, 3]))
    assert rows.tolist() == [0, 1, 2, 4, 5] and order.tolist() == [0, 1, 2, 0, 3, 4]
    assert np.array_equal(values[rows][order], values)
    assert rowtext.Items(values[rows]).rows(order, 4).decode() == one_by_one(values)
    assert rowtext.Items(np.zeros((0, 2))).rows(np.zeros(0, dtype=np.int64), 4) == b""


@pytest.mark.parametrize("text", ["0.1", "-0.25", "0.00012", "1.2e-4", "1.5e-1", "12.5e-1", "0.000015", "1.5e-7",
                                  "-1e+16", "1e16", "123.0", "1e2", "0.0", "-0.0", "100.0", "5e-324", "0.001e3",
                                  "1.7976931348623157e+308", "9999999999999998.0"])
def test_the_compiled_number_rewrite_writes_any_notation_as_num(text):
    """`rowtext._number` on notations orjson writes and ones it does not (1.2e-4, 12.5e-1, 1e2)."""
    src = np.frombuffer(text.encode(), dtype=np.uint8)
    out = np.zeros(64, dtype=np.uint8)
    n = rowtext._number(src, 0, len(src), out, 0)
    assert out[:n].tobytes().decode() == num(float(text))


def _items(text: str, keyword: str) -> str:
    return re.search(keyword + r" \{ \d+,\n    (.*?) \}", text, re.S).group(1)


def _rough(rng, shape, specials):
    """Values of every magnitude from 1e-8 to 1e8 (positional and scientific in repr), a fifth of
    them replaced by `specials`."""
    v = rng.normal(size=shape) * 10.0 ** rng.uniform(-8.0, 8.0, shape)
    pick = rng.random(shape) < 0.2
    v[pick] = rng.choice(specials, pick.sum())
    return v


def _kind_scene(kind: str):
    """A 200-triangle mesh with rough values (`_rough`: tiny, huge, integral, negative zero; points of
    at most unit size plus their tiny offsets, so that POV-Ray renders it finite): faceted, with
    per-corner normals, uvs, both, or both with duplicate corners and two materials."""
    rng = np.random.default_rng(7)
    n = 200
    points = rng.choice([0.0, -0.0, 1.0, -0.5, 0.1], (n + 2, 3)) + _rough(rng, (n + 2, 3), [0.0, 1e-4]) * 1e-9
    tri = np.stack([np.arange(n), np.arange(n) + 1, np.arange(n) + 2], axis=1)
    normals = _rough(rng, (n, 3, 3), [0.0, -0.0, 1.0, -1e-5, 1 / 3, 123.0, 1e16, 1e22])
    uvs = _rough(rng, (n, 3, 2), [0.0, -0.0, 1.0, 0.5, 2e-7, 1e16])
    kw = {"faceted": {}, "normals": {"corner_normals": normals}, "uvs": {"corner_uvs": uvs},
          "both": {"corner_normals": normals, "corner_uvs": uvs}}.get(kind)
    b = SceneBuilder()
    red, blue = b.material("/red", diffuse=(0.8, 0.1, 0.1)), b.material("/blue", diffuse=(0.1, 0.1, 0.8))
    material = red
    if kw is None:          # duplicate corners: every corner a copy of its triangle's first
        kw = {"corner_normals": normals[:, :1].repeat(3, axis=1), "corner_uvs": uvs[:, :1].repeat(3, axis=1)}
        material = np.where(np.arange(n) % 3, red, blue)
    b.mesh(points, tri, material=material, name="/M", **kw)
    b.point_light((0, 0, 10))
    return b.build(look_at_camera((0, 0, 10), (0, 0, 0)), Settings(width=16, height=12))


KINDS = ["faceted", "normals", "uvs", "both", "duplicates"]


@pytest.mark.parametrize("compiled", [False, True], ids=["interpreted", "compiled"])
@pytest.mark.parametrize("kind", KINDS)
def test_each_block_of_each_kind_of_mesh_is_the_text_vec_writes(kind, compiled, monkeypatch):
    if compiled:
        monkeypatch.setattr(meshes, "COMPILED_FROM", 0)
    scene = _kind_scene(kind)
    proto = scene.meshes.prototypes[0]
    text = scene_to_sdl(scene)
    assert _items(text, "vertex_vectors") == one_by_one(proto.points)
    t = len(proto.triangles)
    corners = [f"<{3 * k}, {3 * k + 1}, {3 * k + 2}>" for k in range(t)]
    join = lambda items: ",\n    ".join(", ".join(items[k:k + 4]) for k in range(0, len(items), 4))  # noqa: E731
    assert ("normal_vectors" in text) == proto.smooth and ("uv_vectors" in text) == (len(proto.corner_uvs) > 0)
    if proto.smooth:
        assert _items(text, "normal_vectors") == one_by_one(proto.corner_normals.reshape(-1, 3))
        assert _items(text, "normal_indices") == join(corners)
    if len(proto.corner_uvs):
        assert _items(text, "uv_vectors") == one_by_one(proto.corner_uvs.reshape(-1, 2))
        assert _items(text, "uv_indices") == join(corners)
    tags = np.searchsorted(np.unique(proto.material), proto.material)
    faces = [f"<{a}, {b}, {c}>" + (f", {k}" if kind == "duplicates" else "")
             for (a, b, c), k in zip(proto.triangles, tags)]
    assert _items(text, "face_indices") == join(faces)


@needs_povray
@pytest.mark.parametrize("kind", KINDS)
def test_povray_parses_each_kind_of_mesh(kind, tmp_path, monkeypatch):
    monkeypatch.setattr(meshes, "COMPILED_FROM", 0)     # the compiled twin's text (the same as the other's)
    result = render_povray(_kind_scene(kind), keep_sdl=tmp_path / "mesh.pov", threads=1)
    assert result.image.shape == (12, 16, 3) and unexpected_warnings(result) == []


def test_the_compiled_twin_writes_scenes_of_COMPILED_FROM_mesh_rows_and_more(monkeypatch):
    scene = _kind_scene("both")
    rows = meshes.mesh_rows(scene.meshes.prototypes[0])
    assert rows == 202 + 200 + 2 * 4 * 200          # points, faces; normals and uvs: 3 values + 1 triple a face
    calls = []
    for fmt in (literals, rowtext):
        monkeypatch.setattr(fmt, "vector_rows", lambda *a, real=fmt.vector_rows, fmt=fmt: calls.append(fmt) or real(*a))
    for threshold, expected in ((rows + 1, literals), (rows, rowtext)):
        monkeypatch.setattr(meshes, "COMPILED_FROM", threshold)
        calls.clear()
        scene_to_sdl(scene)
        assert set(calls) == {expected}


@pytest.mark.parametrize("compiled", [False, True], ids=["interpreted", "compiled"])
def test_chunk_boundaries_do_not_show(compiled, monkeypatch):
    if compiled:
        monkeypatch.setattr(meshes, "COMPILED_FROM", 0)
    n = meshes.CHUNK + 5
    scene = _big_mesh_scene(n)
    text = scene_to_sdl(scene)
    proto = scene.meshes.prototypes[0]
    block = re.search(r"vertex_vectors \{ (\d+),\n    (.*?) \}", text, re.S)
    assert int(block.group(1)) == n + 2
    assert block.group(2) == one_by_one(proto.points)
    normals = re.search(r"normal_vectors \{ \d+,\n    (.*?) \}", text, re.S).group(1)
    assert normals == one_by_one(proto.corner_normals.reshape(-1, 3))
    faces = re.search(r"face_indices \{ (\d+),\n    (.*?) \}", text, re.S)
    tags = np.searchsorted(np.unique(proto.material), proto.material)
    items = [f"<{a}, {b}, {c}>, {k}" for (a, b, c), k in zip(proto.triangles, tags)]
    assert int(faces.group(1)) == n
    assert faces.group(2) == ",\n    ".join(", ".join(items[k:k + 4]) for k in range(0, len(items), 4))
    assert len(list(sdl_chunks(scene))) > 4     # it streams: several pieces per large block


def test_write_sdl_streams_the_same_text_and_leaves_nothing_when_it_fails(tmp_path, monkeypatch):
    scene = povscenes.instanced_mesh()
    path = write_sdl(scene, tmp_path / "scene.pov")
    assert path.read_bytes() == scene_to_sdl(scene).encode("ascii")

    def failing(*args, **kw):
        yield "#version 3.7;\n"
        raise ValueError("cannot write a non-finite number to SDL: nan")

    monkeypatch.setattr("pov_export.sdl.sdl_chunks", failing)
    with pytest.raises(ValueError):
        write_sdl(scene, tmp_path / "other.pov")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.pov"]


#: A tetrahedron's corners and a fifth point off it.
_TETRA_POINTS = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])


def _proto(tri, points=_TETRA_POINTS):
    tri = np.asarray(tri)
    return MeshPrototype(np.asarray(points, dtype=np.float64), tri, np.zeros((0, 3, 3)), np.zeros((0, 3, 2)),
                         np.zeros(len(tri), dtype=np.int32), "p")


def test_is_closed_counts_each_edge_by_position():
    tetra = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    assert meshes.is_closed(_proto(tetra))
    assert not meshes.is_closed(_proto(tetra[:3]))                            # an open face
    assert not meshes.is_closed(_proto(tetra + [[0, 1, 4]]))                  # a fin: edges 0-4, 1-4 used once
    # a two-sided fin: edge 0-1 used four times, every edge an even number of times. A ray through the
    # fin crosses it twice, so the parity (inside_vector's, the tracer's) still tells inside from outside.
    assert meshes.is_closed(_proto(tetra + [[0, 1, 4], [1, 0, 4]]))
    # face 1-2-3 on its own three copies of the corners (split vertices): the same closed surface
    split = np.concatenate([_TETRA_POINTS[:4], _TETRA_POINTS[1:4]])
    assert meshes.is_closed(_proto([[0, 2, 1], [0, 1, 3], [0, 3, 2], [4, 5, 6]], split))


def test_write_pieces_writes_every_piece_in_order_through_its_flushes(tmp_path, monkeypatch):
    monkeypatch.setattr(stream, "FLUSH_BYTES", 10)        # a flush to disk every other piece
    pieces = [bytes([65 + k % 26]) * 7 for k in range(50)]
    assert stream.write_pieces(tmp_path / "out", iter(pieces)) == 350
    assert (tmp_path / "out").read_bytes() == b"".join(pieces)


def test_a_failing_write_is_raised_to_the_caller_and_stops_the_formatting(tmp_path):
    pulled = []

    def pieces():
        for k in range(1000):
            pulled.append(k)
            yield "not bytes" if k == 3 else b"x"        # the writer's f.write raises TypeError

    with pytest.raises(TypeError):
        stream.write_pieces(tmp_path / "out", pieces())
    assert len(pulled) <= 4 + stream.DEPTH + 2           # the producer stopped soon after
