"""Setup that follows the reachable region: the field and the narrow phase's grids cover only
the root's bounds grown by the body's reach, yet every answer stays exact, also for
configurations whose capsules leave that region (the far grid), with no field at all
(NoField) and with sparse grids.  The reference is the brute-force exact distance from every
capsule to every triangle."""
from __future__ import annotations

import logging

import numpy as np
import pytest
import trimesh

from humo import scene as scene_mod
from humo.collision import Checker, checker as checker_mod, field as field_mod, narrow
from humo.collision import geometry as geo
from humo.model.kinematics import capsules_soa, pose_soa

STREET = """\
name: street
bounds: {lo: [-0.3, -0.1, 0.85], hi: [0.3, 0.1, 1.1]}
obstacles:
  - {name: walls, type: mesh, file: walls.ply}
  - {name: beam, type: mesh, file: beam.ply}
  - {name: post, type: mesh, file: post.ply}
start: {posture: stand}
goal: {posture: stand, root: {x: 0.2}}
"""


def _walls() -> trimesh.Trimesh:
    """Two 60 m long, 2.5 m high walls 1.3 m apart (y = +-0.65), 0.5 m quads: 2,400
    triangles, open (a surface), of which only those near x = 0 are in reach."""
    xs, zs = np.linspace(-30, 30, 121), np.linspace(0, 2.5, 6)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    out = []
    for y in (-0.65, 0.65):
        V = np.stack([X.ravel(), np.full(X.size, y), Z.ravel()], 1)
        i, k = np.meshgrid(np.arange(120), np.arange(5), indexing="ij")
        v0 = (i * 6 + k).ravel()
        F = np.concatenate([np.stack([v0, v0 + 6, v0 + 7], 1), np.stack([v0, v0 + 7, v0 + 1], 1)])
        out.append(trimesh.Trimesh(V, F, process=False))
    return trimesh.util.concatenate(out)


@pytest.fixture(scope="module")
def street(tmp_path_factory, model):
    d = tmp_path_factory.mktemp("street")
    _walls().export(d / "walls.ply")
    beam = trimesh.creation.box(extents=[0.2, 1.3, 0.1])
    beam.apply_translation([0.5, 0.0, 1.75])
    trimesh.Trimesh(beam.vertices, beam.faces[2:]).export(d / "beam.ply")  # open: a surface
    # just beyond the field's box (bounds hi x 0.3 + reach 1.25 + 0.05): the field does not
    # sample it, the lower bounds near that face must still see it (DistanceField.gap)
    post = trimesh.creation.box(extents=[0.2, 0.2, 2.0])
    post.apply_translation([1.74, 0.0, 1.0])  # x from 1.64: the field's last centres are at 1.618
    trimesh.Trimesh(post.vertices, post.faces[2:]).export(d / "post.ply")
    (d / "street.yaml").write_text(STREET)
    sc = scene_mod.load(d / "street.yaml", model)
    return sc, sc.model(model), d


def _exact_clearance(sc, m, Q, cull: float = 3.0) -> np.ndarray:
    """min over capsules and triangles of (distance - radius) [m], brute force: (N,), exact
    where it is below cull - 1.5 m (configurations are taken in chunks along x, each against
    the triangles within ``cull`` of its roots in x; the body reaches 1.35 m from its root)."""
    tris = np.concatenate([np.asarray(o.mesh.triangles) for o in sc.obstacles])
    A, B = capsules_soa(m, pose_soa(m, Q))                      # (C, 3, N)
    r = np.asarray(m.capsule_radius, float)
    out = np.full(len(Q), np.inf)
    order = np.argsort(Q[:, 0])
    for part in np.array_split(order, 8):
        x0, x1 = Q[part, 0].min() - cull, Q[part, 0].max() + cull
        t = tris[(tris[:, :, 0].max(1) >= x0) & (tris[:, :, 0].min(1) <= x1)]
        a, ab, ac = (tuple(x[:, k][None, :] for k in range(3)) for x in (t[:, 0], t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]))
        for c in range(A.shape[0]):
            p = tuple(A[c, k, part][:, None] for k in range(3))
            d = tuple((B[c, k, part] - A[c, k, part])[:, None] for k in range(3))
            out[part] = np.minimum(out[part], np.sqrt(geo.seg_tri_sq(p, d, a, ab, ac).min(1)) - r[c])
    return out


def _configs(sc, m, rng, n: int, shift: float, x0: float = 0.0) -> np.ndarray:
    """n configurations near the start and goal, arms and legs swung, the root moved by x0
    and up to ``shift`` [m] along the street (beyond the bounds: capsules outside the region)."""
    base = np.where(rng.random((n, 1)) < 0.5, sc.start, sc.goal)
    dq = rng.normal(0.0, 0.5, (n, m.dof)) * rng.random((n, 1))
    dq[:, :3] = rng.normal(0.0, 0.1, (n, 3))
    dq[:, 0] += x0 + rng.uniform(-shift, shift, n)
    dq[:, 1] += rng.uniform(-0.3, 0.3, n)  # towards either wall
    dq[:, 3] = rng.uniform(-np.pi, np.pi, n)
    return np.clip(base + dq, m.lower, m.upper)


def test_only_the_region_is_set_up(street, tmp_path, caplog):
    sc, m, _ = street
    with caplog.at_level(logging.INFO, logger="humo.collision"):
        ch = Checker(sc, m, cache_dir=street[2] / "cache", h_min=0.02)
    assert ch.tri.far and len(ch.tri.near) < 0.1 * sc.triangle_count()  # the walls' far reaches left out
    assert ch.field.clipped == (True, False, False, True, False, True)  # the walls run on in x, both ways, and up
    lo, hi = ch.region
    assert np.all(ch.field.origin >= lo - 1e-9) and hi[0] - lo[0] < 4.0  # field: 0.6 m bounds + reach, not 60 m
    assert "meet the reachable region" in caplog.text
    # configurations whose root is in the bounds never leave the grids
    Q = _configs(sc, m, np.random.default_rng(1), 300, 0.0)
    Q[:, :3] = np.clip(Q[:, :3], *sc.bounds)
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="humo.collision"):
        ch.in_collision(Q)
        ch.edge_free(Q[:-1], Q[:-1] + 0.05 * (Q[1:] - Q[:-1]))
    assert "building a" not in caplog.text


@pytest.mark.parametrize("shift, x0", [(0.0, 0.0), (0.15, 1.4), (4.0, 0.0)])
def test_no_false_free_in_and_beyond_the_region(street, tmp_path, rng, shift, x0, caplog):
    """Roots in the bounds; the torso at the field's +x face, by the post beyond it; roots
    up to 4 m along the street."""
    sc, m, _ = street
    ch = Checker(sc, m, cache_dir=street[2] / "cache", h_min=0.02)
    Q = _configs(sc, m, rng, 300, shift, x0)
    exact = _exact_clearance(sc, m, Q)
    with caplog.at_level(logging.INFO, logger="humo.collision.narrow"):
        clr = ch.clearance(Q)
        hit = ch.in_collision(Q)
    assert (exact <= 0).sum() >= 40 and (exact > 0.02).sum() >= 40  # both kinds are sampled
    assert not np.any((exact <= 0.0) & ~hit)                          # no false "free"
    out = (exact > 0) & (exact < 1.5)
    assert np.allclose(clr[out], exact[out], atol=1e-7, rtol=0)        # exact clearance outside
    assert np.all(clr[exact <= 0] <= 1e-12)
    # and the same bits as a checker whose region covers the whole scene
    wide = pytest.MonkeyPatch.context()
    with wide as mp:
        mp.setattr(checker_mod, "REGION_PAD", 100.0)
        whole = Checker(sc, m, cache_dir=street[2] / "cache", h_min=0.02)
    assert not whole.tri.far
    assert np.array_equal(whole.in_collision(Q), hit)
    assert ("building a" in caplog.text) or shift == 0  # the root 4 m away: the far grid answers


def test_no_field_gives_the_same_answers(street, tmp_path, rng, monkeypatch, caplog):
    sc, m, _ = street
    ch = Checker(sc, m, cache_dir=street[2] / "cache", h_min=0.02)
    monkeypatch.setattr(field_mod, "MAX_SPACING", 0.001)
    with caplog.at_level(logging.INFO, logger="humo.collision.field"):
        bare = Checker(sc, m, cache_dir=street[2] / "cache", h_min=0.02)
    assert isinstance(bare.field, field_mod.NoField) and "no field" in caplog.text
    Q = _configs(sc, m, rng, 300, 1.0)
    assert np.array_equal(bare.in_collision(Q), ch.in_collision(Q))
    assert np.allclose(bare.clearance(Q), ch.clearance(Q), atol=1e-9)


def test_sparse_and_dense_grids_agree(rng, monkeypatch):
    tris = rng.uniform(-1.0, 1.0, (3000, 1, 3)) + rng.normal(0.0, 0.05, (3000, 3, 3))
    owner = np.zeros(len(tris), int)
    P, Q = rng.uniform(-1.2, 1.2, (500, 3)), rng.uniform(-1.2, 1.2, (500, 3))
    Q = P + 0.3 * (Q - P)
    R = rng.uniform(0.01, 0.3, 500)
    region = (np.array([-0.5, -0.5, -0.5]), np.array([0.6, 0.5, 0.5]))
    res = {}
    for ratio in (0, 10**12):  # every grid sparse, every grid dense
        monkeypatch.setattr(narrow, "SPARSE_RATIO", ratio)
        ts = narrow.TriangleSet(tris, owner, region=region)
        assert ts._fine.sparse == (ratio == 0) and ts.far
        res[ratio] = ts.batch_distance(P, Q, R), ts.batch_touch(P, Q, R)
    ref = narrow.TriangleSet(tris, owner).batch_distance(P, Q, R)  # no region: one grid of all
    assert np.array_equal(res[0][0], res[10**12][0]) and np.array_equal(res[0][1], res[10**12][1])
    assert np.allclose(res[0][0], ref, atol=0, rtol=0, equal_nan=False) or np.array_equal(res[0][0], ref)
    assert np.array_equal(res[0][1], ref <= R) and np.isfinite(ref).sum() > 50
    # a region that no triangle meets: an empty sparse grid, every answer from the far grid
    empty = narrow.TriangleSet(tris, owner, region=(np.array([5.0, 5, 5]), np.array([6.0, 6, 6])))
    assert len(empty.near) == 0
    assert np.array_equal(empty.batch_distance(P, Q, R), ref)
    inside = (np.array([[5.2, 5.2, 5.2]]), np.array([[5.5, 5.5, 5.5]]), np.array([0.1]))
    assert np.isinf(empty.batch_distance(*inside)).all() and not empty.batch_touch(*inside).any()
    monkeypatch.setattr(narrow, "SPARSE_RATIO", 8)
    grid = narrow._Grid(np.zeros(3), np.ones(3), np.zeros((0, 3)), np.zeros((0, 3)), 0.04)  # no triangles
    assert grid.sparse and grid.gather(grid.cells(np.zeros(3), np.ones(3))[0]).size == 0


HALL = """\
name: hall
bounds: {lo: [-0.3, -0.1, 0.85], hi: [0.3, 0.1, 1.1]}
obstacles:
  - {name: hall, type: mesh, file: hall.ply}
start: {posture: stand}
goal: {posture: stand, root: {x: 0.2}}
"""


def test_huge_triangles_cost_what_is_in_reach(tmp_path, model, rng):
    """A hall as architecture exports it: an 80 m wall 0.55 m to the side and an 80 m x 80 m
    ceiling at 2.3 m, two triangles each.  Sampled whole at 1 cm they need more than 10^8
    points; split to the field's box they cost a few thousand, and stay exact."""
    V = np.array([[-40, 0.55, 0], [40, 0.55, 0], [40, 0.55, 8], [-40, 0.55, 8],
                  [-40, -40, 2.3], [40, -40, 2.3], [40, 40, 2.3], [-40, 40, 2.3]], float)
    trimesh.Trimesh(V, [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], process=False).export(tmp_path / "hall.ply")
    (tmp_path / "hall.yaml").write_text(HALL)
    sc = scene_mod.load(tmp_path / "hall.yaml", model)
    m = sc.model(model)
    ch = Checker(sc, m, cache_dir=tmp_path / "cache", h_min=0.02)
    assert ch.field.capped and ch.field.seconds < 10.0
    f = ch.field
    pieces = field_mod.clip_to_box(np.asarray(sc.obstacles[0].mesh.triangles), f.origin - f.h,
                                   f.origin + (np.array(f.shape) - 1) * f.h + f.h)
    assert 10 < len(pieces) < 2000
    Q = _configs(sc, m, rng, 300, 0.3)
    Q[:, 2] += rng.uniform(0.0, 0.4, len(Q))  # up towards the ceiling
    exact = _exact_clearance(sc, m, Q)
    hit = ch.in_collision(Q)
    assert (exact <= 0).sum() >= 20 and (exact > 0.02).sum() >= 20
    assert not np.any((exact <= 0.0) & ~hit)
    out = (exact > 0) & (exact < 1.5)
    assert np.allclose(ch.clearance(Q)[out], exact[out], atol=1e-7, rtol=0)
