"""Exact closest-distance kernels between segments, points and triangles, vectorised.

Public functions take points as arrays whose *last* axis holds x, y, z and broadcast their
inputs; the result has the broadcast leading shape.  Internally each array is split into
three contiguous component arrays ("structure of arrays"), which numpy evaluates several
times faster than (..., 3) slices.  They are the exact narrow phase of the checker (capsule =
segment + radius, so capsule-triangle distance = segment-triangle distance minus the radius)
and of the self-collision test (capsule-capsule = segment-segment minus radii).

The formulas follow the region-based closest-point constructions of Ericson, *Real-Time
Collision Detection* (2005), sections 5.1.5 (point-triangle) and 5.1.9 (segment-segment),
written branch-free with ``np.where`` so that a batch of any size runs as a few array passes.
"""
from __future__ import annotations

import numpy as np

_EPS = 1e-12


def soa(x: np.ndarray, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 3) -> three contiguous component arrays broadcast to ``shape``."""
    x = np.broadcast_to(np.asarray(x, float), shape + (3,))
    return tuple(np.ascontiguousarray(x[..., k]) for k in range(3))


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def seg_seg_sq(p1, d1, p2, d2, a=None, e=None):
    """Squared distance between segments p1 + s d1 and p2 + t d2 (components, s, t in [0, 1]).

    ``a = d1.d1`` and ``e = d2.d2`` may be passed when they are known already."""
    r = _sub(p1, p2)
    a = _dot(d1, d1) if a is None else a
    e = _dot(d2, d2) if e is None else e
    f = _dot(d2, r)
    c = _dot(d1, r)
    b = _dot(d1, d2)
    denom = a * e - b * b
    # s on the infinite lines, clamped to [0, 1]; parallel segments (denom ~ 0) take s = 0.
    par = denom <= _EPS * (a * e + _EPS)
    s = np.clip((b * f - c * e) / np.where(par, 1.0, denom), 0.0, 1.0)
    s[par] = 0.0
    out = _seg_seg_from(s, r, d1, d2, a, e, b, c, f)
    if np.any(par):
        # Nearly parallel segments: s = 0 is one closest pair of exactly parallel ones, but a
        # slight angle makes the gap grow along them (two segments meeting end to end at
        # 6e-8 rad measured 6e-8 m apart); s = 1 is the other end, and both are distances
        # between points of the segments, so the smaller is never below the true one.
        s1 = np.where(par, 1.0, s)
        out = np.where(par, np.minimum(out, _seg_seg_from(s1, r, d1, d2, a, e, b, c, f)), out)
    return out


def _seg_seg_from(s, r, d1, d2, a, e, b, c, f):
    """:func:`seg_seg_sq` from a first guess s of the first segment's parameter: t is the
    closest to it on the second segment, clamped, and s again the closest to that t."""
    if np.all(a > _EPS) and np.all(e > _EPS):  # no segment is a point (capsules): fewer passes, same values
        t = (b * s + f) / e
        lo = t < 0.0
        hi = t > 1.0
        s = np.where(lo, np.clip(-c / a, 0.0, 1.0), np.where(hi, np.clip((b - c) / a, 0.0, 1.0), s))
        np.clip(t, 0.0, 1.0, out=t)
        dx = r[0] + d1[0] * s - d2[0] * t
        dy = r[1] + d1[1] * s - d2[1] * t
        dz = r[2] + d1[2] * s - d2[2] * t
        return dx * dx + dy * dy + dz * dz
    e_ok = e > _EPS
    a_ok = a > _EPS
    e_safe = np.where(e_ok, e, 1.0)
    a_safe = np.where(a_ok, a, 1.0)
    t = (b * s + f) / e_safe
    t = np.where(e_ok, t, 0.0)
    # The second segment is a point: the closest point of the first one to it.
    s = np.where(e_ok, s, np.clip(-c / a_safe, 0.0, 1.0))
    # t outside [0, 1]: clamp it and recompute s for the clamped t.
    lo = t < 0.0
    hi = t > 1.0
    s = np.where(lo, np.clip(-c / a_safe, 0.0, 1.0), np.where(hi, np.clip((b - c) / a_safe, 0.0, 1.0), s))
    s = np.where(a_ok, s, 0.0)
    t = np.clip(t, 0.0, 1.0)
    dx = r[0] + d1[0] * s - d2[0] * t
    dy = r[1] + d1[1] * s - d2[1] * t
    dz = r[2] + d1[2] * s - d2[2] * t
    return dx * dx + dy * dy + dz * dz


def point_tri_sq(p, a, ab, ac):
    """Squared distance from points p to triangles (a, a + ab, a + ac), components."""
    ap = _sub(p, a)
    d1 = _dot(ab, ap)
    d2 = _dot(ac, ap)
    d3 = d1 - _dot(ab, ab)          # ab . (p - b)
    d4 = d2 - _dot(ac, ab)          # ac . (p - b)
    d5 = d1 - _dot(ab, ac)          # ab . (p - c)
    d6 = d2 - _dot(ac, ac)          # ac . (p - c)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    den = va + vb + vc
    good = np.abs(den) > _EPS
    inv = 1.0 / np.where(good, den, 1.0)
    v = vb * inv
    w = vc * inv
    # Edge and vertex Voronoi regions override the face solution (vertices last, they win).
    with np.errstate(divide="ignore", invalid="ignore"):
        m = (va <= 0.0) & (d4 >= d3) & (d5 >= d6)              # edge bc
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        v = np.where(m, 1.0 - t, v)
        w = np.where(m, t, w)
        m = (vb <= 0.0) & (d2 >= 0.0) & (d6 <= 0.0)            # edge ac
        t = d2 / (d2 - d6)
        v = np.where(m, 0.0, v)
        w = np.where(m, t, w)
        m = (vc <= 0.0) & (d1 >= 0.0) & (d3 <= 0.0)            # edge ab
        t = d1 / (d1 - d3)
        v = np.where(m, t, v)
        w = np.where(m, 0.0, w)
    m = (d6 >= 0.0) & (d5 <= d6)                               # vertex c
    v = np.where(m, 0.0, v)
    w = np.where(m, 1.0, w)
    m = (d3 >= 0.0) & (d4 <= d3)                               # vertex b
    v = np.where(m, 1.0, v)
    w = np.where(m, 0.0, w)
    m = (d1 <= 0.0) & (d2 <= 0.0)                              # vertex a
    v = np.where(m, 0.0, v)
    w = np.where(m, 0.0, w)
    dx = ap[0] - ab[0] * v - ac[0] * w
    dy = ap[1] - ab[1] * v - ac[1] * w
    dz = ap[2] - ab[2] * v - ac[2] * w
    out = dx * dx + dy * dy + dz * dz
    bad = ~np.isfinite(out)
    if np.any(bad):  # degenerate triangles: the nearest of their three edges
        b = tuple(a[k] + ab[k] for k in range(3))
        bc = tuple(ac[k] - ab[k] for k in range(3))
        e = np.minimum(np.minimum(_pt_seg_sq(p, a, ab), _pt_seg_sq(p, a, ac)), _pt_seg_sq(p, b, bc))
        out = np.where(bad, e, out)
    return out


def _pt_seg_sq(p, a, d):
    ap = _sub(p, a)
    den = _dot(d, d)
    t = np.clip(_dot(ap, d) / np.where(den > _EPS, den, 1.0), 0.0, 1.0)
    dx, dy, dz = ap[0] - d[0] * t, ap[1] - d[1] * t, ap[2] - d[2] * t
    return dx * dx + dy * dy + dz * dz


def seg_crosses_tri(p, d, a, ab, ac):
    """True where segment p + t d (t in [0, 1]) meets triangle (a, a + ab, a + ac)."""
    h = _cross(d, ac)
    det = _dot(ab, h)
    ok = np.abs(det) > _EPS
    inv = 1.0 / np.where(ok, det, 1.0)
    s = _sub(p, a)
    u = _dot(s, h) * inv
    q = _cross(s, ab)
    v = _dot(d, q) * inv
    t = _dot(ac, q) * inv
    return ok & (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t >= 0.0) & (t <= 1.0)


def seg_tri_sq(p, d, a, ab, ac):
    """Squared distance between segments p + t d and triangles (a, a + ab, a + ac), exact:
    the closest pair is an end point against the triangle, the segment against one of the
    triangle's edges, or zero when the segment pierces the triangle.  Components in, (...) out."""
    q = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
    dd = _dot(d, d)
    out = np.minimum(point_tri_sq(p, a, ab, ac), point_tri_sq(q, a, ab, ac))
    out = np.minimum(out, seg_seg_sq(p, d, a, ab, a=dd))
    out = np.minimum(out, seg_seg_sq(p, d, a, ac, a=dd))
    b = (a[0] + ab[0], a[1] + ab[1], a[2] + ab[2])
    out = np.minimum(out, seg_seg_sq(p, d, b, _sub(ac, ab), a=dd))
    out[seg_crosses_tri(p, d, a, ab, ac)] = 0.0
    return out


def tri_bounds(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounding boxes (lo (T, 3), hi (T, 3)) of triangles (T, 3, 3), elementwise over the
    vertices (a reduction over axis 1 is several times slower)."""
    v0, v1, v2 = t[:, 0], t[:, 1], t[:, 2]
    return np.minimum(np.minimum(v0, v1), v2), np.maximum(np.maximum(v0, v1), v2)


#: Triangles per slice of the box helpers below: their temporaries stay at a few MB.
BOX_SLICE = 1 << 18


def tri_bounds_of(t: np.ndarray, ids: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`tri_bounds` of t[ids] (all when None), formed slice by slice so that no copy of
    the selected triangles (72 bytes each) is made; the same values."""
    n = len(t) if ids is None else len(ids)
    lo, hi = np.empty((n, 3)), np.empty((n, 3))
    for s0 in range(0, n, BOX_SLICE):
        sl = slice(s0, s0 + BOX_SLICE)
        lo[sl], hi[sl] = tri_bounds(t[sl] if ids is None else t[ids[sl]])
    return lo, hi


def tri_extent(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo (3,), hi (3,)): the box of all triangles (T, 3, 3), T > 0 (min and max are exact:
    the same as over :func:`tri_bounds`)."""
    v = t.reshape(-1, 3)
    return v.min(0), v.max(0)


def tris_meeting(t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Ids (K,) of the triangles (T, 3, 3) whose boxes meet the box [lo, hi] (3,), in
    order; slice by slice, without the (T, 3) boxes of them all."""
    out = []
    for s0 in range(0, len(t), BOX_SLICE):
        tlo, thi = tri_bounds(t[s0:s0 + BOX_SLICE])
        out.append(s0 + np.flatnonzero(np.all((thi >= lo) & (tlo <= hi), axis=1)))
    return np.concatenate(out) if out else np.zeros(0, np.int64)


# -- array front ends ------------------------------------------------------------------------
def segment_triangle_distance(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance [m] between segments [p, q] and triangles (a, b, c); (..., 3) -> (...)."""
    shape = np.broadcast_shapes(*(np.shape(x)[:-1] for x in (p, q, a, b, c)))
    P, Qs, A, B, C = (soa(x, shape) for x in (p, q, a, b, c))
    return np.sqrt(seg_tri_sq(P, _sub(Qs, P), A, _sub(B, A), _sub(C, A)))


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance [m] from points p to triangles (a, b, c); (..., 3) -> (...)."""
    shape = np.broadcast_shapes(*(np.shape(x)[:-1] for x in (p, a, b, c)))
    P, A, B, C = (soa(x, shape) for x in (p, a, b, c))
    return np.sqrt(point_tri_sq(P, A, _sub(B, A), _sub(C, A)))


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance [m] between segments [p1, q1] and [p2, q2]; (..., 3) -> (...)."""
    shape = np.broadcast_shapes(*(np.shape(x)[:-1] for x in (p1, q1, p2, q2)))
    P1, Q1, P2, Q2 = (soa(x, shape) for x in (p1, q1, p2, q2))
    return np.sqrt(seg_seg_sq(P1, _sub(Q1, P1), P2, _sub(Q2, P2)))


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] from points p to segments [a, b]; (..., 3) -> (...)."""
    shape = np.broadcast_shapes(*(np.shape(x)[:-1] for x in (p, a, b)))
    P, A, B = (soa(x, shape) for x in (p, a, b))
    return np.sqrt(_pt_seg_sq(P, A, _sub(B, A)))
