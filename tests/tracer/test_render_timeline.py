"""run_kernel's timeline: one entry per batch, every tile in exactly one, each worker's batches one after
another, and the image the same as without it (tracer.render.run_kernel)."""

import numpy as np

from tests.tracer.test_render_cancel import _scene
from tracer import kernel
from tracer.effects import analyse, kernel_args
from tracer.pack import no_camera_media, pack
from tracer.records import kernel_records
from tracer.render import compile_kernel, render, run_kernel


def test_the_timeline_has_every_batch_and_tile_once_and_changes_no_pixel():
    scene = _scene(96, 64, 4)
    s, effects, sources = scene.settings, analyse(scene), []
    P = pack(scene, None, sources)
    fx, R = kernel_args(scene, P, effects, sources), kernel_records(P)
    compile_kernel(scene, P, effects, fx, R, None)
    image = np.zeros((s.height, s.width, 3))
    timeline = []
    counters = run_kernel(R, no_camera_media(), fx, s.width, s.height, s.samples_per_axis, effects.depth,
                          (0, s.height), image, threads=2, timeline=timeline)
    n_tiles = kernel.tile_count(s.width, 0, s.height)
    assert n_tiles == 24 and len(counters) == n_tiles
    spans = sorted((b.first, b.last) for b in timeline)
    assert spans[0][0] == 0 and spans[-1][1] == n_tiles and all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
    assert {b.worker for b in timeline} <= {0, 1}
    for w in (0, 1):
        mine = sorted((b.start, b.end) for b in timeline if b.worker == w)
        assert all(0.0 <= a <= b for a, b in mine) and all(p[1] <= q[0] for p, q in zip(mine, mine[1:]))
    assert all(b.cpu >= 0.0 for b in timeline)
    assert np.array_equal(image, render(scene).image)
