"""The constrained time warp: constraints by construction, analytic Jacobian, recovery of a
known warp of a real clip."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from humo.blend.alignment import centre, point_clouds
from humo.blend.warp import fit_warp, slope_bounds, warp_of


@settings(max_examples=200, deadline=None)
@given(n=st.integers(3, 60), a=st.floats(0, 500), mean=st.floats(0.05, 20.0),
       scale=st.floats(0.0, 30.0), seed=st.integers(0, 10_000))
def test_every_parameter_gives_a_valid_warp(n, a, mean, scale, seed):
    b = a + mean * (n - 1)
    lo, hi = slope_bounds(a, b, n)
    u = np.random.default_rng(seed).normal(size=n - 2) * scale
    f, _ = warp_of(u, a, b, lo, hi)
    steps = np.diff(f)
    assert f[0] == a and f[-1] == b                      # boundary
    assert np.all(steps >= 0)                            # monotone
    tol = 1e-9 * max(1.0, b)
    assert steps.min() >= lo - tol and steps.max() <= hi + tol   # slope


def test_zero_parameters_are_the_uniform_warp():
    f, _ = warp_of(np.zeros(8), 10.0, 46.0, *slope_bounds(10.0, 46.0, 10))
    assert np.allclose(f, np.linspace(10, 46, 10))


@pytest.mark.parametrize("scale", [0.3, 2.0, 8.0])
def test_jacobian_matches_finite_differences(scale):
    rng = np.random.default_rng(3)
    n, a, b = 25, 5.0, 5.0 + 24 * 4.2
    lo, hi = slope_bounds(a, b, n)
    u = rng.normal(size=n - 2) * scale
    _, J = warp_of(u, a, b, lo, hi, jacobian=True)
    h = 1e-6
    Jn = np.stack([(warp_of(u + h * e, a, b, lo, hi)[0] - warp_of(u - h * e, a, b, lo, hi)[0]) / (2 * h)
                   for e in np.eye(n - 2)], axis=1)
    assert np.abs(J - Jn).max() < 1e-6


@pytest.mark.realdata
def test_a_known_warp_of_a_real_clip_is_recovered(model, cmu_db):
    clip = cmu_db.clips[cmu_db.clip_index("02_06")]
    a, b, n = 800, 1040, 30
    lo, hi = slope_bounds(a, b, n)
    # A smooth, non-uniform warp inside the slope bounds: slow, then fast, then slow.
    x = np.linspace(0, 1, n - 1)
    steps = (b - a) / (n - 1) * (1.0 + 0.15 * np.cos(2 * np.pi * x))
    steps *= (b - a) / steps.sum()
    assert steps.min() >= lo and steps.max() <= hi
    f_true = a + np.concatenate([[0.0], np.cumsum(steps)])
    i0 = np.floor(f_true).astype(int)
    w = (f_true - i0)[:, None]
    nodes = (1 - w) * clip.q[i0] + w * clip.q[np.minimum(i0 + 1, len(clip.q) - 1)]
    M = centre(point_clouds(model, nodes))
    P = point_clouds(model, clip.q[a:b + 1])
    fit = fit_warp(M, P, a, a, b)
    uniform = np.linspace(a, b, n)
    err = np.abs(fit.f - f_true)
    assert np.median(err) < 0.05                         # frames at 120 Hz
    assert err.max() < 0.4 * np.abs(uniform - f_true).max()   # (where the actor pauses, frames look alike)
    assert fit.rms.max() < 0.01                          # [m]
    steps_fit = np.diff(fit.f)
    assert steps_fit.min() >= lo - 1e-9 and steps_fit.max() <= hi + 1e-9 and fit.f[0] == a and fit.f[-1] == b


@pytest.mark.realdata
def test_the_band_bound_is_below_every_warp_and_near_the_fit(model, cmu_db):
    # Nodes from one stretch of 02_06, the segment another: the band bound must lie under the
    # energy of any valid warp (the fitted one and random ones), since the search prunes by it.
    from humo.blend.alignment import distance_matrix, paired_distance_slope
    from humo.blend.warp import energy_lower_bound, node_bands

    clip = cmu_db.clips[cmu_db.clip_index("02_06")]
    n = 25
    M = centre(point_clouds(model, clip.q[np.linspace(600, 900, n).round().astype(int)]))
    a, b = 620, 980
    P = point_clouds(model, clip.q[a:b + 1])
    D = distance_matrix(M, centre(P))
    lb = energy_lower_bound(D, a, a, b)
    fit = fit_warp(M, P, a, a, b)
    assert lb <= fit.energy + 1e-9
    lo, hi = slope_bounds(a, b, n)
    rng = np.random.default_rng(0)
    for _ in range(20):
        f, _ = warp_of(rng.normal(size=n - 2) * 3, a, b, lo, hi)
        i0 = np.minimum(np.floor(f - a).astype(int), len(P) - 2)
        w = (f - a - i0)[:, None, None]
        d, _ = paired_distance_slope(M, (1 - w) * P[i0] + w * P[i0 + 1], np.zeros((n,) + P.shape[1:]))
        assert d.sum() >= lb - 1e-9                                         # any valid warp is above it
        band_lo, band_hi = node_bands(a, b, n)
        assert np.all(f >= band_lo - 1e-6) and np.all(f <= band_hi + 1e-6)   # warps stay in their bands
    assert lb > 0.5 * fit.energy                                            # and it is not vacuous
