"""The clips of a posture database, prepared once for search and mapping.

Search compares every path node with every clip frame, so the clip frames' point clouds
(:func:`humo.blend.alignment.point_clouds`) are computed once, at a search rate of about
``search_fps`` (CMU's 120 Hz subsampled to 30 Hz), and kept with the cumulative horizontal
root travel and heading of each clip at its full rate (segments are filtered by how far the
actor walks and turns)
and the cumulative body motion along the search samples (the sum of the aligned distances
between consecutive samples; an act's segments are filtered by it).

A clip whose last frame follows on its first as closely as its frames follow each other
(RMS point distance after planar alignment at most ``cyclic_steps`` median frame steps,
e.g. DeepMimic's looping walk; a take that merely starts and ends standing is not) is *cyclic*: it is unrolled
``loops`` times, each copy moved by the planar transform that puts its first frame on the
previous copy's last, so that a walk longer than one cycle can map onto it.  The median
frame step is taken over at most ``pairs`` (64) pairs of consecutive full-rate frames spread
evenly over the clip (in the index: search samples and the frame after each): a median of a
few dozen steps is as good a scale as one of thousands, at a fraction of the point clouds.

Building the index is the costly part of a search (a few hundred thousand points), so
:func:`build_index` keeps the last few indices it built, keyed by the database and model
objects (alive, identical) and the settings: mapping the phases of one path, or several
paths against one database in one process, builds it once.
"""
from __future__ import annotations

import functools
import weakref
from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np

from humo.blend.alignment import (Centred, Flat, apply_planar, centre, flat, paired_distance, paired_sq_distance,
                                  point_clouds)
from humo.model.skeleton import HumanModel


class ClipLike(Protocol):
    name: str
    fps: float
    q: np.ndarray  # (F, 38)


class ClipDatabase(Protocol):
    """What mapping needs of a posture database (:class:`humo.mocap.database.PostureDB`)."""

    clips: Sequence[ClipLike]


@dataclass(frozen=True, eq=False)
class IndexedClip:
    name: str
    fps: float               # full rate [Hz]
    q: np.ndarray            # (F, 38) full rate (unrolled when cyclic)
    travel: np.ndarray       # (F,) cumulative horizontal root travel [m]
    frames: np.ndarray       # (S,) full-rate frame numbers of the search samples
    loops: int               # 1, or the copies of a cyclic clip
    source: int              # index of the clip in the database

    @functools.cached_property
    def heading(self) -> np.ndarray:
        """(F,) root heading (yaw) unwrapped along the clip [rad] (on first use: the heading
        preference is optional)."""
        return np.unwrap(self.q[:, 3])


@dataclass(frozen=True, eq=False)
class ClipIndex:
    clips: tuple[IndexedClip, ...]
    clouds: Centred          # search samples of every clip, one after another
    offsets: np.ndarray      # (C + 1,) where each clip's samples start in ``clouds``
    effort: np.ndarray       # (S_total,) cumulative body motion [m] along each clip's samples
    flat: Flat               # ``clouds`` laid out for distance matrices

    @property
    def n_samples(self) -> int:
        return int(self.offsets[-1])


def rows(C: Centred, sl) -> Centred:
    """The rows ``sl`` (a slice or an index array) of centred clouds."""
    return Centred(C.h[sl], C.z[sl], C.centre[sl], C.sq[sl])


def unroll(model: HumanModel, q: np.ndarray, loops: int) -> np.ndarray:
    """A cyclic clip (F, 38) repeated ``loops`` times, each copy continuing where the last
    ended: (loops * (F - 1) + 1, 38)."""
    out = [q]
    cloud0 = centre(point_clouds(model, q[:1]))
    for _ in range(loops - 1):
        prev = out[-1][-1:]
        _, theta, t = paired_distance(centre(point_clouds(model, prev)), cloud0)
        copy = apply_planar(q[1:], np.full(len(q) - 1, theta[0]), np.repeat(t, len(q) - 1, axis=0))
        out.append(copy)
    return np.concatenate(out)


_PAIRS = 64  # pairs of consecutive frames for a clip's median frame step


def _heads(frames: np.ndarray, n: int, pairs: int) -> np.ndarray:
    """Up to ``pairs`` of ``frames`` (sorted), spread evenly, each with a next frame in a clip of n."""
    heads = frames[frames < n - 1]
    return heads[np.unique(np.linspace(0, len(heads) - 1, min(pairs, len(heads))).round().astype(int))]


def _loops(C: Centred, firsts: np.ndarray, lasts: np.ndarray, heads: np.ndarray, nexts: np.ndarray,
           counts: np.ndarray, steps: float) -> np.ndarray:
    """(n_clips,) bool: whether each clip loops (see the module docstring), from rows of C: each
    clip's first and last frame (firsts, lasts (n_clips,)) and ``counts`` of its pairs of
    consecutive frames (heads, nexts (sum counts,), clip after clip)."""
    step = np.sqrt(paired_sq_distance(rows(C, heads), rows(C, nexts)))
    median = np.array([np.median(x) for x in np.split(step, np.cumsum(counts)[:-1])])
    ends = np.sqrt(paired_sq_distance(rows(C, firsts), rows(C, lasts)))
    return ends <= steps * np.maximum(median, 1e-4)


def is_cyclic(model: HumanModel, q: np.ndarray, steps: float = 3.0, pairs: int = _PAIRS) -> bool:
    """Whether clip q (F, 38) loops: its last frame is within ``steps`` median frame steps
    (RMS point distance, planar-aligned; the median over ``pairs`` spread pairs) of its first."""
    q = np.asarray(q, float)
    n = len(q)
    heads = _heads(np.arange(n), n, pairs)
    m = len(heads)
    C = centre(point_clouds(model, q[np.concatenate([[0, n - 1], heads, heads + 1])]))
    return bool(_loops(C, np.array([0]), np.array([1]), 2 + np.arange(m), 2 + m + np.arange(m), np.array([m]),
                       steps)[0])


_CACHE: list[tuple[weakref.ref, weakref.ref, tuple, ClipIndex]] = []
_CACHE_SIZE = 4


def clear_cache() -> None:
    """Forget the indices :func:`build_index` keeps (a benchmark times a build from scratch)."""
    _CACHE.clear()


def build_index(model: HumanModel, db: ClipDatabase, *, search_fps: float = 30.0,
                cyclic_steps: float = 3.0, loops: int = 4, cache: bool = True) -> ClipIndex:
    """Point clouds of every clip at about ``search_fps``, cyclic clips unrolled (kept for
    the same live ``db`` and ``model`` objects and settings when ``cache``)."""
    key = (float(search_fps), float(cyclic_steps), int(loops))
    if cache:
        for rdb, rmodel, k, index in _CACHE:
            if rdb() is db and rmodel() is model and k == key:
                return index
    index = _build(model, db, search_fps, cyclic_steps, loops)
    if cache:
        try:
            entry = (weakref.ref(db), weakref.ref(model), key, index)
        except TypeError:  # an object without weak references is not cached
            return index
        _CACHE[:] = [e for e in _CACHE if e[0]() is not None and e[1]() is not None][-(_CACHE_SIZE - 1):]
        _CACHE.append(entry)
    return index


def _build(model: HumanModel, db: ClipDatabase, search_fps: float, cyclic_steps: float,
           loops: int) -> ClipIndex:
    raw = [(k, c, np.asarray(c.q, float)) for k, c in enumerate(db.clips)]
    raw = [(k, c, q) for k, c, q in raw if len(q) >= 3]
    sample = [np.arange(0, len(q), max(int(round(c.fps / search_fps)), 1)) for _, c, q in raw]
    # One batch of point clouds: every clip's search samples, then the frames the cyclic test
    # needs besides them (its last frame, and the frame after each of up to 64 samples).
    extra = []
    for (_, _, q), fr in zip(raw, sample):
        heads = _heads(fr, len(q), _PAIRS)
        extra.append((heads, np.concatenate([[len(q) - 1], heads + 1])))
    Q = [q[fr] for (_, _, q), fr in zip(raw, sample)] + [q[e] for (_, _, q), (_, e) in zip(raw, extra)]
    P = point_clouds(model, np.concatenate(Q)) if raw else np.zeros((0, len(model.body_names) + len(model.frames), 3))
    C = centre(P)
    offsets = np.concatenate([[0], np.cumsum([len(fr) for fr in sample])]).astype(np.int64)
    # The cyclic test of every clip at once.
    at = int(offsets[-1]) + np.concatenate([[0], np.cumsum([len(e) for _, e in extra])]).astype(np.int64)
    heads = [offsets[i] + np.searchsorted(fr, h) for i, (fr, (h, _)) in enumerate(zip(sample, extra))]
    nexts = [at[i] + 1 + np.arange(len(h)) for i, (h, _) in enumerate(extra)]
    loops_of = _loops(C, offsets[:-1], at[:-1], np.concatenate(heads).astype(np.int64),
                      np.concatenate(nexts).astype(np.int64), np.array([len(h) for h, _ in extra]),
                      cyclic_steps) if raw else np.zeros(0, bool)
    clips, clouds = [], []
    for c_i, ((k, c, q), fr) in enumerate(zip(raw, sample)):
        here = rows(C, slice(offsets[c_i], offsets[c_i + 1]))
        cyclic = bool(loops_of[c_i])
        n_loops = 1
        if cyclic:
            n_loops = loops
            q = unroll(model, q, loops)
            fr = np.arange(0, len(q), fr[1] - fr[0] if len(fr) > 1 else 1)
            here = centre(point_clouds(model, q[fr]))
        dxy = np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1)
        travel = np.concatenate([[0.0], np.cumsum(dxy)])
        clips.append(IndexedClip(c.name, float(c.fps), q, travel, fr, n_loops, k))
        clouds.append(here)
    if clips and any(c.loops > 1 for c in clips):
        C = Centred(*(np.concatenate([getattr(x, f) for x in clouds]) for f in Centred._fields))
        offsets = np.concatenate([[0], np.cumsum([len(c.frames) for c in clips])]).astype(np.int64)
    else:
        C = rows(C, slice(0, int(offsets[-1])))
    # Body motion between consecutive samples, cumulated per clip (0 at each clip's start).
    steps = np.sqrt(paired_sq_distance(rows(C, slice(1, None)), rows(C, slice(None, -1)))) if len(C.sq) > 1 \
        else np.zeros(0)
    steps = np.concatenate([[0.0], steps])[:len(C.sq)]
    steps[offsets[:-1][offsets[:-1] < len(steps)]] = 0.0
    effort = np.cumsum(steps)
    if len(effort):
        effort -= np.repeat(effort[offsets[:-1]], np.diff(offsets))
    return ClipIndex(tuple(clips), C, offsets, effort, flat(C))
