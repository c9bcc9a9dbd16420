"""The checker's setup forms the triangles' boxes slice by slice (no (T, 3) boxes of every
triangle) and fills the triangles in place: the same values as the whole-array forms."""
from __future__ import annotations

import tracemalloc

import numpy as np
import trimesh

from humo.collision import geometry as geo
from humo.collision.checker import _scene_triangles
from humo.collision.narrow import TriangleSet
from humo.scene.schema import Obstacle


def _tris(rng, n):
    c = rng.uniform(-2.0, 2.0, (n, 1, 3))
    return c + rng.normal(0.0, 0.05, (n, 3, 3))


def test_sliced_boxes_equal_the_whole(rng, monkeypatch):
    monkeypatch.setattr(geo, "BOX_SLICE", 1000)  # several slices and a short last one
    t = _tris(rng, 4321)
    lo, hi = geo.tri_bounds(t)
    ids = np.sort(rng.choice(len(t), 2500, replace=False))
    for got, want in zip(geo.tri_bounds_of(t, ids), (lo[ids], hi[ids])):
        np.testing.assert_array_equal(got, want)
    for got, want in zip(geo.tri_bounds_of(t), (lo, hi)):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(geo.tri_extent(t)[0], lo.min(0))
    np.testing.assert_array_equal(geo.tri_extent(t)[1], hi.max(0))
    blo, bhi = np.array([-0.5, -1.0, -0.3]), np.array([1.0, 0.7, 0.4])
    np.testing.assert_array_equal(geo.tris_meeting(t, blo, bhi),
                                  np.flatnonzero(np.all((hi >= blo) & (lo <= bhi), axis=1)))
    assert len(geo.tris_meeting(t[:0], blo, bhi)) == 0


def test_triangle_set_without_boxes_equals_with(rng):
    t = _tris(rng, 3000)
    owner = np.zeros(len(t), np.int32)
    region = (np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.5, 1.0]))
    a = TriangleSet(t, owner, region=region, bounds=geo.tri_bounds(t))
    b = TriangleSet(t, owner, region=region)
    np.testing.assert_array_equal(a.near, b.near)
    np.testing.assert_array_equal(a.lo, b.lo)
    np.testing.assert_array_equal(a.hi, b.hi)
    for ga, gb in zip(a.grids, b.grids):  # fine, then the coarse grid formed on first use
        assert ga.g == gb.g
        for k, v in ga.arrays().items():
            np.testing.assert_array_equal(v, gb.arrays()[k])
    P, Q = rng.uniform(-0.8, 0.8, (50, 3)), rng.uniform(-0.8, 0.8, (50, 3))
    np.testing.assert_array_equal(a.batch_distance(P, Q, np.full(50, 0.3)), b.batch_distance(P, Q, np.full(50, 0.3)))


def test_scene_triangles_in_place(rng):
    meshes = [trimesh.creation.icosphere(subdivisions=s) for s in (5, 3, 6)]
    obs = [Obstacle(name=str(k), kind="sphere", mesh=m, watertight=True) for k, m in enumerate(meshes)]
    want = np.concatenate([m.vertices[m.faces] for m in meshes])
    tracemalloc.start()
    try:
        got = _scene_triangles(obs)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(got, want)
    assert peak < 1.5 * want.nbytes  # one array, not per-obstacle copies and their concatenation


def test_grid_built_in_slices_equals_one_pass(rng, monkeypatch):
    from humo.collision import narrow

    t = _tris(rng, 5000)
    lo, hi = geo.tri_bounds(t)
    box = (lo.min(0), hi.max(0))
    whole = narrow._Grid(*box, lo, hi, 0.2).arrays()
    monkeypatch.setattr(narrow, "SLICE", 777)  # several slices of triangles, a short last one
    sliced = narrow._Grid(*box, lo, hi, 0.2).arrays()
    assert whole.keys() == sliced.keys()
    for k in whole:
        np.testing.assert_array_equal(whole[k], sliced[k])


def test_touch_answers_do_not_depend_on_the_pass_size(rng, monkeypatch):
    from humo.collision import narrow

    t = _tris(rng, 4000)
    ts = TriangleSet(t, np.zeros(len(t), np.int32))
    P = rng.uniform(-2.0, 2.0, (3000, 3))
    Q = P + rng.normal(0.0, 0.1, (3000, 3))
    R = rng.uniform(0.01, 0.2, 3000)
    want = ts.batch_touch(P, Q, R)
    assert 0 < want.sum() < len(want)
    for pairs, first in ((50, 1), (10**9, 4096)):  # tiny passes; one pass of every segment
        monkeypatch.setattr(narrow, "TOUCH_PAIRS", pairs)
        monkeypatch.setattr(narrow, "TOUCH_FIRST", first)
        monkeypatch.setattr(narrow, "TOUCH_ITEMS", 10**6 if pairs > 10**6 else 2048)
        np.testing.assert_array_equal(ts.batch_touch(P, Q, R), want)
