"""The scene's invariants reject bad data with a message naming the offender."""

import numpy as np
import pytest

from tracer.builder import SceneBuilder, look_at_camera, scale
from tracer.scene import Camera, SceneError, Settings


def _cam():
    return look_at_camera((0, 0, 5), (0, 0, 0))


def test_singular_transform_names_the_shape():
    b = SceneBuilder()
    with pytest.raises(SceneError, match="shape /flat: transform is singular"):
        b.sphere(radius=1.0, xform=scale((1.0, 0.0, 1.0)), name="/flat")


def test_non_positive_sizes_are_rejected():
    b = SceneBuilder()
    b.sphere(radius=-1.0, name="/neg")
    with pytest.raises(SceneError, match="/neg: sphere with non-positive size"):
        b.build(_cam())


def test_nan_in_arrays_is_rejected():
    b = SceneBuilder()
    b.point_light((0, np.nan, 0), name="/L")
    with pytest.raises(SceneError, match="NaN"):
        b.build(_cam())


def test_arrays_are_read_only():
    b = SceneBuilder()
    b.sphere(name="/s")
    s = b.build(_cam())
    with pytest.raises(ValueError):
        s.shapes.params[0, 0] = 2.0


@pytest.mark.parametrize("spp", [0, 2, 5])
def test_spp_must_be_a_perfect_square(spp):
    with pytest.raises(SceneError, match="perfect square"):
        Settings(spp=spp)


def test_camera_basis_must_be_unit():
    with pytest.raises(SceneError, match="not a unit vector"):
        Camera(eye=(0, 0, 0), right=(2, 0, 0), up=(0, 1, 0), forward=(0, 0, -1))


def test_material_index_out_of_range():
    b = SceneBuilder()
    b.material("only")
    b.sphere(material=3, name="/s")
    with pytest.raises(SceneError, match="index out of range"):
        b.build(_cam())
