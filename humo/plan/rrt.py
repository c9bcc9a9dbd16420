"""Bidirectional RRT-Connect and path shortcutting over a :class:`Space`.

The space hides what a state is (18 lower-body DOFs with the feet held, or a path parameter
plus one component's joints) and how a straight move between two states is checked: its
``check_line`` discretises the move at the collision resolution, projects the points onto the
constraints (feet, balance) and returns the valid prefix, all in one batched call.  The tree
search itself is sequential, but each extension costs a handful of vectorised calls.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


class Space(Protocol):
    dim: int
    weights: np.ndarray  # (d,) metric weights: distance = weights . |dx|

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, d) states drawn from the space (already projected and valid where possible)."""

    def check_line(self, xa: np.ndarray, xb: np.ndarray, max_len: float) -> tuple[np.ndarray, bool]:
        """Valid states (m, d) along the move from xa towards xb (xa excluded), at most
        ``max_len`` long; and whether xb itself was reached."""

    def check_lines(self, XA: np.ndarray, XB: np.ndarray, max_len) -> list[tuple[np.ndarray, bool]]:
        """:meth:`check_line` of k moves XA (k, d) -> XB (k, d) in one batch; ``max_len`` a
        number or one per move (k,)."""


@dataclass
class Tree:
    """A search tree: nodes X[:n] (capacity, d), parent[:n] (-1 for the root).

    Nearest-neighbour queries (weighted L1) use a k-d tree over the first ``_indexed`` nodes
    and a brute-force pass over the ones added since; the index is rebuilt when that tail
    grows past an eighth of the tree (and 256 nodes), so the brute force stays small while the
    rebuilds cost O(n log n) per doubling.  On More Bending's 25,000-node trees the brute
    force over every node was a fifth of the search."""

    X: np.ndarray
    parent: np.ndarray
    n: int = 1
    _index: object = field(default=None, repr=False)
    _indexed: int = 0
    _index_weights: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def rooted(cls, x: np.ndarray, capacity: int = 1024) -> "Tree":
        X = np.empty((capacity, len(x)))
        X[0] = x
        return cls(X, np.full(capacity, -1, dtype=np.int64))

    def add_chain(self, start: int, states: np.ndarray) -> int:
        """Append states as a chain hanging from node ``start``; returns the last index."""
        m = len(states)
        if self.n + m > len(self.X):
            cap = max(2 * len(self.X), self.n + m)
            self.X = np.concatenate([self.X, np.empty((cap - len(self.X), self.X.shape[1]))])
            self.parent = np.concatenate([self.parent, np.full(cap - len(self.parent), -1, dtype=np.int64)])
        idx = np.arange(self.n, self.n + m)
        self.X[idx] = states
        self.parent[idx] = np.concatenate([[start], idx[:-1]])
        self.n += m
        return int(idx[-1])

    def nearest(self, x: np.ndarray, weights: np.ndarray) -> int:
        return int(self.nearest_many(np.asarray(x)[None], weights)[0])

    def nearest_many(self, T: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """(k,) nearest node of each target T (k, d), weighted L1 (the lowest index on ties
        within the tail; the k-d tree's choice among exact ties in the indexed part)."""
        w = np.asarray(weights, float)
        tail = self.n - self._indexed
        if self._index_weights is None or not np.array_equal(w, self._index_weights) \
                or tail > max(256, self.n // 8):
            self._reindex(w)
        best = np.full(len(T), np.inf)
        arg = np.zeros(len(T), dtype=np.int64)
        if self._indexed:
            d, i = self._index.query(T * w, k=1, p=1)
            best, arg = np.asarray(d, float), np.asarray(i, np.int64)
        if self.n > self._indexed:
            X = self.X[self._indexed: self.n]
            dt = np.abs(X[None, :, :] - T[:, None, :]) @ w  # (k, tail)
            j = np.argmin(dt, axis=1)
            dj = dt[np.arange(len(T)), j]
            closer = dj < best
            arg = np.where(closer, j + self._indexed, arg)
        return arg

    def _reindex(self, w: np.ndarray) -> None:
        from scipy.spatial import cKDTree

        if self.n < 256:  # small trees: brute force alone
            self._index, self._indexed, self._index_weights = None, 0, w
            return
        self._index = cKDTree(self.X[: self.n] * w, leafsize=16, balanced_tree=False, compact_nodes=False)
        self._indexed, self._index_weights = self.n, w

    def path_to(self, i: int) -> np.ndarray:
        out = []
        while i >= 0:
            out.append(i)
            i = int(self.parent[i])
        return self.X[out[::-1]]


@dataclass
class SearchStats:
    iterations: int = 0
    samples: int = 0
    nodes: int = 0
    seconds: float = 0.0
    extras: dict = field(default_factory=dict)


def rrt_connect(space: Space, x_start: np.ndarray, x_goal: np.ndarray, rng: np.random.Generator, *,
                deadline: float, step: float, goal_bias: float = 0.05, batch: int = 128,
                parallel: int = 24, max_iterations: int | None = None, local_bias: float = 0.25,
                progress=None, resume: dict | None = None) -> tuple[np.ndarray | None, SearchStats]:
    """Search a path from x_start to x_goal (both (d,), valid).

    Each iteration grows the active tree in one batched line check: towards ``parallel``
    random targets (every extension at most ``step`` long in the space's metric [m]) and,
    unbounded, towards each node the other tree added in the previous iteration (the
    *connection* of RRT-Connect: reaching one ends the search); the trees then swap roles, so
    the new extensions are connected to in the next iteration, in the other tree's batch.  One
    checker call per iteration instead of two: a call costs about as much as a hundred
    configurations.  Returns (path (m, d), stats), or (None, stats) after ``max_iterations``
    extensions or when the deadline (a ``time.perf_counter()`` value) passes.  With an
    extension budget the result depends only on the generator's state.

    Targets: the other tree's root with probability ``goal_bias``; with ``local_bias`` a node
    of the active tree displaced by a random move about ``step`` long (so a tree that starts
    in a narrow pocket, such as hands under a seat, grows out of it instead of waiting for a
    uniform sample that happens to fall in the pocket's mouth); else a sample of the space.

    ``resume``: the ``stats.extras["state"]`` of an earlier unsuccessful call on the same
    space and endpoints; the search goes on from its trees (``max_iterations`` counts the
    earlier iterations too), so a larger budget continues a search instead of restarting it.
    """
    t0 = time.perf_counter()
    stats = SearchStats()
    if resume is None:
        # Try the straight line first: many sub-problems are that easy.
        states, reached = space.check_line(x_start, x_goal, np.inf)
        if reached:
            stats.nodes = len(states) + 1
            stats.seconds = time.perf_counter() - t0
            return np.concatenate([x_start[None], states]), stats
        ta, tb = Tree.rooted(x_start), Tree.rooted(x_goal)
        a_is_start = True
        pool = np.empty((0, len(x_start)))
        pending = np.zeros(0, dtype=np.int64)  # nodes of tb that ta is to connect to
    else:
        ta, tb, a_is_start, pool = resume["ta"], resume["tb"], resume["a_is_start"], resume["pool"]
        pending = resume["pending"]
    total = 0 if resume is None else resume["iterations"]  # iterations of this search, resumed ones too
    while time.perf_counter() < deadline and (max_iterations is None or total < max_iterations):
        targets = []
        for _ in range(parallel):
            r = rng.random()
            if r < goal_bias:
                targets.append(tb.X[0])
                continue
            if r < goal_bias + local_bias:
                targets.append(_local_target(space, ta, rng, step))
                continue
            if len(pool) == 0:
                pool = space.sample(rng, batch)
                stats.samples += len(pool)
                if len(pool) == 0:
                    continue
            targets.append(pool[0])
            pool = pool[1:]
        if not targets and not len(pending):
            continue
        stats.iterations += len(targets)
        total += len(targets)
        T = np.stack(targets) if targets else np.empty((0, ta.X.shape[1]))
        E = tb.X[pending]
        # Connections first in the batch (their results are read first), then extensions;
        # both from the nearest nodes of ta before either adds any.
        goal = np.concatenate([E, T])
        near = ta.nearest_many(goal, space.weights)
        limit = np.concatenate([np.full(len(E), np.inf), np.full(len(T), step)])
        results = space.check_lines(ta.X[near], goal, limit)
        for i in range(len(E)):
            states, reached = results[i]
            head = int(near[i])
            if reached:
                if len(states) > 1:
                    head = ta.add_chain(head, states[:-1])
                pa = ta.path_to(head)
                pb = tb.path_to(int(pending[i]))[::-1]
                path = np.concatenate([pa, pb])
                if not a_is_start:
                    path = path[::-1]
                stats.nodes = ta.n + tb.n
                stats.seconds = time.perf_counter() - t0
                return path, stats
            if len(states):
                ta.add_chain(head, states)
        new_nodes = []
        for i in range(len(E), len(goal)):
            states, _ = results[i]
            if len(states):
                new_nodes.append(ta.add_chain(int(near[i]), states))
        pending = np.asarray(new_nodes, dtype=np.int64)  # the other tree connects to them next
        ta, tb = tb, ta
        a_is_start = not a_is_start
        if progress is not None:
            progress(ta.n + tb.n)
    stats.nodes = ta.n + tb.n
    stats.seconds = time.perf_counter() - t0
    stats.extras["state"] = {"ta": ta, "tb": tb, "a_is_start": a_is_start, "pool": pool, "pending": pending,
                             "iterations": total}
    return None, stats


def _local_target(space: Space, tree: Tree, rng: np.random.Generator, step: float) -> np.ndarray:
    """A random node of ``tree`` moved by a Gaussian step of about ``step`` metres of body
    travel (each coordinate scaled by its metric weight), clipped to the space's bounds."""
    x = tree.X[rng.integers(tree.n)]
    d = len(x)
    w = np.maximum(np.asarray(space.weights, float), 1e-9)
    y = x + rng.normal(size=d) * (step / (w * np.sqrt(d)))
    lo, hi = getattr(space, "bounds", (None, None))
    return y if lo is None else np.clip(y, lo, hi)


def path_length(path: np.ndarray, weights: np.ndarray) -> float:
    return float((np.abs(np.diff(path, axis=0)) @ weights).sum())


def shortcut(space: Space, path: np.ndarray, rng: np.random.Generator, *, deadline: float,
             attempts: int = 60, batch: int = 8) -> tuple[np.ndarray, int]:
    """Random shortcutting: replace the piece between two random path states by the direct
    move when the space accepts it (same checks as planning) and it is shorter.  The
    ``attempts`` are made ``batch`` at a time: one batched line check per round, then the
    accepted moves that do not overlap are applied, largest saving first.  Returns the new
    path and the number of shortcuts taken."""
    taken = 0
    for _ in range(-(-attempts // batch)):
        if len(path) < 3 or time.perf_counter() > deadline:
            break
        pairs = np.sort(np.stack([rng.choice(len(path), size=2, replace=False) for _ in range(batch)]), axis=1)
        pairs = pairs[pairs[:, 1] - pairs[:, 0] >= 2]
        if not len(pairs):
            continue
        lines = space.check_lines(path[pairs[:, 0]], path[pairs[:, 1]], np.inf)
        seg = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path, axis=0)) @ space.weights)])
        found = []
        for (i, j), (states, reached) in zip(pairs, lines):
            if not reached:
                continue
            direct = path_length(np.concatenate([path[i:i + 1], states]), space.weights)
            gain = seg[j] - seg[i] - direct
            if gain > 1e-9:
                found.append((gain, int(i), int(j), states))
        used = np.zeros(len(path), bool)
        chosen = []
        for gain, i, j, states in sorted(found, key=lambda f: -f[0]):
            if not used[i:j + 1].any():
                used[i:j + 1] = True
                chosen.append((i, j, states))
        for i, j, states in sorted(chosen, key=lambda c: -c[1]):  # from the end: indices stay valid
            path = np.concatenate([path[: i + 1], states, path[j + 1:]])
            taken += 1
    return path, taken
