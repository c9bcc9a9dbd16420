"""RRT-Connect and shortcutting on a small space with a known answer: a point in the plane
among disc obstacles, checked at a fine resolution like the real spaces."""
import time

import numpy as np

from humo.plan.rrt import path_length, rrt_connect, shortcut

DISCS = np.array([[0.5, 0.5, 0.3], [0.2, 0.85, 0.12], [0.8, 0.15, 0.12]])


class Plane:
    dim = 2
    weights = np.ones(2)
    res = 0.01

    def valid(self, X):
        d = np.linalg.norm(X[:, None, :] - DISCS[None, :, :2], axis=-1) - DISCS[:, 2]
        return np.all(d > 0, axis=1) & np.all((X >= 0) & (X <= 1), axis=1)

    def sample(self, rng, n):
        X = rng.random((n, 2))
        return X[self.valid(X)]

    def check_line(self, xa, xb, max_len):
        d = float(np.abs(xb - xa).sum())
        L = min(d, max_len)
        n = max(int(np.ceil(L / self.res)), 1)
        pts = xa + (np.arange(1, n + 1) / n * (L / max(d, 1e-12)))[:, None] * (xb - xa)
        ok = self.valid(pts)
        k = int(np.argmin(ok)) if not ok.all() else n
        return pts[:k], bool(L >= d and k == n)

    def check_lines(self, XA, XB, max_len):
        limit = np.broadcast_to(np.asarray(max_len, float), (len(XA),))
        return [self.check_line(a, b, m) for a, b, m in zip(XA, XB, limit)]


def _valid_path(space, path):
    for a, b in zip(path[:-1], path[1:]):
        _, reached = space.check_line(a, b, np.inf)
        if not reached:
            return False
    return True


def test_finds_a_valid_path_around_the_obstacle():
    sp = Plane()
    start, goal = np.array([0.1, 0.1]), np.array([0.9, 0.9])
    assert not sp.check_line(start, goal, np.inf)[1]  # the straight line is blocked
    path, stats = rrt_connect(sp, start, goal, np.random.default_rng(0), deadline=time.perf_counter() + 10, step=0.1)
    assert path is not None
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    assert _valid_path(sp, path) and stats.nodes > 2
    short, taken = shortcut(sp, path, np.random.default_rng(1), deadline=time.perf_counter() + 5, attempts=100)
    assert _valid_path(sp, short)
    assert path_length(short, sp.weights) <= path_length(path, sp.weights) + 1e-12
    assert taken > 0


def test_same_seed_same_path():
    sp = Plane()
    a, _ = rrt_connect(sp, np.array([0.1, 0.1]), np.array([0.9, 0.9]), np.random.default_rng(5),
                       deadline=time.perf_counter() + 10, step=0.1)
    b, _ = rrt_connect(sp, np.array([0.1, 0.1]), np.array([0.9, 0.9]), np.random.default_rng(5),
                       deadline=time.perf_counter() + 10, step=0.1)
    assert a.tobytes() == b.tobytes()


def test_unreachable_goal_times_out():
    sp = Plane()
    t0 = time.perf_counter()
    path, stats = rrt_connect(sp, np.array([0.1, 0.1]), np.array([0.5, 0.5]), np.random.default_rng(0),
                              deadline=time.perf_counter() + 0.5, step=0.1)
    assert path is None and time.perf_counter() - t0 < 1.5



def test_local_targets_stay_near_the_tree_and_inside_the_bounds():
    """Local targets: a tree node moved by about ``step`` of the metric, clipped to the box."""
    from humo.plan.rrt import Tree, _local_target

    class Box(Plane):
        weights = np.array([1.0, 4.0])
        bounds = (np.zeros(2), np.ones(2))

    sp, rng = Box(), np.random.default_rng(0)
    tree = Tree.rooted(np.array([0.02, 0.5]))
    tree.add_chain(0, np.array([[0.5, 0.5], [0.98, 0.98]]))
    T = np.stack([_local_target(sp, tree, rng, 0.1) for _ in range(3000)])
    assert np.all(T >= 0) and np.all(T <= 1)
    d = np.min(np.abs(T[:, None, :] - tree.X[None, : tree.n, :]) @ sp.weights, axis=1)
    assert 0.05 < np.median(d) < 0.2                      # about one step from its node
    spread = np.std(T - tree.X[np.argmin(np.abs(T[:, None, :] - tree.X[None, : tree.n]).sum(-1), axis=1)], axis=0)
    assert spread[0] > 2.5 * spread[1]                    # heavier coordinates move less


def test_tree_nearest_matches_brute_force():
    """The k-d tree plus brute-forced tail gives the weighted-L1 nearest node, while the tree
    grows past several rebuilds and when the metric weights change."""
    from humo.plan.rrt import Tree

    rng = np.random.default_rng(3)
    tree = Tree.rooted(rng.random(6))
    w = rng.random(6) + 0.1
    for k in range(60):
        tree.add_chain(int(rng.integers(tree.n)), rng.random((int(rng.integers(1, 200)), 6)))
        T = rng.random((24, 6))
        weights = w if k < 40 else w[::-1]
        brute = np.argmin(np.abs(tree.X[: tree.n][None] - T[:, None]) @ weights, axis=1)
        np.testing.assert_array_equal(tree.nearest_many(T, weights), brute)
    assert tree._indexed > 1000  # the index was used, not only the brute force
