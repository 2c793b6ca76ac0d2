"""The Blinn highlight `tracer.shade.blinn`, against a 50-digit mpmath (N.H)^n."""

import mpmath
import numpy as np
import pytest

from tracer.material_terms import MAX_HIGHLIGHT_EXPONENT
from tracer.shade import blinn


def _reference(n, h, n_exp):
    """(N . h/|h|)^n_exp in 50 digits, or 0 where N.h <= 0."""
    with mpmath.workdps(50):
        nh = sum(mpmath.mpf(float(a)) * mpmath.mpf(float(b)) for a, b in zip(n, h))
        if nh <= 0:
            return mpmath.mpf(0)
        hh = sum(mpmath.mpf(float(b)) ** 2 for b in h)
        return (nh / mpmath.sqrt(hh)) ** mpmath.mpf(n_exp)


@pytest.mark.parametrize("n_exp", [1.0, 2.0, 30.0, 97.5, 1000.0, MAX_HIGHLIGHT_EXPONENT])
def test_blinn_is_pow_of_the_normalised_half_vector(n_exp):
    """Within 4 n ulps (relative) of the exact value: the exponent scales log2's rounding, as it
    does pow's; at n = 1e4 that is 1e-11, far below what a colour can show."""
    rng = np.random.default_rng(int(n_exp))
    normals = rng.normal(size=(400, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    # half vectors l + v: unnormalised, lengths 0 to 2, mostly near the normal where the highlight is
    halves = (normals + rng.normal(scale=0.3, size=normals.shape)) * rng.uniform(0.01, 2.0, size=(400, 1))
    worst = 0.0
    for n, h in zip(normals, halves):
        got = blinn(*n, *h, n_exp)
        want = _reference(n, h, n_exp)
        if want == 0:
            assert got == 0.0
        elif want > 1e-300:
            worst = max(worst, float(abs(mpmath.mpf(got) - want) / want))
    assert worst <= 4.0 * n_exp * 2.0 ** -52


def test_blinn_is_zero_facing_away_and_one_on_the_normal():
    assert blinn(0.0, 0.0, 1.0, 0.3, 0.2, -0.5, 30.0) == 0.0          # N.h < 0
    assert blinn(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 30.0) == 0.0           # N.h = 0 (grazing half vector)
    assert blinn(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 30.0) == 0.0           # l = -v: no half vector, no NaN
    assert blinn(0.0, 0.0, 1.0, 0.0, 0.0, 1.7, MAX_HIGHLIGHT_EXPONENT) == 1.0
    assert blinn(0.0, 0.0, 1.0, 1.0, 0.0, 1e-6, 1000.0) == 0.0        # underflows to 0, not NaN
    assert blinn(0.0, 0.0, 1.0, 1e-200, 0.0, 1e-200, 2.0) == 0.0     # h.h underflows: 0 / 0 is not NaN
    assert blinn(0.0, 0.0, 1.0, 1e-100, 0.0, 1e-100, 2.0) == pytest.approx(0.5)
