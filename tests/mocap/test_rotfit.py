"""Rotation fitting: closed forms and block ascent against brute force and known answers."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from humo.mocap import rotfit
from humo.model.rotations import rotation_angle

angles = st.floats(-3.0, 3.0)


@given(a=angles, axis=st.integers(0, 2))
def test_best_angle_recovers_a_rotation(a, axis):
    R = rotfit.elementary(axis, np.array(a))
    assert abs(np.angle(np.exp(1j * (rotfit.best_angle(R, axis) - a)))) < 1e-9


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), axis=st.integers(0, 2))
def test_best_angle_is_the_maximum(seed, axis):
    """Against a fine grid search over the angle, for an arbitrary (weighted) matrix."""
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(3, 3))
    a = rotfit.best_angle(M, axis)
    grid = np.linspace(-np.pi, np.pi, 20001)
    score = np.trace(np.swapaxes(rotfit.elementary(axis, grid), 1, 2) @ M, axis1=1, axis2=2)
    best = np.trace(rotfit.elementary(axis, np.array(a)).T @ M)
    assert best >= score.max() - 1e-6


@settings(max_examples=40, deadline=None)
@given(a=angles, b=angles, pair=st.sampled_from([(2, 0), (2, 1), (1, 0)]))
def test_two_axes_exact_when_reachable(a, b, pair):
    outer, inner = pair
    R = rotfit.elementary(outer, np.array([a])) @ rotfit.elementary(inner, np.array([b]))
    fa, fb = rotfit.fit_two_axes(R, outer, inner)
    R2 = rotfit.elementary(outer, fa) @ rotfit.elementary(inner, fb)
    assert rotation_angle(R, R2)[0] < 1e-7


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31))
def test_two_axes_beats_a_grid(seed):
    rng = np.random.default_rng(seed)
    R = Rotation.random(random_state=seed).as_matrix()[None]
    W = np.eye(3) + 4 * np.outer(*(2 * [rng.normal(size=3) / 2]))
    M = R @ W
    fa, fb = rotfit.fit_two_axes(M, 2, 0, sweeps=200)
    g = np.linspace(-np.pi, np.pi, 181)
    A, B = np.meshgrid(g, g, indexing="ij")
    RR = rotfit.elementary(2, A.ravel()) @ rotfit.elementary(0, B.ravel())
    scores = np.trace(np.swapaxes(RR, 1, 2) @ M[0], axis1=1, axis2=2)
    mine = np.trace((rotfit.elementary(2, fa) @ rotfit.elementary(0, fb))[0].T @ M[0])
    assert mine >= scores.max() - 1e-3


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31))
def test_minimal_rotation_and_triad(seed):
    rng = np.random.default_rng(seed)
    u, v, h = rng.normal(size=(3, 3))
    R = rotfit.minimal_rotation(u, v)
    np.testing.assert_allclose(R @ (u / np.linalg.norm(u)), v / np.linalg.norm(v), atol=1e-9)
    # the angle is the angle between the vectors: nothing smaller does it
    cos = u @ v / np.linalg.norm(u) / np.linalg.norm(v)
    assert abs(rotation_angle(R, np.eye(3)) - np.arccos(np.clip(cos, -1, 1))) < 1e-7
    Q = Rotation.random(random_state=seed).as_matrix()
    T = rotfit.triad(u, h, Q @ u, Q @ h)
    np.testing.assert_allclose(T, Q, atol=1e-9)
    np.testing.assert_allclose(rotfit.minimal_rotation(u, -u) @ u, -u, atol=1e-9)


def test_wrap_and_violation():
    lo, hi = np.radians(-180.0), 0.0
    a = rotfit.wrap_to_interval(np.array([np.radians(170.0), -0.5]), lo, hi)
    np.testing.assert_allclose(a, [np.radians(-190.0), -0.5])
    np.testing.assert_allclose(rotfit.violation(a, lo, hi), [np.radians(10.0), 0.0])
