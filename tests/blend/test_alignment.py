"""The invariant metric (Kovar et al. 2002): invariance, its closed-form minimum, its slope."""
import numpy as np
from hypothesis import given, settings, strategies as st

from humo.blend.alignment import apply_planar, centre, distance_matrix, paired_distance, paired_distance_slope, point_clouds
from helpers import random_configurations


@settings(max_examples=25, deadline=None)
@given(theta=st.floats(-np.pi, np.pi), tx=st.floats(-3, 3), ty=st.floats(-3, 3), seed=st.integers(0, 1000))
def test_vertical_rotation_and_floor_translation_leave_distances_unchanged(model, theta, tx, ty, seed):
    rng = np.random.default_rng(seed)
    A = random_configurations(model, rng, 6, spread=0.5)
    B = random_configurations(model, rng, 9, spread=0.5)
    D = distance_matrix(centre(point_clouds(model, A)), centre(point_clouds(model, B)))
    Bm = apply_planar(B, np.full(len(B), theta), np.tile([tx, ty], (len(B), 1)))
    Dm = distance_matrix(centre(point_clouds(model, A)), centre(point_clouds(model, Bm)))
    assert np.allclose(D, Dm, atol=1e-10)
    # and a posture is at distance 0 from any such move of itself
    d, th, t = paired_distance(centre(point_clouds(model, B)), centre(point_clouds(model, Bm)))
    assert np.all(d < 1e-12)
    assert np.allclose(np.angle(np.exp(1j * (th + theta))), 0.0, atol=1e-6)


def test_closed_form_minimum_beats_a_grid_of_angles(model, rng):
    A = random_configurations(model, rng, 1, spread=0.6)
    B = random_configurations(model, rng, 1, spread=0.6)
    a, b = point_clouds(model, A)[0], point_clouds(model, B)[0]
    best = np.inf
    for th in np.linspace(-np.pi, np.pi, 3601):
        c, s = np.cos(th), np.sin(th)
        bb = b.copy()
        bb[:, :2] = b[:, :2] @ np.array([[c, s], [-s, c]])
        bb[:, :2] += a[:, :2].mean(0) - bb[:, :2].mean(0)   # optimal translation: match centroids
        best = min(best, ((a - bb) ** 2).sum(1).mean())
    d = distance_matrix(centre(a[None]), centre(b[None]))[0, 0]
    assert d <= best + 1e-9 and d > best - 1e-4


def test_slope_matches_finite_differences(model, rng):
    A = random_configurations(model, rng, 5, spread=0.5)
    B = point_clouds(model, random_configurations(model, rng, 5, spread=0.5))
    dB = point_clouds(model, random_configurations(model, rng, 5, spread=0.5)) - B
    a = centre(point_clouds(model, A))
    d, dd = paired_distance_slope(a, B, dB)
    h = 1e-6
    dp, _ = paired_distance_slope(a, B + h * dB, dB)
    dm, _ = paired_distance_slope(a, B - h * dB, dB)
    assert np.allclose(d, paired_distance(a, centre(B))[0])
    assert np.allclose(dd, (dp - dm) / (2 * h), rtol=1e-5, atol=1e-9)
