"""The exact distance kernels against dense brute force, and the distance field's proven
bounds against exact distances."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from humo.collision import field as fieldmod
from humo.collision import geometry as geo
from humo.collision.narrow import TriangleSet

coords = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coords, coords, coords).map(np.array)


def _triangle_samples(a, b, c, n=60):
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    return a + u[:, None] * (b - a) + v[:, None] * (c - a)


@settings(max_examples=80, deadline=None)
@given(point, point, point, point)
def test_point_triangle_is_the_minimum_over_the_triangle(p, a, b, c):
    d = geo.point_triangle_distance(p, a, b, c)
    S = _triangle_samples(a, b, c)
    brute = np.linalg.norm(S - p, axis=1).min()
    spacing = max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b)) / 59
    assert d <= brute + 1e-9                 # no sample is closer than the exact minimum
    assert d >= brute - spacing - 1e-9       # and the minimum is not below the samples' reach


@settings(max_examples=80, deadline=None)
@given(point, point, point, point, point)
def test_segment_triangle_is_the_minimum_over_the_segment(p, q, a, b, c):
    d = geo.segment_triangle_distance(p, q, a, b, c)
    t = np.linspace(0, 1, 401)[:, None]
    along = geo.point_triangle_distance(p + t * (q - p), a, b, c)
    assert d <= along.min() + 1e-9
    assert d >= along.min() - np.linalg.norm(q - p) / 400 - 1e-9


@settings(max_examples=80, deadline=None)
@given(point, point, point, point)
@example(np.array([0.0, 0.0, 1.045e-7]), np.zeros(3), np.zeros(3), np.zeros(3))  # found by hypothesis
def test_segment_segment_is_the_minimum(p1, q1, p2, q2):
    d = geo.segment_segment_distance(p1, q1, p2, q2)
    t = np.linspace(0, 1, 301)
    A = p1 + t[:, None] * (q1 - p1)
    B = p2 + t[:, None] * (q2 - p2)
    brute = np.linalg.norm(A[:, None] - B[None], axis=-1).min()
    step = (np.linalg.norm(q1 - p1) + np.linalg.norm(q2 - p2)) / 300
    # A segment shorter than sqrt(_EPS) (1 um) is taken as its first point: off by its length.
    point_like = sum(L for L in (np.linalg.norm(q1 - p1), np.linalg.norm(q2 - p2)) if L * L <= geo._EPS)
    assert brute - step - 1e-9 <= d <= brute + point_like + 1e-9


def test_nearly_parallel_segments_meeting_end_to_end_touch():
    # Hypothesis found it: at 6e-8 rad the parallel branch took s = 0 and measured 6e-8 m
    # between two segments that share a point.
    p1, q1, p2, q2 = np.array([1.0, 0, 0]), np.zeros(3), np.zeros(3), np.array([1.0, 5.96e-8, 0])
    assert geo.segment_segment_distance(p1, q1, p2, q2) == 0.0
    assert geo.segment_segment_distance(q1, p1, q2, p2) <= 1e-15
    # exactly parallel, offset: the constant gap
    assert geo.segment_segment_distance(np.zeros(3), np.array([1.0, 0, 0]), np.array([0.5, 0.3, 0]),
                                        np.array([2.0, 0.3, 0])) == pytest.approx(0.3)


def test_degenerate_inputs():
    a, b, c = np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([2.0, 0, 0])  # zero area
    p = np.array([1.5, 1.0, 0.0])
    assert geo.point_triangle_distance(p, a, b, c) == pytest.approx(1.0)
    q = np.array([0.5, 0.5, 0.0])  # a zero-length segment is a point
    assert geo.segment_triangle_distance(q, q, a, b, c) == pytest.approx(0.5)
    assert geo.segment_segment_distance(q, q, a, c) == pytest.approx(0.5)
    # a segment piercing a triangle's interior is at distance 0
    tri = (np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0]))
    assert geo.segment_triangle_distance(np.array([0.2, 0.2, -1]), np.array([0.2, 0.2, 1]), *tri) == 0.0


def test_batch_distance_matches_brute_force(rng):
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=3, radius=0.3)
    tris = np.asarray(m.triangles)
    ts = TriangleSet(tris, np.zeros(len(tris), int))
    P = rng.uniform(-0.6, 0.6, (300, 3))
    Q = P + rng.normal(0, 0.2, (300, 3))
    R = rng.uniform(0.0, 0.8, 300)
    d = ts.batch_distance(P, Q, R)
    brute = geo.segment_triangle_distance(P[:, None], Q[:, None], tris[None, :, 0], tris[None, :, 1], tris[None, :, 2]).min(1)
    within = brute <= R
    assert np.allclose(d[within], brute[within], atol=1e-12)
    assert np.all(np.isinf(d[~within]))


def _soup(rng):
    """Small dense triangles, large faces, long slivers, degenerate ones (collinear, a point)."""
    import trimesh

    dense = np.asarray(trimesh.creation.icosphere(subdivisions=4, radius=0.2).triangles)
    big = rng.uniform(-1.0, 1.0, (40, 3, 3))
    sliver = big[:20].copy()
    sliver[:, 2] = sliver[:, 0] + rng.uniform(1e-9, 1e-3, (20, 1)) * (sliver[:, 1] - sliver[:, 0])
    flat = big[20:30].copy()
    flat[:, 2] = 0.5 * (flat[:, 0] + flat[:, 1])  # collinear: zero area
    point = np.repeat(rng.uniform(-0.5, 0.5, (5, 1, 3)), 3, axis=1)
    return np.concatenate([dense, big, sliver, flat, point])


def test_batch_touch_is_batch_distance_within_r(rng):
    tris = _soup(rng)
    ts = TriangleSet(tris, np.zeros(len(tris), int))
    P = rng.uniform(-1.2, 1.2, (3000, 3))
    Q = P + rng.normal(0, 0.15, (3000, 3))
    Q[:100] = P[:100]  # points
    R = rng.uniform(0.0, 0.15, 3000)
    d = ts.batch_distance(P, Q, R)
    touch = ts.batch_touch(P, Q, R)
    assert np.array_equal(touch, d <= R)
    assert 0.1 < touch.mean() < 0.9
    # and exactly at the boundary: R set to the distance itself
    near = np.isfinite(d)
    assert np.array_equal(ts.batch_touch(P[near], Q[near], d[near]), np.ones(near.sum(), bool))


def test_surface_samples_cover_every_triangle(rng):
    tris = rng.uniform(-0.5, 0.5, (200, 3, 3))
    tris[:20, 2] = tris[:20, 0] + 1e-4 * (tris[:20, 1] - tris[:20, 0])  # slivers
    pts, rho = fieldmod.surface_samples(tris, 0.02)
    assert rho <= 0.02 + 1e-12
    k = rng.integers(0, len(tris), 3000)
    u = rng.random((3000, 2))
    u[u.sum(1) > 1] = 1 - u[u.sum(1) > 1]
    x = tris[k, 0] + u[:, :1] * (tris[k, 1] - tris[k, 0]) + u[:, 1:] * (tris[k, 2] - tris[k, 0])
    from scipy.spatial import cKDTree

    d, _ = cKDTree(pts).query(x)
    assert d.max() <= rho + 1e-12


def test_field_bounds_hold_and_cache(tmp_path, rng):
    import trimesh

    from humo.collision.inside import Solids
    from trimesh.ray.ray_pyembree import RayMeshIntersector

    box = trimesh.creation.box(extents=[0.6, 0.4, 0.3])
    sheet = trimesh.Trimesh([[0.5, -0.5, -0.3], [0.5, 0.5, -0.3], [0.5, -0.5, 0.3]], [[0, 1, 2]])
    mesh = trimesh.util.concatenate([box, sheet])
    part = np.r_[np.zeros(12, int), -np.ones(1, int)]  # the box is part 0, the sheet a surface
    solids = Solids(mesh, RayMeshIntersector(mesh), part)
    tris = np.asarray(mesh.triangles)
    lo, hi = np.array([-0.8, -0.7, -0.6]), np.array([0.8, 0.7, 0.6])
    f = fieldmod.build(tris, solids, lo, hi, h_min=0.02, cache_dir=tmp_path)
    assert not f.cached
    g = fieldmod.build(tris, solids, lo, hi, h_min=0.02, cache_dir=tmp_path)
    assert g.cached and np.array_equal(f.counts, g.counts)
    P = rng.uniform(lo, hi, (4000, 3))
    e, ok, off = f.lookup(P.T, offsets=True)
    assert ok.all()
    ts = TriangleSet(tris, np.zeros(len(tris), int))
    surf = ts.batch_distance(P, P, np.full(len(P), 5.0))
    inside = np.all(np.abs(P) <= [0.3, 0.2, 0.15], axis=1)
    exact = np.where(inside, 0.0, surf)  # distance to the solid box and the open sheet
    assert np.all(e - off - f.centre_lo <= exact + 1e-9)
    assert np.all(exact <= e + off + f.centre_hi + 1e-9)
    assert np.mean(e - off - f.centre_lo > exact - 0.05) > 0.85  # and they are not vacuous
    lo8, hi8, ok8 = f.corner_bounds(P.T)  # the best of the 8 surrounding centres
    assert ok8.all() and np.all(lo8 <= exact + 1e-9) and np.all(exact <= hi8 + 1e-9)
    assert np.all(lo8 >= e - off - f.centre_lo - 1e-12) and np.all(hi8 <= e + off + f.centre_hi + 1e-12)


def test_inside_of_unions_with_coplanar_faces():
    """A lamp-like union whose parts share a coplanar face: windings are counted per part,
    so a hit the ray query drops on the shared face cannot flip other parts' insides."""
    import trimesh
    from trimesh.ray.ray_pyembree import RayMeshIntersector

    from humo.collision.inside import Solids
    from humo.scene.primitives import cylinder, frustum

    parts = [cylinder(0.16, 0.03, [0, 0, 0.015]), cylinder(0.015, 1.0, [0, 0, 0.5]),  # both start at z = 0
             frustum(0.2, 0.12, 0.25, [0, 0, 1.0])]
    mesh = trimesh.util.concatenate(parts)
    part = np.concatenate([np.full(len(p.faces), k) for k, p in enumerate(parts)])
    solids = Solids(mesh, RayMeshIntersector(mesh), part)
    P = np.array([[0.0, 0.001, 0.5], [0.1, 0.0, 1.0], [0.1, 0.0, 0.5], [0.1, 0.0, 0.01], [0.3, 0.0, 0.01]])
    assert solids.points_inside(P).tolist() == [True, True, False, True, False]
    col = solids.column_inside(np.array([0.001, 0.1]), np.array([0.001, 0.0]), -0.0047, 120, 0.01)
    z = -0.0047 + 0.01 * np.arange(120)  # no sample on a boundary
    shade = (z > 0.875) & (z < 1.125)   # the shade's radius is >= 0.12 > 0.1 over its height
    assert np.array_equal(col[0], ((z > 0) & (z < 1.0)) | shade)    # pole (needs the repair) and shade
    assert np.array_equal(col[1], ((z > 0) & (z < 0.03)) | shade)   # base and shade


def test_edt_counts_are_the_exact_transform_rounded_down(rng):
    """The integer-slab distances from scipy's feature transform are scipy's own float64
    EDT floored to UNIT counts (never above it), capped at 65535; in several slabs."""
    from scipy import ndimage

    h = 0.013
    for density in (0.002, 0.05):
        marked = rng.random((23, 17, 29)) < density
        marked[0, 0, 0] = True
        ref = ndimage.distance_transform_edt(~marked, sampling=h) / fieldmod.UNIT
        old = fieldmod.EDT_SLAB
        try:
            fieldmod.EDT_SLAB = 17 * 29 * 4  # four x-rows a slab: slab edges are exercised
            got = fieldmod.edt_counts(marked, h).astype(float)
        finally:
            fieldmod.EDT_SLAB = old
        # never above the distance, at most one count (0.1 mm, rounding at whole counts) below
        assert np.all(got <= ref + 1e-9) and np.all(got >= np.minimum(np.floor(ref), 65535) - 1)
    far = np.zeros((40, 3, 3), bool)
    far[0] = True
    assert fieldmod.edt_counts(far, 0.2).max() == 65535  # 7.8 m: capped
    assert (fieldmod.edt_counts(np.zeros((3, 3, 3), bool), 0.01) == 65535).all()


def test_marked_voxels_hold_the_field_contract(rng):
    """_mark_surfaces, which the field is built from: every point of every triangle lies
    within rho + (sqrt(3)/2) h of a marked centre (the lower bound), and every marked centre
    within (sqrt(3)/2) h of a triangle (the upper bound); large, small and sliver triangles,
    and the marking split in several slices of points."""
    h = 0.02
    origin = np.array([-0.3, -0.3, -0.3])
    shape = (31, 31, 31)
    big = rng.uniform(-0.25, 0.25, (40, 3, 3))
    big[:5, 2] = big[:5, 0] + 1e-4 * (big[:5, 1] - big[:5, 0])  # slivers
    small = rng.uniform(-0.25, 0.25, (300, 1, 3)) + rng.uniform(-0.004, 0.004, (300, 3, 3))
    tris = np.concatenate([big, small])
    marked = np.zeros(shape, bool)
    rho = fieldmod._mark_surfaces(marked, tris, origin, h)
    assert 0 < rho <= fieldmod.SAMPLE_SPACING * h + 1e-5
    centres = origin + np.argwhere(marked) * h
    d = np.full(len(centres), np.inf)
    for t in tris:
        d = np.minimum(d, geo.point_triangle_distance(centres, t[0], t[1], t[2]))
    assert d.max() <= 0.5 * np.sqrt(3.0) * h + 1e-6
    k = rng.integers(0, len(tris), 4000)
    u = rng.random((4000, 2))
    u[u.sum(1) > 1] = 1 - u[u.sum(1) > 1]
    x = tris[k, 0] + u[:, :1] * (tris[k, 1] - tris[k, 0]) + u[:, 1:] * (tris[k, 2] - tris[k, 0])
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(centres).query(x)
    assert dist.max() <= rho + 0.5 * np.sqrt(3.0) * h + 1e-9


def test_region_arrays_cover_only_the_region_and_far_queries_stay_exact(rng):
    """With a region, the kernels' arrays hold only the triangles that meet it; queries
    beyond it (through the far grid and its own arrays) answer as a set without a region."""
    tris = rng.uniform(-2.0, 2.0, (400, 1, 3)) + rng.uniform(-0.1, 0.1, (400, 3, 3))
    owner = rng.integers(0, 3, len(tris))
    region = (np.array([-0.5, -0.5, -0.5]), np.array([0.5, 0.5, 0.5]))
    ts = TriangleSet(tris, owner, region=region)
    whole = TriangleSet(tris, owner)
    assert ts.far and ts._set.n == len(ts.near) < len(tris) and whole._set.n == len(tris)
    P = rng.uniform(-2.5, 2.5, (300, 3))
    Q = P + rng.normal(0, 0.2, (300, 3))
    R = rng.uniform(0.05, 0.6, 300)
    assert np.array_equal(ts.batch_distance(P, Q, R), whole.batch_distance(P, Q, R))
    assert np.array_equal(ts.batch_touch(P, Q, R), whole.batch_touch(P, Q, R))
    for p, q in zip(P[:20], Q[:20]):
        assert np.array_equal(ts.nearest_obstacles(p, q, 0.5, 3), whole.nearest_obstacles(p, q, 0.5, 3))
