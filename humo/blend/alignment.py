"""The horizontal-translation and vertical-rotation invariant posture metric of Kovar,
Gleicher and Pighin ("Motion Graphs", 2002), in closed form and in batches.

A posture is a point cloud: the 17 body origins plus the named frames (hands, feet, head).
The distance between postures a and b is the smallest sum of squared point distances over
all rotations of b about the vertical axis and horizontal translations of b.  With the
horizontal coordinates centred (weighted), the optimal angle is
``atan2(S2, S1)`` with ``S1 = Σ w (ax bx + ay by)`` and ``S2 = Σ w (ay bx - ax by)``, and the
minimum is ``Σ w |a_h|² + Σ w |b_h|² - 2 sqrt(S1² + S2²) + Σ w (az - bz)²`` — so a whole
distance matrix is a handful of matrix products.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from humo.model import kinematics as kin
from humo.model.skeleton import HumanModel


_CHUNK = 2048  # postures per kinematics batch: its (bodies, 3, 3, N) temporaries stay in cache


def point_clouds(model: HumanModel, Q: np.ndarray) -> np.ndarray:
    """(N, K, 3) points of postures Q (N, 38): body origins and named frames [m].

    Computed in batches of a few thousand postures: one batch of all the frames of a posture
    database is slower (its temporaries of tens of MB miss the caches and fault in fresh pages
    on a first call)."""
    Q = np.atleast_2d(Q)
    frames = list(model.frames.values())
    body = np.array([b for b, _ in frames])
    local = np.stack([p for _, p in frames])
    out = np.empty((len(Q), model.n_bodies + len(frames), 3))
    for i in range(0, len(Q), _CHUNK):
        pose = kin.pose_soa(model, Q[i:i + _CHUNK])
        extra = kin.points_soa(pose, body, local)
        out[i:i + _CHUNK] = np.concatenate([pose.p, extra], axis=0).transpose(2, 0, 1)
    return out


class Centred(NamedTuple):
    h: np.ndarray        # (N, K, 2) centred horizontal coordinates
    z: np.ndarray        # (N, K) heights
    centre: np.ndarray   # (N, 2) horizontal centroid
    sq: np.ndarray       # (N,) sum of |h|^2 + z^2


def centre(points: np.ndarray) -> Centred:
    """Centred clouds of points (N, K, 3) [m] (contiguous arrays: the search reads them often)."""
    c = np.einsum("nkd->nd", points[..., :2]) / points.shape[1]
    h = points[..., :2] - c[:, None, :]
    z = np.ascontiguousarray(points[..., 2])
    return Centred(h, z, c, np.einsum("nkd,nkd->n", h, h) + np.einsum("nk,nk->n", z, z))


def distance_matrix(a: Centred, b: Centred | "Flat") -> np.ndarray:
    """(Na, Nb) mean squared point distance [m²] after optimal planar alignment of b onto a
    (b: centred clouds, or their :func:`flat` layout, which a search index keeps)."""
    fb = b if isinstance(b, Flat) else flat(b)
    n, K = a.h.shape[:2]
    A = np.concatenate([a.h.reshape(n, 2 * K), np.stack([a.h[..., 1], -a.h[..., 0]], -1).reshape(n, 2 * K)])
    S = A @ fb.hT                       # S1 rows, then S2 rows
    S1, S2 = S[:n], S[n:]
    np.multiply(S1, S1, out=S1)         # in place: the (n, Nb) temporaries dominate, not the products
    np.multiply(S2, S2, out=S2)
    S1 += S2
    np.sqrt(S1, out=S1)
    d = a.z @ fb.zT
    d += S1
    d *= -2.0
    d += a.sq[:, None]
    d += fb.sq[None, :]
    np.maximum(d, 0.0, out=d)
    d /= K
    return d


class Flat(NamedTuple):
    """Centred clouds laid out for :func:`distance_matrix`: contiguous columns per cloud."""

    hT: np.ndarray       # (2K, N) horizontal coordinates, x and y of each point in turn
    zT: np.ndarray       # (K, N) heights
    sq: np.ndarray       # (N,) as in Centred


def flat(b: Centred) -> Flat:
    N = len(b.sq)
    return Flat(np.ascontiguousarray(b.h.reshape(N, -1).T), np.ascontiguousarray(b.z.T), b.sq)


def paired_sq_distance(a: Centred, b: Centred) -> np.ndarray:
    """Row-wise (N,) mean squared distances [m²] after the optimal planar alignment of each b
    onto its a (:func:`paired_distance` without the transform)."""
    return np.maximum(_paired(a, b)[0], 0.0) / a.h.shape[1]


def _paired(a: Centred, b: Centred):
    S1 = np.einsum("nkd,nkd->n", a.h, b.h)
    S2 = np.einsum("nk,nk->n", a.h[..., 1], b.h[..., 0]) - np.einsum("nk,nk->n", a.h[..., 0], b.h[..., 1])
    d = a.sq + b.sq - 2.0 * np.sqrt(S1 ** 2 + S2 ** 2) - 2.0 * np.einsum("nk,nk->n", a.z, b.z)
    return d, S1, S2


def paired_distance(a: Centred, b: Centred) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row-wise: (N,) mean squared distances, (N,) angles [rad] and (N, 2) translations that
    map each b onto its a (``x_a = R(theta) x_b + t``)."""
    d, S1, S2 = _paired(a, b)
    theta = np.arctan2(S2, S1)
    c, s = np.cos(theta), np.sin(theta)
    t = a.centre - np.stack([c * b.centre[:, 0] - s * b.centre[:, 1], s * b.centre[:, 0] + c * b.centre[:, 1]], -1)
    return np.maximum(d, 0.0) / a.h.shape[1], theta, t


def apply_planar(Q: np.ndarray, theta: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Move postures Q (N, 38) by a rotation theta (N,) about z and a translation t (N, 2)."""
    Q = np.array(Q, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    x, y = Q[:, 0].copy(), Q[:, 1].copy()
    Q[:, 0] = c * x - s * y + t[:, 0]
    Q[:, 1] = s * x + c * y + t[:, 1]
    Q[:, 3] = Q[:, 3] + theta
    return Q


def paired_distance_slope(a: Centred, b: np.ndarray, db: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row-wise aligned distance and its derivative along a direction.

    a: centred reference clouds (N rows); b (N, K, 3): raw clouds; db (N, K, 3): the direction
    in which b moves (e.g. the next clip frame minus this one).  Returns ``d`` (N,), the mean
    squared point distance [m²] after the optimal planar alignment of b onto a, and
    ``dd`` (N,), its derivative along db (the alignment is optimal, so its own change drops
    out of the first-order term: envelope theorem)."""
    bh = b[..., :2] - b[..., :2].mean(axis=1, keepdims=True)
    dh = db[..., :2] - db[..., :2].mean(axis=1, keepdims=True)
    return centred_distance_slope(a, bh, b[..., 2], dh, db[..., 2])


def centred_distance_slope(a: Centred, bh: np.ndarray, bz: np.ndarray, dh: np.ndarray | None = None,
                           dz: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`paired_distance_slope` of clouds whose horizontal part is already centred:
    bh (N, K, 2) centred horizontal coordinates and bz (N, K) heights, moving along
    dh (N, K, 2) (centred) and dz (N, K).  Without a direction, ``dd`` is None.  (Centring
    is linear, so a blend of centred clouds is the centred blend: the time warp centres its
    clip frames once.)"""
    K = bh.shape[1]
    ah = a.h
    ar = np.stack([ah[..., 1], -ah[..., 0]], -1)  # S2 = <(ay, -ax), b_h>
    S1 = np.einsum("nkd,nkd->n", ah, bh)
    S2 = np.einsum("nkd,nkd->n", ar, bh)
    rho = np.sqrt(S1 ** 2 + S2 ** 2)
    dzab = a.z - bz
    d = a.sq - np.einsum("nk,nk->n", a.z, a.z) + np.einsum("nkd,nkd->n", bh, bh) - 2.0 * rho \
        + np.einsum("nk,nk->n", dzab, dzab)
    if dh is None:
        return np.maximum(d, 0.0) / K, None
    dS1 = np.einsum("nkd,nkd->n", ah, dh)
    dS2 = np.einsum("nkd,nkd->n", ar, dh)
    dd = 2.0 * np.einsum("nkd,nkd->n", bh, dh) - 2.0 * (S1 * dS1 + S2 * dS2) / np.maximum(rho, 1e-12) \
        - 2.0 * np.einsum("nk,nk->n", dzab, dz)
    return np.maximum(d, 0.0) / K, dd / K
