"""Search and mapping (paper "Search and Mapping"): find the mocap clip segment that best
matches the planned path M, and a constrained time warp f from M's nodes onto it.

1. Every clip frame is compared with M's nodes by the invariant metric
   (:mod:`humo.blend.alignment`).  Clips with at least ``min_matches`` frames closer than
   ``match_threshold`` to some node are candidates.
2. In a candidate clip, segments [a, b] whose ends match M's ends (a near M(0), b near M(end),
   the best few of each) are kept.
3. For each segment a time warp f is fitted by Levenberg-Marquardt: f(0) = a, f(|M|-1) = b,
   monotone, each step within [0.8, 1.2] (b - a) / (|M| - 1) (steps are parametrised through a
   logistic so that the slope bounds hold by construction; the end constraint is a heavily
   weighted residual, then met exactly by a final rescaling that stays inside the bounds).
   The energy is E = Σ_t d(M(t), C(f(t))) with C interpolated between frames.
4. The segment of least energy gives M its timing (t = (f - a) / fps) and the mapped mocap
   postures q_m(t) = C(f(t)), aligned onto M's nodes by each node's optimal planar transform.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from humo.blend.alignment import Centred, apply_planar, centre, distance_matrix, paired_distance, point_clouds
from humo.errors import HumoError
from humo.model.skeleton import HumanModel
from humo.motion.path import Path


class MappingFailed(HumoError):
    """No clip of the database matches the path (exit 1: no answer within the limits)."""

    exit_code = 1


@dataclass(frozen=True)
class MappingConfig:
    nodes: int = 48                 # |M|: path nodes used for matching
    clip_fps: float = 30.0          # clips are compared at this rate (CMU is 120 fps)
    match_threshold: float = 0.15   # [m] RMS point distance of a "matching" frame
    min_matches: int = 3
    ends_per_clip: int = 4          # best start and end frames tried per clip
    max_segments: int = 24          # segments given to the time-warp fit
    min_seconds: float = 0.4        # segment duration bounds [s]
    max_seconds: float = 20.0
    slope: tuple[float, float] = (0.8, 1.2)


@dataclass(frozen=True)
class Mapping:
    clip: int                 # index into the database's clips
    clip_name: str
    start: float              # clip frame (original rate) of M(0)
    end: float                # clip frame of M(end)
    warp: np.ndarray          # (n,) clip frame of each node
    node_s: np.ndarray        # (n,) path parameter of each node
    energy: float             # Σ RMS distance [m] over nodes
    fps: float                # clip frame rate [Hz]
    candidates: int           # segments fitted
    clips_considered: int
    stats: dict = field(default_factory=dict)

    def times(self, s: np.ndarray) -> np.ndarray:
        """Seconds at path parameters s (T,), from the warp."""
        return (np.interp(s, self.node_s, self.warp) - self.start) / self.fps


def map_path(model: HumanModel, q: np.ndarray, s: np.ndarray, clips, cfg: MappingConfig | None = None) -> Mapping:
    """Map a path (frames q (T, 38) at parameters s (T,)) onto the best clip segment.

    ``clips``: a sequence of objects with ``name``, ``fps`` and ``q`` (F, 38) (the posture
    database's retargeted clips)."""
    cfg = cfg or MappingConfig()
    path = Path(q, s, 1.0)
    node_s = np.linspace(0.0, 1.0, min(cfg.nodes, len(q)))
    M = centre(point_clouds(model, path.at(node_s)))
    n = len(node_s)
    segments = []
    considered = 0
    for ci, clip in enumerate(clips):
        step = max(int(round(clip.fps / cfg.clip_fps)), 1)
        frames = np.arange(0, clip.q.shape[0], step)
        if len(frames) < 3:
            continue
        C = centre(point_clouds(model, clip.q[frames]))
        D = np.sqrt(distance_matrix(M, C))  # (n, F) RMS [m]
        if (D.min(axis=0) < cfg.match_threshold).sum() < cfg.min_matches:
            continue
        considered += 1
        starts = np.argsort(D[0])[: cfg.ends_per_clip]
        ends = np.argsort(D[-1])[: cfg.ends_per_clip]
        for a in starts:
            for b in ends:
                dur = (frames[b] - frames[a]) / clip.fps
                if not cfg.min_seconds <= dur <= cfg.max_seconds:
                    continue
                segments.append((D[0, a] + D[-1, b], ci, int(frames[a]), int(frames[b])))
    if not segments:
        raise MappingFailed(f"no clip segment matches the path's start and end (of {len(clips)} clips, "
                            f"{considered} had {cfg.min_matches}+ frames within {cfg.match_threshold} m)")
    segments.sort(key=lambda x: x[0])
    best = None
    for _, ci, a, b in segments[: cfg.max_segments]:
        warp, energy = fit_warp(model, M, clips[ci], a, b, n, cfg.slope)
        if best is None or energy < best[0]:
            best = (energy, ci, a, b, warp)
    energy, ci, a, b, warp = best
    clip = clips[ci]
    return Mapping(ci, clip.name, float(a), float(b), warp, node_s, float(energy), float(clip.fps),
                   min(len(segments), cfg.max_segments), considered)


def fit_warp(model: HumanModel, M: Centred, clip, a: int, b: int, n: int,
             slope: tuple[float, float]) -> tuple[np.ndarray, float]:
    """Levenberg-Marquardt time warp of n nodes onto clip frames [a, b] -> (warp (n,), energy)."""
    mean = (b - a) / (n - 1)
    lo, hi = slope[0] * mean, slope[1] * mean
    # Clip points on a fine grid over the segment; C(f) is interpolated from it.
    grid = np.arange(a, b + 1)
    P = point_clouds(model, clip.q[grid])

    def warp_of(u):
        steps = lo + (hi - lo) / (1.0 + np.exp(-u))
        return a + np.concatenate([[0.0], np.cumsum(steps)])

    def residuals(u):
        f = warp_of(u)
        r = _node_distances(M, P, f - a)
        return np.concatenate([r, [10.0 * (f[-1] - b) / max(mean, 1e-9)]])

    u0 = np.zeros(n - 1)  # uniform warp
    sol = least_squares(residuals, u0, method="lm", max_nfev=40 * n)
    f = warp_of(sol.x)
    # Meet f(end) = b exactly: rescale the steps (the residual kept them within a hair of it).
    steps = np.diff(f) * (b - a) / max(f[-1] - a, 1e-12)
    steps = np.clip(steps, lo, hi)
    steps *= (b - a) / steps.sum()
    f = a + np.concatenate([[0.0], np.cumsum(steps)])
    return f, float(_node_distances(M, P, f - a).sum())


def _node_distances(M: Centred, P: np.ndarray, local: np.ndarray) -> np.ndarray:
    """RMS distances (n,) between node i and the clip points interpolated at frame local[i]."""
    i0 = np.clip(np.floor(local).astype(int), 0, len(P) - 1)
    i1 = np.clip(i0 + 1, 0, len(P) - 1)
    w = (local - i0)[:, None, None]
    C = centre((1 - w) * P[i0] + w * P[i1])
    d, _, _ = paired_distance(M, C)
    return np.sqrt(d)


def mapped_postures(model: HumanModel, mapping: Mapping, clips, q: np.ndarray, s: np.ndarray) -> np.ndarray:
    """q_m (T, 38): the clip at the warped frame of each path frame, moved onto the path frame
    by their optimal planar alignment."""
    clip = clips[mapping.clip]
    f = np.interp(s, mapping.node_s, mapping.warp)
    i0 = np.clip(np.floor(f).astype(int), 0, clip.q.shape[0] - 1)
    i1 = np.clip(i0 + 1, 0, clip.q.shape[0] - 1)
    w = (f - i0)[:, None]
    Qm = (1 - w) * clip.q[i0] + w * clip.q[i1]
    _, theta, t = paired_distance(centre(point_clouds(model, q)), centre(point_clouds(model, Qm)))
    return apply_planar(Qm, theta, t)
