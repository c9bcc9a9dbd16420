"""Static balance: support polygons, CoM margins, and the IK that pushes the CoM back inside.

The support polygon is the convex hull of the ground contact points of the support groups
(sole points of the feet on the ground, knee points when kneeling).  The CoM margin is the
signed distance from the CoM's ground projection to the polygon *boundary* (positive inside),
not to the feet's centres.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from humo.model import kinematics as kin
from humo.model.skeleton import DOF, HumanModel


def support_points(model: HumanModel, Q: np.ndarray, support: Sequence[str]) -> np.ndarray:
    """World positions of all support contact points: (..., 38) -> (..., P, 3)."""
    return np.concatenate([kin.contact_points(model, Q, name) for name in support], axis=-2)


def hull_edges(points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched convex-hull edge lines of point sets.

    points_xy: (N, P, 2).  Returns ``normals`` (N, E, 2) and ``offsets`` (N, E) with E = P(P-1)
    candidate edges; an edge (i, j) is a hull edge when every point lies on its inner side, and
    for those ``n . x - offset`` is the signed distance to the edge line (positive inside).
    Candidate pairs that are not hull edges get offset -inf, so they never bind a minimum.
    """
    P = points_xy.shape[1]
    i, j = np.where(~np.eye(P, dtype=bool))
    a, b = points_xy[:, i], points_xy[:, j]  # (N, E, 2)
    d = b - a
    length = np.linalg.norm(d, axis=-1)
    ok = length > 1e-9
    n = np.stack([-d[..., 1], d[..., 0]], axis=-1) / np.where(ok, length, 1.0)[..., None]  # left normal
    off = np.einsum("nek,nek->ne", n, a)
    side = np.einsum("nek,npk->nep", n, points_xy) - off[..., None]
    is_edge = ok & np.all(side >= -1e-9, axis=-1)
    return n, np.where(is_edge, off, -np.inf)


def polygon_margin(points_xy: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Signed distance (N,) of x (N, 2) to the convex hull boundary of points (N, P, 2)."""
    n, off = hull_edges(points_xy)
    dist = np.einsum("nek,nk->ne", n, x) - off  # +inf where not an edge
    dist = np.where(np.isfinite(off), dist, np.inf)
    return dist.min(axis=-1)


class Hull(NamedTuple):
    """One convex polygon as edge lines: ``normals`` (E, 2) inward, ``offsets`` (E,)."""

    normals: np.ndarray
    offsets: np.ndarray
    vertices: np.ndarray  # (V, 2) hull vertices


def hull_of(points_xy: np.ndarray) -> Hull:
    """The convex hull (P, 2) -> :class:`Hull` of one point set."""
    n, off = hull_edges(np.asarray(points_xy, float)[None])
    keep = np.isfinite(off[0])
    P = len(points_xy)
    i, _ = np.where(~np.eye(P, dtype=bool))
    verts = np.asarray(points_xy)[np.unique(i[keep])]
    return Hull(n[0][keep], off[0][keep], verts)


def hull_margin(hull: Hull, x: np.ndarray) -> np.ndarray:
    """Signed distance (N,) of points x (N, 2) to a fixed hull's boundary (positive inside)."""
    return (x @ hull.normals.T - hull.offsets).min(axis=-1)


def support_hull(model: HumanModel, q: np.ndarray, support: Sequence[str]) -> Hull:
    """The support polygon of one configuration (38,) as a :class:`Hull`."""
    return hull_of(support_points(model, np.asarray(q)[None], support)[0, :, :2])


def com_margin(model: HumanModel, Q: np.ndarray, support: Sequence[str], hull: Hull | None = None) -> np.ndarray:
    """Static balance margin [m]: (..., 38) -> (...,), positive when the CoM's ground
    projection is inside the support polygon, equal to its distance to the boundary."""
    Q = np.asarray(Q, float)
    lead = Q.shape[:-1]
    Qf = Q.reshape(-1, DOF)
    c = kin.com(model, Qf)[:, :2]
    if hull is not None:  # feet known to be held: one polygon for all
        return hull_margin(hull, c).reshape(lead)
    pts = support_points(model, Qf, support)[..., :2]
    return polygon_margin(pts, c).reshape(lead)


def by_support(on: np.ndarray, groups: Sequence[str]):
    """Frames grouped by the support groups that stand in them: ``on`` (n, G) bool, one column
    per name in ``groups`` -> yields (names of the standing groups, frame indices), one pair
    per distinct row with at least one group standing (a batch of IK or of margins each)."""
    on = np.asarray(on, bool)
    for key in dict.fromkeys(map(tuple, on)):
        names = tuple(g for g, v in zip(groups, key) if v)
        if names:
            yield names, np.flatnonzero((on == np.array(key)).all(axis=1))


def polygon_centre(points_xy: np.ndarray) -> np.ndarray:
    """A robust interior point of each hull (N, P, 2) -> (N, 2): the mean of hull vertices."""
    n, off = hull_edges(points_xy)
    P = points_xy.shape[1]
    i, _ = np.where(~np.eye(P, dtype=bool))
    on_hull = np.zeros(points_xy.shape[:2])
    np.add.at(on_hull, (slice(None), i), np.isfinite(off).astype(float))
    w = (on_hull > 0).astype(float)
    return (points_xy * w[..., None]).sum(1) / w.sum(1, keepdims=True)
