"""Timing of exported motions: the artifact's ``t`` when it has one, a documented default
when it has none (a path, not a motion), and resampling onto a uniform clock for formats that
need one (BVH at exactly ``fps``, GIF).  glTF needs none: it stores each key's time.

Shapes: ``Q`` (T, 38) configurations, ``t`` (T,) seconds, strictly increasing.
"""
from __future__ import annotations

import numpy as np

from humo.errors import ArtifactError

#: Frames per second given to a path without timing (an HMP): one node per 1/30 s.  A
#: planner path is densified at fine steps, so 30 nodes a second plays it at a walking pace;
#: ``--fps`` overrides it.
DEFAULT_FPS = 30.0


def frame_rate(fps: float | None = None) -> float:
    """``fps`` as a checked positive rate [1/s]; None gives :data:`DEFAULT_FPS`."""
    rate = DEFAULT_FPS if fps is None else float(fps)
    if not (np.isfinite(rate) and rate > 0):
        raise ArtifactError(f"fps must be a positive number, got {fps}")
    return rate


def timeline(n: int, t: np.ndarray | None, fps: float | None = None) -> np.ndarray:
    """Seconds (n,) of each frame: ``t`` itself, or ``arange(n) / fps`` (default 30 fps)
    when ``t`` is None.  Raises ArtifactError when ``t`` is not strictly increasing."""
    if t is None:
        return np.arange(n, dtype=float) / frame_rate(fps)
    t = np.asarray(t, dtype=float)
    if t.shape != (n,):
        raise ArtifactError(f"timing has shape {t.shape}, expected ({n},)")
    if n > 1 and not np.all(np.diff(t) > 0):
        raise ArtifactError("timing t must be strictly increasing")
    return t


#: A frame time closer than this fraction of a frame to ``t[-1]`` counts as reaching it, so
#: float noise in a timing does not add a frame.
_END_TOLERANCE = 1e-6


def uniform_clock(t: np.ndarray, fps: float | None = None) -> tuple[np.ndarray, float]:
    """The frame clock of a fixed-rate format over ``t`` (T,) [s]: (times (K,), step [s]).

    ``times[k] = t[0] + k / fps`` (default 30 fps) and ``step = 1 / fps`` exactly, whatever
    ``t`` is.  The clock covers the whole motion: ``K = ceil((t[-1] - t[0]) * fps) + 1``, so
    its last frame lies at or just past (less than one step) ``t[-1]``, where
    :func:`resample` holds the last configuration.  Holding, rather than stopping at the
    last whole step before ``t[-1]``, keeps the goal posture as the last frame; a planned or
    warped motion ends at rest, so the held fraction of a frame does not show.
    """
    t = np.asarray(t, dtype=float)
    rate = frame_rate(fps)
    if len(t) < 2:
        return t.copy(), 1.0 / rate
    k = int(np.ceil((t[-1] - t[0]) * rate - _END_TOLERANCE)) + 1
    return t[0] + np.arange(k) / rate, 1.0 / rate


def resample(Q: np.ndarray, t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Configurations at ``times`` (K,) by linear interpolation of every DOF of ``Q`` (T, 38)
    over ``t`` (T,); times outside ``t`` clamp to the ends.  Joint angles and the root's Euler
    angles interpolate linearly, which is what a player does between dense keys."""
    Q = np.asarray(Q, dtype=float)
    if len(t) == 1:
        return np.repeat(Q, len(times), axis=0)
    times = np.clip(np.asarray(times, dtype=float), t[0], t[-1])
    i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
    w = ((times - t[i]) / (t[i + 1] - t[i]))[:, None]
    return (1.0 - w) * Q[i] + w * Q[i + 1]
