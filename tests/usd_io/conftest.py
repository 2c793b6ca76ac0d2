"""Fixtures for the usd_io tests: write a small stage to tmp_path, and convert it."""

import pytest
from usd_helpers import usda

import usd_io


@pytest.fixture
def write(tmp_path):
    """write(body, name="stage.usda", **usda_kw) -> path of the written stage."""
    def _write(body: str, name: str = "stage.usda", **kw):
        path = tmp_path / name
        path.write_text(usda(body, **kw))
        return path
    return _write


@pytest.fixture
def load(write):
    """load(body, with_camera=, with_light=, metadata=, up_axis=, **load_scene_kw) -> Conversion of `body`."""
    def _load(body: str, *, with_camera: bool = True, with_light: bool = True, metadata: str = "",
              up_axis: str = "Y", **kw):
        return usd_io.load_scene(write(body, with_camera=with_camera, with_light=with_light, metadata=metadata,
                                       up_axis=up_axis), **kw)
    return _load
