"""The clips of a posture database, prepared once for search and mapping.

Search compares every path node with every clip frame, so the clip frames' point clouds
(:func:`humo.blend.alignment.point_clouds`) are computed once, at a search rate of about
``search_fps`` (CMU's 120 Hz subsampled to 30 Hz), and kept with the cumulative horizontal
root travel of each clip at its full rate (segments are filtered by how far the actor walks).

A clip whose last frame follows on its first as closely as its frames follow each other
(RMS point distance after planar alignment at most ``cyclic_steps`` median frame steps,
e.g. DeepMimic's looping walk; a take that merely starts and ends standing is not) is *cyclic*: it is unrolled
``loops`` times, each copy moved by the planar transform that puts its first frame on the
previous copy's last, so that a walk longer than one cycle can map onto it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np

from humo.blend.alignment import Centred, apply_planar, centre, paired_distance, point_clouds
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


@dataclass(frozen=True, eq=False)
class ClipIndex:
    clips: tuple[IndexedClip, ...]
    clouds: Centred          # search samples of every clip, one after another
    offsets: np.ndarray      # (C + 1,) where each clip's samples start in ``clouds``

    @property
    def n_samples(self) -> int:
        return int(self.offsets[-1])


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


def is_cyclic(model: HumanModel, q: np.ndarray, steps: float = 3.0) -> bool:
    """Whether clip q (F, 38) loops: its last frame is within ``steps`` median frame steps
    (RMS point distance, planar-aligned) of its first."""
    C = centre(point_clouds(model, q))
    head = Centred(C.h[:-1], C.z[:-1], C.centre[:-1], C.sq[:-1])
    tail = Centred(C.h[1:], C.z[1:], C.centre[1:], C.sq[1:])
    step = np.median(np.sqrt(paired_distance(head, tail)[0]))
    first = Centred(C.h[:1], C.z[:1], C.centre[:1], C.sq[:1])
    last = Centred(C.h[-1:], C.z[-1:], C.centre[-1:], C.sq[-1:])
    return bool(np.sqrt(paired_distance(first, last)[0][0]) <= steps * max(step, 1e-4))


def build_index(model: HumanModel, db: ClipDatabase, *, search_fps: float = 30.0,
                cyclic_steps: float = 3.0, loops: int = 4) -> ClipIndex:
    """Point clouds of every clip at about ``search_fps``, cyclic clips unrolled."""
    clips, clouds = [], []
    for k, c in enumerate(db.clips):
        q = np.asarray(c.q, float)
        if len(q) < 3:
            continue
        n_loops = 1
        if is_cyclic(model, q, cyclic_steps):
            n_loops = loops
            q = unroll(model, q, loops)
        step = max(int(round(c.fps / search_fps)), 1)
        frames = np.arange(0, len(q), step)
        dxy = np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1)
        travel = np.concatenate([[0.0], np.cumsum(dxy)])
        clips.append(IndexedClip(c.name, float(c.fps), q, travel, frames, n_loops, k))
        clouds.append(point_clouds(model, q[frames]))
    if not clips:
        P = np.zeros((0, len(model.body_names) + len(model.frames), 3))
    else:
        P = np.concatenate(clouds)
    offsets = np.concatenate([[0], np.cumsum([len(c.frames) for c in clips])]).astype(np.int64)
    return ClipIndex(tuple(clips), centre(P), offsets)
