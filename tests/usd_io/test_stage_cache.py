"""usd_io.stage_cache: a batch's frames converted with one StageCache are the same Scenes, array for
array, with the same warnings, as each frame converted on its own from a freshly opened stage; and the
cache keeps only what cannot change with time."""

import os
from pathlib import Path

import numpy as np
from animated_stage import ONE_SAMPLE, RIGGED, scene_differences, write_animated, write_stage

from tracer.image import write_display
from usd_io import load_scene
from usd_io.report import Report
from usd_io.stage import open_stage
from usd_io.stage_cache import StageCache

ORBIT = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "anim_orbit.usda"


def alone(path, frame, **kw):
    """The frame converted on its own: a fresh stage, no cache."""
    return load_scene(path, frame=frame, stage=open_stage(path, Report()), **kw)


def batch(path, frames, **kw):
    """The frames converted one after another from one open stage with one cache, and the cache."""
    stage = open_stage(path, Report())
    cache = StageCache(stage)
    return [load_scene(path, frame=f, stage=stage, cache=cache, **kw) for f in frames], cache


def cached(cache, kind):
    """The paths of the prims whose `kind` ("light", "camera", "walk") the cache keeps."""
    return {key[1] for key in cache.results if key[0] == kind}


def assert_same(batched, single):
    assert scene_differences(batched.scene, single.scene) == []
    assert batched.warnings == single.warnings


def test_animated_stage_frames_match_fresh_conversions(tmp_path):
    path = write_animated(tmp_path)
    frames = [1, 2, 3, 2, 1.5]
    converted, cache = batch(path, frames)
    for f, conv in zip(frames, converted):
        assert_same(conv, alone(path, f))
    # the static untextured material is reused; the animated one, the one reading an animated input
    # outside itself and the textured one are converted every frame; the static floor's triangles are
    # reused, the wave (moving points, a subdivision level that follows the camera) is converted again
    assert {key for key in cache.results if key[0] == "material"} == {("material", "/Looks/Still")}
    assert [key for key in cache.results if key[0] == "mesh"] == [("mesh", "/World/Floor", "st", False, None)]
    assert "UsdPreviewSurface input clearcoat is not supported (ignored): /Looks/Still (1 material)" in \
        converted[-1].warnings


def test_the_animated_parts_do_change_between_frames(tmp_path):
    """What the test above compares really moves, so a cache that froze it would fail there."""
    path = write_animated(tmp_path)
    (first, last), _ = batch(path, [1, 3])
    a, b = first.scene, last.scene
    names = list(a.materials.names)
    for look in ("/Looks/Anim", "/Looks/Linked"):
        assert not np.array_equal(a.materials.diffuse[names.index(look)], b.materials.diffuse[names.index(look)])
    still = names.index("/Looks/Still")
    assert np.array_equal(a.materials.diffuse[still], b.materials.diffuse[still])
    assert not np.array_equal(a.lights.radiance, b.lights.radiance)
    assert not np.array_equal(a.camera.eye, b.camera.eye)
    assert not np.array_equal(a.meshes.prototypes[0].points, b.meshes.prototypes[0].points)
    # the static subdivision surface's default level follows the camera (it comes nearer)
    cushion = a.meshes.names.index("/World/Cushion")
    assert len(a.meshes.prototypes[a.meshes.prototype[cushion]].triangles) < \
        len(b.meshes.prototypes[b.meshes.prototype[cushion]].triangles)


def test_orbit_frames_match_fresh_conversions():
    frames = [1, 2, 12, 24]
    converted, cache = batch(ORBIT, frames)
    for f, conv in zip(frames, converted):
        assert_same(conv, alone(ORBIT, f))
    assert sum(key[0] == "material" for key in cache.results) == 4   # the demo's materials are static
    # the orbiting camera's transform is read every frame, its lens once; the animated key light every frame
    assert cached(cache, "camera") == set() and cached(cache, "lens") == {"/Camera"}
    assert cached(cache, "light") == {"/Lights/Sky", "/Lights/Sun"}
    assert [key for key in cache.results if key[0] == "mesh"] == [("mesh", "/World/Floor", "st", False, None)]


def test_a_texture_rewritten_between_frames_is_read_again(tmp_path):
    path = write_animated(tmp_path)
    stage = open_stage(path, Report())
    cache = StageCache(stage)
    before = load_scene(path, frame=1, stage=stage, cache=cache).scene.textures
    red = np.zeros((4, 4, 3), dtype=np.uint8)
    red[..., 0] = 200
    write_display(tmp_path / "tex.png", red)
    st = os.stat(tmp_path / "tex.png")
    os.utime(tmp_path / "tex.png", ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    after = load_scene(path, frame=1, stage=stage, cache=cache)
    assert scene_differences(after.scene, alone(path, 1).scene) == []
    assert not np.array_equal(before.pixels[0], after.scene.textures.pixels[0])


def test_a_cache_of_another_stage_is_refused(tmp_path):
    path = write_animated(tmp_path)
    cache = StageCache(open_stage(path, Report()))
    try:
        load_scene(path, frame=1, stage=open_stage(path, Report()), cache=cache)
    except ValueError as exc:
        assert "another stage" in str(exc)
    else:
        raise AssertionError("a cache of another stage was used")


def test_a_dome_image_is_read_once_and_its_warnings_come_every_frame(tmp_path):
    import OpenImageIO as oiio
    sky = np.full((4, 8, 3), 0.5, dtype=np.float32)
    sky[1, 2, 0] = np.nan
    out = oiio.ImageOutput.create(str(tmp_path / "sky.exr"))
    assert out.open(str(tmp_path / "sky.exr"), oiio.ImageSpec(8, 4, 3, oiio.FLOAT)) and out.write_image(sky)
    assert out.close()
    path = tmp_path / "dome.usda"
    path.write_text(write_animated(tmp_path).read_text() + '''
def DomeLight "Sky"
{
    asset inputs:texture:file = @./sky.exr@
    float inputs:intensity.timeSamples = {1: 1, 3: 2}
}
''')
    converted, cache = batch(path, [1, 2, 3])
    for f, conv in zip([1, 2, 3], converted):
        assert_same(conv, alone(path, f))
        assert any("NaN or infinite texels" in w for w in conv.warnings)
    assert sorted(key[0] for key in cache.files) == [("dome", "/Sky"), ("texture", "auto")]   # one read each


def test_what_moves_through_an_ancestor_is_read_every_frame(tmp_path):
    """Shapes, lights and a camera whose own attributes are static but whose parent is animated are
    converted again each frame; under a prim that resets the transform stack, and in a static subtree,
    they are kept. Every frame equals a fresh conversion, through either camera."""
    path = write_stage(tmp_path, "rigged.usda", RIGGED)
    frames = [1, 2, 3, 2]
    for camera in ("/Rig/Arm/Cam", "/Still/StillCam"):
        converted, cache = batch(path, frames, camera=camera)
        for f, conv in zip(frames, converted):
            assert_same(conv, alone(path, f, camera=camera))
        assert cached(cache, "light") == {"/Rig/Anchor/Sun", "/Still/Disk", "/Sky"}
        still_camera = {"/Still/StillCam"} if camera == "/Still/StillCam" else set()
        assert set(cache.worlds) == {"/Rig/Anchor/Pinned", "/Rig/Anchor/Sun", "/Still/Box", "/Still/Disk",
                                     "/Sky", "/Blink", "/Tiles"} | still_camera
        assert cached(cache, "camera") == still_camera
        assert cached(cache, "lens") == still_camera   # the rig's camera has an animated focal length
    assert "light inputs:diffuse is not supported (ignored): /Still/Disk (1 light)" in converted[-1].warnings
    assert "GeomSubset indices out of range (ignored): /Tiles/Fixed (1 subset)" in converted[-1].warnings
    assert {key[1] for key in cache.results if key[0] == "subset faces"} == {"/Tiles/Fixed"}
    assert any("negative camera fStop" in w for w in converted[-1].warnings)


def test_the_rig_does_move_between_frames(tmp_path):
    """What the test above compares really changes, so a cache that kept it would fail there; what it
    keeps does not."""
    path = write_stage(tmp_path, "rigged.usda", RIGGED)
    (first, last), _ = batch(path, [1, 3], camera="/Rig/Arm/Cam")
    a, b = first.scene, last.scene
    ball, pinned = a.shapes.names.index("/Rig/Arm/Ball"), a.shapes.names.index("/Rig/Anchor/Pinned")
    assert not np.array_equal(a.shapes.xform[ball], b.shapes.xform[ball])
    assert np.array_equal(a.shapes.xform[pinned], b.shapes.xform[pinned])
    for light in ("/Rig/Arm/Lamp", "/Rig/Arm/Panel"):
        k = a.lights.names.index(light)
        assert not np.array_equal(a.lights.position[k], b.lights.position[k])
    k = a.lights.names.index("/Rig/Arm/Panel")
    assert not np.array_equal(a.lights.u_axis[k], b.lights.u_axis[k])
    assert not np.array_equal(a.camera.eye, b.camera.eye)
    assert not np.array_equal(a.camera.forward, b.camera.forward)
    assert a.camera.focal_length != b.camera.focal_length
    tiles = a.meshes.prototypes[a.meshes.prototype[a.meshes.names.index("/Tiles")]]
    moved = b.meshes.prototypes[b.meshes.prototype[b.meshes.names.index("/Tiles")]]
    assert not np.array_equal(tiles.material, moved.material)   # the subset's animated indices


def test_a_walk_with_animated_visibility_is_made_every_frame(tmp_path):
    path = write_stage(tmp_path, "rigged.usda", RIGGED)
    converted, cache = batch(path, [1, 2, 3])
    assert ["/Blink" in conv.scene.shapes.names for conv in converted] == [True, False, True]
    assert cached(cache, "walk") == set()
    _, cache = batch(write_animated(tmp_path), [1, 2])
    assert cached(cache, "walk") == {"/"}


def test_a_conversion_at_default_uses_no_cache(tmp_path):
    """One time sample beside a different default value is constant over the time codes (so the frames
    keep it) but not at Default: converted there, after frames and before them, it is fresh."""
    path = write_stage(tmp_path, "one_sample.usda", ONE_SAMPLE)
    converted, cache = batch(path, [2, None, 3, None])
    for f, conv in zip([2, None, 3, None], converted):
        assert_same(conv, alone(path, f))
    assert converted[0].scene.lights.radiance[0][0] == 20 and converted[1].scene.lights.radiance[0][0] == 10
    assert cached(cache, "light") == {"/Lamp"} and set(cache.worlds) >= {"/Ball", "/Lamp", "/Camera"}


def test_the_batch_bounds_follow_the_moving_prims(tmp_path):
    """One BBoxCache moved from frame to frame gives each frame's fresh bounds, which do change."""
    from pxr import Usd

    from usd_io.convert import world_bounds
    path = write_stage(tmp_path, "rigged.usda", RIGGED)
    stage = open_stage(path, Report())
    cache = StageCache(stage)
    seen = set()
    for f in (1, 2, 3, 2, 1):
        kept, fresh = world_bounds(stage, Usd.TimeCode(f), cache), world_bounds(stage, Usd.TimeCode(f))
        assert (kept.GetMin(), kept.GetMax()) == (fresh.GetMin(), fresh.GetMax())
        seen.add((tuple(kept.GetMin()), tuple(kept.GetMax())))
    assert len(seen) == 3


def test_an_animated_disable_depth_of_field_is_read_every_frame(tmp_path):
    """The camera is static, but the RenderSettings prim turning its depth of field off is animated."""
    path = write_stage(tmp_path, "dof.usda", '''#usda 1.0
(
    startTimeCode = 1
    endTimeCode = 3
)
def Camera "Camera"
{
    float fStop = 2.8
    float focusDistance = 5
}
def Sphere "Ball"
{
}
def Scope "Render"
{
    def RenderSettings "Settings"
    {
        uniform bool disableDepthOfField.timeSamples = {1: 0, 3: 1}
    }
}
''')
    converted, cache = batch(path, [1, 3, 1])
    for f, conv in zip([1, 3, 1], converted):
        assert_same(conv, alone(path, f))
    assert [conv.scene.camera.f_stop > 0 for conv in converted] == [True, False, True]
    assert cached(cache, "camera") == cached(cache, "lens") == set()
