"""Timing of exported motions: the artifact's ``t`` when it has one, a documented default
when it has none (an HMP is a path, not a motion), and resampling onto a uniform clock for
formats that need one (BVH, GIF).

Shapes: ``Q`` (T, 38) configurations, ``t`` (T,) seconds, strictly increasing.
"""
from __future__ import annotations

import numpy as np

from humo.errors import ArtifactError

#: Frames per second given to a path without timing (an HMP): one node per 1/30 s.  A
#: planner path is densified at fine steps, so 30 nodes a second plays it at a walking pace;
#: ``--fps`` overrides it.
DEFAULT_FPS = 30.0


def timeline(n: int, t: np.ndarray | None, fps: float | None = None) -> np.ndarray:
    """Seconds (n,) of each frame: ``t`` itself, or ``arange(n) / fps`` (default 30 fps)
    when ``t`` is None.  Raises ArtifactError when ``t`` is not strictly increasing."""
    if t is None:
        rate = DEFAULT_FPS if fps is None else float(fps)
        if not (np.isfinite(rate) and rate > 0):
            raise ArtifactError(f"fps must be a positive number, got {fps}")
        return np.arange(n, dtype=float) / rate
    t = np.asarray(t, dtype=float)
    if t.shape != (n,):
        raise ArtifactError(f"timing has shape {t.shape}, expected ({n},)")
    if n > 1 and not np.all(np.diff(t) > 0):
        raise ArtifactError("timing t must be strictly increasing")
    return t


def is_uniform(t: np.ndarray, rtol: float = 1e-6) -> bool:
    """True when the steps of ``t`` (T,) are equal within ``rtol`` of the mean step."""
    if len(t) < 3:
        return True
    dt = np.diff(t)
    return bool(np.max(np.abs(dt - dt.mean())) <= rtol * dt.mean())


def uniform_clock(t: np.ndarray, fps: float | None = None) -> tuple[np.ndarray, float]:
    """A uniform clock over ``t``'s span: (times (K,), step [s]).

    ``t`` already uniform and ``fps`` None: ``t`` itself.  Otherwise the step is ``1 / fps``,
    or (``fps`` None) the median step of ``t``, so a time warp keeps its overall frame rate.
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        return t.copy(), 1.0 / (DEFAULT_FPS if fps is None else float(fps))
    if fps is None and is_uniform(t):
        return t.copy(), float((t[-1] - t[0]) / (len(t) - 1))
    step = 1.0 / float(fps) if fps is not None else float(np.median(np.diff(t)))
    k = int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    return t[0] + step * np.arange(k), step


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
