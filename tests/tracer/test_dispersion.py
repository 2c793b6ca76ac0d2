"""Dispersion (tracer.dispersion, the kernel's spectral split) against closed-form answers:
POV-Ray's per-band iors, Snell's law through a prism per band, band colours that sum to white,
no energy gained, and an image that does not change when nothing disperses."""

import math
import struct

import numpy as np
import pytest

from tracer import dispersion as disp
from tracer import kernel
from tracer.pack import MAX_MEDIA
from tracer.raystack import R_COLS
from tracer import scene as S
from tracer.builder import SceneBuilder, look_at_camera, rotate
from tracer.dispersion import band_exponents, band_iors, band_weights, kernel_dispersion
from tracer.effects import analyse
from tracer.kernel import (C_ENERGY_GAIN, KIND_TRANSMIT, L_D, L_ETA, L_G, L_KIND, L_NMED, L_PARENT, L_W, L_WAVE,
                           new_ray_stack, trace_ray)
from tracer.pack import camera_media, pack
from tracer.render import render

from dispersion_scenes import HALF_DEVIATION, IOR, prism_scene  # noqa: I001  (tests/tracer)

def _pov_band_ior(ior: float, dispersion: float, band: int, bands: int) -> float:
    """POV-Ray 3.7 `SpectralBand(band, bands).GetDispersionIOR(1/ior, 1/dispersion)` (entering glass
    from air: the relative index outside/inside), written out as the C++ does it: the wavelength is
    a float member, the rest double."""
    wavelength = 380.0 + (730.0 - 380.0) * ((float(band) + 0.5) / float(bands))
    wavelength = struct.unpack("f", struct.pack("f", wavelength))[0]
    return (1.0 / ior) * math.pow(1.0 / dispersion, -(wavelength - 555.0) / 350.0)


# -- the bands -----------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [2, 3, 7, 8, 16, 64])
def test_band_weights_sum_to_white_and_are_non_negative(n):
    w = band_weights(n)
    assert w.shape == (n, 3)
    assert np.all(w >= 0.0)
    np.testing.assert_allclose(w.sum(axis=0), [1.0, 1.0, 1.0], rtol=0, atol=1e-14)


def test_band_colours_run_from_violet_to_red():
    w = band_weights(8)
    assert np.argmax(w[:, 2]) < np.argmax(w[:, 1]) < np.argmax(w[:, 0])   # blue, then green, then red peaks
    assert w[0, 2] > w[0, 1] and w[-1, 0] > 10 * max(w[-1, 1], w[-1, 2])


def test_band_xyz_integrates_the_cie_1931_observer():
    """The bands' XYZ together are the colour matching functions integrated over 380-730 nm."""
    import numba  # noqa: F401
    import colour
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    wl = np.asarray(cmfs.wavelengths)
    inside = (wl >= 380) & (wl <= 730)
    expected = np.trapezoid(np.asarray(cmfs.values)[inside], wl[inside], axis=0)
    np.testing.assert_allclose(disp.band_xyz(8).sum(axis=0), expected, rtol=1e-4)


@pytest.mark.parametrize("n", [2, 7, 8, 13])
@pytest.mark.parametrize("ior,dispersion", [(1.5, 1.05), (2.4, 1.2), (1.33, 0.97)])
def test_band_iors_are_povrays(n, ior, dispersion):
    ours = band_iors(ior, dispersion, n)
    pov = np.array([_pov_band_ior(ior, dispersion, k, n) for k in range(n)])
    np.testing.assert_allclose(1.0 / ours, pov, rtol=2e-16 * 8, atol=0)


def test_band_iors_closed_form():
    """n_k = I D^(-(lambda_k - 555)/350), lambda_k = 380 + 350 (k + 1/2)/N: violet first, the middle of the
    range at the nominal index, violet/red over the full range = D."""
    n = band_iors(1.5, 1.05, 8)
    lam = 380 + 350 * (np.arange(8) + 0.5) / 8        # exact in float32 for N = 8
    np.testing.assert_allclose(n, 1.5 * 1.05 ** (-(lam - 555) / 350), rtol=1e-15)
    assert np.all(np.diff(n) < 0)
    assert n[0] / n[-1] == pytest.approx(1.05 ** (7 / 8), rel=1e-14)   # band centres span 7/8 of the range
    np.testing.assert_allclose(np.sqrt(n * n[::-1]), 1.5, rtol=1e-15)  # symmetric about 555 nm


# -- the kernel ----------------------------------------------------------------------------------

def _snell(d, normal, eta_i_over_t):
    """Refracted unit direction for unit d through a surface with unit normal (either side)."""
    d = np.asarray(d, float)
    nn = np.asarray(normal, float)
    if nn @ d > 0:
        nn = -nn
    c1 = -nn @ d
    k = 1 - eta_i_over_t ** 2 * (1 - c1 * c1)
    assert k > 0, "total internal reflection"
    return eta_i_over_t * d + (eta_i_over_t * c1 - math.sqrt(k)) * nn


def _face_normals():
    """World outward normals of the prism's two faces a ray along -Z crosses (entry, exit)."""
    r = rotate((0, 1, 0), -HALF_DEVIATION)[:3, :3]
    entry = r @ np.array([-0.5, 0.0, math.sqrt(3) / 2])    # apex-to-(+z) face
    exit_ = r @ np.array([-0.5, 0.0, -math.sqrt(3) / 2])   # apex-to-(-z) face
    return entry, exit_


@pytest.mark.parametrize("tilt", [0.0, 2.0, -2.0])
def test_each_band_leaves_the_prism_along_snells_law(tilt):
    """A white ray through the prism: band k enters and leaves with index n_k; its exit direction is
    the analytic two-fold Snell refraction, violet deviated most, red least."""
    scene = prism_scene()
    P = pack(scene)
    spectral = kernel_dispersion(scene, P)
    d = rotate((0, 1, 0), tilt)[:3, :3] @ np.array([0.0, -0.05, -1.0])
    d /= np.linalg.norm(d)
    _, log, counters = trace_ray(P, (-0.3, 0.1, 8.0), d, 5, spectral=spectral)
    assert counters[C_ENERGY_GAIN] == 0
    iors = band_iors(IOR, 1.06, 8)
    entry, exit_ = _face_normals()
    np.testing.assert_allclose(log[0, L_G:L_G + 3], entry, atol=1e-12)   # enters the apex-to-(+z) face
    first = np.flatnonzero((log[:, L_PARENT] == 0) & (log[:, L_KIND] == KIND_TRANSMIT))
    assert sorted(log[first, L_WAVE].astype(int)) == list(range(8))        # one child per band
    angles = []
    for k in (0, 3, 7):
        row = first[log[first, L_WAVE] == k][0]
        inside = _snell(d, entry, 1.0 / iors[k])
        np.testing.assert_allclose(log[row, L_D:L_D + 3], inside, atol=1e-13)
        out_rows = np.flatnonzero((log[:, L_PARENT] == row) & (log[:, L_KIND] == KIND_TRANSMIT))
        assert len(out_rows) == 1
        out = out_rows[0]
        assert log[out, L_WAVE] == k and log[out, L_NMED] == 0
        assert log[row, L_ETA] == pytest.approx(1.0 / iors[k], rel=1e-15)   # glass -> air in band k
        expected = _snell(inside, exit_, iors[k])
        np.testing.assert_allclose(log[out, L_D:L_D + 3], expected, atol=1e-13)
        angles.append(math.degrees(math.atan2(expected[0], -expected[2])))
    assert angles[0] > angles[1] > angles[2]   # violet bends most
    assert angles[0] - angles[2] > 1.0


def test_only_white_rays_split_and_bands_are_kept():
    scene = prism_scene()
    P = pack(scene)
    _, log, _ = trace_ray(P, (0.0, 0.1, 8.0), (0.0, 0.0, -1.0), 8, spectral=kernel_dispersion(scene, P))
    parent = log[:, L_PARENT].astype(int)
    wave = log[:, L_WAVE].astype(int)
    for i in range(1, len(log)):
        if wave[parent[i]] >= 0:
            assert wave[i] == wave[parent[i]]          # a band ray's children keep its band
    split_parents = {parent[i] for i in range(1, len(log)) if wave[i] >= 0 and wave[parent[i]] < 0}
    assert split_parents == {0}                        # only the camera ray, white, splits


def test_children_never_outweigh_their_parent():
    scene = prism_scene()
    P = pack(scene)
    spectral = kernel_dispersion(scene, P)
    for x in np.linspace(-0.4, 0.4, 9):
        _, log, counters = trace_ray(P, (x, 0.05, 8.0), (0.0, 0.0, -1.0), 6, spectral=spectral)
        assert counters[C_ENERGY_GAIN] == 0
        parent = log[:, L_PARENT].astype(int)
        for p in set(parent[1:]):
            kids = log[1:][parent[1:] == p]
            assert np.all(kids[:, L_W:L_W + 3].sum(axis=0) <= log[p, L_W:L_W + 3] * (1 + 1e-12))


def test_no_energy_gained_in_the_image():
    """No lights: every pixel is the lamps' emission times path weights <= 1 (each band's share
    c_k <= 1, Fresnel-weighted), so nothing exceeds the emission."""
    scene = prism_scene(size=(64, 48), light=False, emission=2.0)
    result = render(scene)
    assert result.effects.dispersion
    assert result.stats.energy_gain == 0 and result.stats.nonfinite_samples == 0
    assert result.image.max() <= 2.0 * (1 + 1e-12)
    assert result.image.max() > 0.5                   # the lamps are seen through the prism


def test_dispersion_one_is_the_non_dispersive_kernel_exactly():
    """D = 1: the scene does not call for dispersion (the kernel runs without it), and the kernel with
    a neutral spectral argument (every D = 1: nothing splits) gives the very same pixels."""
    scene = prism_scene(dispersion=1.0, size=(40, 30))
    assert not analyse(scene).dispersion
    P = pack(scene)
    assert kernel_dispersion(scene, P) is None
    neutral = kernel_dispersion(scene, P, force=True)
    assert neutral is not None and np.all(neutral.m_disp == 1.0)
    forced = analyse(scene, force_all=True)
    assert forced.dispersion
    images = [render(scene).image, render(scene, effects=forced).image]
    assert images[0].max() > 0.1
    assert np.array_equal(images[0], images[1])
    assert np.array_equal(render(scene).image, images[0])


def test_an_imperceptible_dispersion_keeps_white_white():
    """D = 1 + 1e-9 splits every glass ray into 8 bands that go (almost) the same way: with weights
    summing to (1, 1, 1) the image is the non-dispersive one to rounding."""
    base = render(prism_scene(dispersion=1.0, size=(40, 30))).image
    split = render(prism_scene(dispersion=1.0 + 1e-9, size=(40, 30)))
    assert split.effects.dispersion and split.stats.secondary_rays > 0
    np.testing.assert_allclose(split.image, base, atol=1e-7)


def test_a_narrow_slit_becomes_one_line_per_band():
    """Through the prism the slit is imaged once per band, at a different column each (a Whitted tracer
    samples 8 wavelengths): the row through the slit has 8 separate saturated lines, violet leftmost,
    each of its band's colour c_k times the lamp's emission and the two faces' Fresnel transmission."""
    scene = prism_scene(size=(320, 240))
    row = render(scene).image[100]     # through the slit's image
    lit = row.max(axis=1) > 0.004
    edges = np.diff(np.concatenate([[0], lit.astype(int), [0]]))
    runs = list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))
    colours = [row[a:b].max(axis=0) for a, b in runs]
    lines = [c for c in colours if c.min() < 0.1 * c.max()]        # saturated: one band each
    assert len(lines) == 8
    w = band_weights(8)
    for k, c in enumerate(lines):
        share = c / c.max()
        np.testing.assert_allclose(share, w[k] / w[k].max(), atol=0.02)   # band k's colour
        assert 0.8 * 1.5 < c.max() / w[k].max() <= 1.5                    # emission x (1 - F)^2


# -- the stack and the scene data ----------------------------------------------------------------

@pytest.mark.parametrize("depth,n", [(0, 2), (5, 8), (12, 64)])
def test_ray_stack_holds_a_split(depth, n):
    """A path splits at most once: depth + n + 2 entries suffice (one sibling per level, n at the split)."""
    rays, scratch, _, _ = new_ray_stack(depth, n)
    assert rays.shape[0] >= depth + n + 2
    assert rays.shape[1] == R_COLS and scratch.shape == (6, MAX_MEDIA)


def test_deep_trees_inside_the_prism_stay_finite():
    scene = prism_scene(size=(24, 18), depth=12, n=16)
    result = render(scene)
    assert result.stats.nonfinite_samples == 0 and result.stats.energy_gain == 0
    assert result.stats.bad_rays == 0 and np.all(np.isfinite(result.image))


@pytest.mark.parametrize("bad", [0.0, -1.05, float("nan"), float("inf")])
def test_materials_reject_a_bad_dispersion(bad):
    b = SceneBuilder()
    b.material("/Looks/Ok")
    b.material("/Looks/Bad", dispersion=bad)
    with pytest.raises(S.SceneError, match=r"material /Looks/Bad: dispersion must be a finite number > 0"):
        b.build(look_at_camera((0, 0, 5), (0, 0, 0)))


def test_materials_default_to_no_dispersion():
    m = S.Materials(np.zeros((2, 3)), np.zeros((2, 3)), [False, False], [0, 0], [0.5, 0.5], [1, 1], [1.5, 1.5],
                    np.zeros((2, 3)), ("a", "b"))
    assert m.dispersion.tolist() == [1.0, 1.0] and not m.dispersion.flags.writeable


@pytest.mark.parametrize("n", [0, 1, 65])
def test_settings_reject_bad_spectral_samples(n):
    with pytest.raises(S.SceneError, match="spectral_samples must be in"):
        S.Settings(spectral_samples=n)


def test_effects_name_dispersion():
    on = analyse(prism_scene())
    assert on.dispersion and "dispersion" in on.active
    off = analyse(prism_scene(depth=0))
    assert not off.dispersion and ("dispersion", "--max-depth 0") in off.skipped
    assert band_exponents(8)[0] == pytest.approx(0.4375)
