"""Rotation fitting for retargeting: the closest rotation a joint with 1, 2 or 3 kept DOFs can
make, rest-frame alignment (minimal rotation, TRIAD), and the chordal mean of rotations.

Every function takes any leading batch axes.  Rotations are (..., 3, 3) acting on column
vectors (see :mod:`humo.model.rotations`); angles are radians.

The kept-DOF fits maximise ``tr(R^T M)`` over the rotations R the joint can make, where
``M = L W`` is the wanted local rotation L weighted by a symmetric ``W`` (identity for the
plain chordal/Frobenius closest rotation; ``I + k d d^T`` to favour the bone direction d).
For one elementary axis this has a closed form; for two, block coordinate ascent (each step
closed form, monotone) converges in a handful of sweeps.

:func:`fit_bounded` is the same ascent with every angle held inside its joint limits: the
bounded single-axis step is still closed form (the score is ``c + r cos(a - phi)``, so the
best angle in ``[lo, hi]`` is ``phi`` where it lies inside, else the nearer-scoring end).
"""
from __future__ import annotations

import numpy as np

from humo.model.rotations import axis_angle_to_matrix, matrix_to_euler_zyx, rot_x, rot_y, rot_z

_ROT = (rot_x, rot_y, rot_z)
_CYCLIC = ((0, 1, 2), (1, 2, 0), (2, 0, 1))


def elementary(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotation about coordinate axis 0/1/2 (x/y/z) by ``angle`` (...,) -> (..., 3, 3)."""
    return _ROT[axis](angle)


def best_angle(N: np.ndarray, axis: int) -> np.ndarray:
    """The angle a maximising ``tr(R_axis(a)^T N)`` for (..., 3, 3) N -> (...,) [rad].

    tr(R_i(a)^T N) = N_ii + cos a (N_jj + N_kk) + sin a (N_kj - N_jk), (i, j, k) cyclic.
    """
    i, j, k = _CYCLIC[axis]
    return np.arctan2(N[..., k, j] - N[..., j, k], N[..., j, j] + N[..., k, k])


def fit_two_axes(M: np.ndarray, outer: int, inner: int, sweeps: int = 12,
                 init: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Angles (a, b) maximising ``tr((R_outer(a) R_inner(b))^T M)``, (..., 3, 3) -> 2 x (...,).

    Starts from the matching angles of an exact Z-Y-X decomposition of ``init`` (a rotation
    near the answer; default: M's orthogonal part), then alternates the two closed-form
    single-axis steps (each cannot lower the score) until the angles stop moving or
    ``sweeps`` is reached.
    """
    zyx = matrix_to_euler_zyx(project_to_rotation(M) if init is None else init)
    by_axis = {2: zyx[..., 0], 1: zyx[..., 1], 0: zyx[..., 2]}
    a, b = by_axis[outer], by_axis[inner]
    for _ in range(sweeps):
        # fix a: tr(R_b^T (R_a^T M))
        b = best_angle(np.swapaxes(elementary(outer, a), -1, -2) @ M, inner)
        # fix b: tr(R_b^T R_a^T M) = tr(R_a^T (M R_b^T))
        a_new = best_angle(M @ np.swapaxes(elementary(inner, b), -1, -2), outer)
        step = np.max(np.abs(np.angle(np.exp(1j * (a_new - a))))) if np.size(a) else 0.0
        a = a_new
        if step < 1e-10:
            break
    return a, b


def best_angle_bounded(N: np.ndarray, axis: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The angle a in [lo, hi] maximising ``tr(R_axis(a)^T N)``: (..., 3, 3), (...,), (...,) -> (...,).

    Intervals of 2 pi or more are unbounded; elsewhere the answer is the unconstrained optimum
    brought into the interval by whole turns, or the end with the higher score.
    """
    i, j, k = _CYCLIC[axis]
    phi = np.arctan2(N[..., k, j] - N[..., j, k], N[..., j, j] + N[..., k, k])
    phi = wrap_to_interval(phi, lo, hi)
    end = np.where(np.cos(lo - phi) >= np.cos(hi - phi), lo, hi)
    inside = (phi >= lo) & (phi <= hi) | (hi - lo >= 2 * np.pi)
    return np.where(inside, phi, end)


def zyx_matrix(ang: np.ndarray) -> np.ndarray:
    """``Rz(z) Ry(y) Rx(x)`` for angles (..., 3) in x, y, z order -> (..., 3, 3)."""
    return elementary(2, ang[..., 2]) @ elementary(1, ang[..., 1]) @ elementary(0, ang[..., 0])


def score(M: np.ndarray, ang: np.ndarray) -> np.ndarray:
    """``tr(R(ang)^T M)`` with ``R = Rz Ry Rx``: (..., 3, 3), (..., 3) -> (...,)."""
    return np.einsum("...ij,...ij->...", zyx_matrix(ang), M)


def fit_bounded(M: np.ndarray, kept: np.ndarray, lo: np.ndarray, hi: np.ndarray, init: np.ndarray,
                sweeps: int = 200, tol: float = 1e-10) -> np.ndarray:
    """Angles (..., 3) (x, y, z) maximising ``tr((Rz Ry Rx)^T M)`` with ``lo <= angle <= hi``.

    M (..., 3, 3); kept (3,) bool (a dropped axis stays at 0); lo, hi (3,) [rad]; init (..., 3)
    a start (clipped into the limits).  Block coordinate ascent, one axis at a time, each step
    the exact bounded optimum, so the score never falls; stops when no angle moves by more
    than ``tol`` or after ``sweeps``.
    """
    ang = np.where(kept, np.clip(init, lo, hi), 0.0)
    axes = [s for s in range(3) if kept[s]]
    if not axes or ang.size == 0:
        return ang
    Rx, Ry, Rz = (elementary(s, ang[..., s]) for s in range(3))
    T = lambda X: np.swapaxes(X, -1, -2)  # noqa: E731
    for _ in range(sweeps):
        old = ang.copy()
        for s in axes:
            if s == 0:
                N = T(Ry) @ T(Rz) @ M
            elif s == 1:
                N = T(Rz) @ M @ T(Rx)
            else:
                N = M @ T(Rx) @ T(Ry)
            ang[..., s] = best_angle_bounded(N, s, lo[s], hi[s])
            E = elementary(s, ang[..., s])
            Rx, Ry, Rz = (E if s == 0 else Rx), (E if s == 1 else Ry), (E if s == 2 else Rz)
        if np.max(np.abs(ang - old)) < tol:
            break
    return ang


def project_to_rotation(M: np.ndarray) -> np.ndarray:
    """Closest rotation (Frobenius) to each (..., 3, 3) matrix, by SVD with det fix."""
    U, _, Vt = np.linalg.svd(M)
    d = np.sign(np.linalg.det(U @ Vt))
    U = U.copy()
    U[..., :, 2] *= d[..., None]
    return U @ Vt


def chordal_mean(R: np.ndarray, axis: int = 0) -> np.ndarray:
    """Chordal L2 mean of rotations along ``axis`` (the rotation closest to their sum)."""
    return project_to_rotation(np.sum(R, axis=axis))


def minimal_rotation(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The smallest rotation taking direction u (..., 3) onto direction v (..., 3).

    Antiparallel inputs turn by pi about an axis perpendicular to u.
    """
    u = _unit(u)
    v = _unit(v)
    c = np.sum(u * v, axis=-1)
    w = np.cross(u, v)
    s = np.linalg.norm(w, axis=-1)
    # axis: w / s; for (anti)parallel vectors pick any axis perpendicular to u
    alt = np.cross(u, np.where(np.abs(u[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0])))
    axis = np.where((s > 1e-12)[..., None], w / np.maximum(s, 1e-300)[..., None], _unit(alt))
    return axis_angle_to_matrix(axis, np.arctan2(s, c))


def triad(u1: np.ndarray, u2: np.ndarray, v1: np.ndarray, v2: np.ndarray) -> np.ndarray:
    """Rotation R with R u1 = v1 exactly and R u2 as close to v2 as the angles allow (TRIAD).

    Falls back to :func:`minimal_rotation` where u2 or v2 is (nearly) parallel to u1 or v1.
    """
    def frame(a, b):
        e1 = _unit(a)
        e2 = np.cross(e1, b)
        n2 = np.linalg.norm(e2, axis=-1, keepdims=True)
        e2 = e2 / np.maximum(n2, 1e-300)
        e3 = np.cross(e1, e2)
        return np.stack([e1, e2, e3], axis=-1), n2[..., 0]

    Fu, nu = frame(u1, u2)
    Fv, nv = frame(v1, v2)
    R = Fv @ np.swapaxes(Fu, -1, -2)
    ok = (nu > 1e-3 * np.linalg.norm(u2, axis=-1)) & (nv > 1e-3 * np.linalg.norm(v2, axis=-1))
    if np.all(ok):
        return R
    return np.where(ok[..., None, None], R, minimal_rotation(u1, v1))


def wrap_to_interval(angle: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Add the multiple of 2 pi that brings ``angle`` inside [lo, hi], or closest to it."""
    mid = 0.5 * (lo + hi)
    return angle + 2 * np.pi * np.round((mid - angle) / (2 * np.pi))


def violation(angle: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """How far outside [lo, hi] each angle lies (0 inside) [rad]."""
    return np.maximum(lo - angle, 0.0) + np.maximum(angle - hi, 0.0)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)
