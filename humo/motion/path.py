"""Piecewise-linear configuration paths parametrised by normalised travel.

A :class:`Path` holds full configurations (n, 38) and a parameter s (n,) in [0, 1] that grows
with the travel metric (:mod:`humo.motion.metric`) of the DOFs the path has planned, so that a
step ds moves the body by at most ``ds * length`` metres along the path.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def phase_ranges(phase: np.ndarray) -> list[tuple[int, int, int]]:
    """(phase id, first frame, last frame inclusive) of each run of equal ``phase`` (T,) values."""
    phase = np.asarray(phase)
    cut = np.flatnonzero(np.diff(phase) != 0) + 1
    starts = np.concatenate([[0], cut])
    ends = np.concatenate([cut - 1, [len(phase) - 1]])
    return [(int(phase[a]), int(a), int(b)) for a, b in zip(starts, ends)]


@dataclass(frozen=True)
class Path:
    q: np.ndarray       # (n, 38)
    s: np.ndarray       # (n,) non-decreasing, s[0] = 0, s[-1] = 1
    length: float       # [m] travel bound of the planned DOFs from start to end

    @classmethod
    def from_nodes(cls, q: np.ndarray, weights: np.ndarray) -> "Path":
        """Parametrise nodes (n, 38) by cumulative travel with ``weights`` (38,) (zero for
        DOFs that the path does not own)."""
        q = np.asarray(q, float)
        seg = np.abs(np.diff(q, axis=0)) @ weights
        keep = np.concatenate([[True], seg > 1e-12])  # drop repeated nodes
        q = q[keep]
        seg = np.abs(np.diff(q, axis=0)) @ weights
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        L = float(cum[-1])
        s = cum / L if L > 0 else np.linspace(0.0, 1.0, len(q))
        return cls(q, s, L)

    def at(self, s: np.ndarray) -> np.ndarray:
        """Configurations (m, 38) at parameters s (m,), linear between nodes."""
        s = np.clip(np.asarray(s, float), 0.0, 1.0)
        if len(self.q) == 1:
            return np.repeat(self.q, len(np.atleast_1d(s)), axis=0)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.s) - 2)
        ds = self.s[i + 1] - self.s[i]
        f = np.where(ds > 0, (s - self.s[i]) / np.where(ds > 0, ds, 1.0), 0.0)
        return self.q[i] + f[:, None] * (self.q[i + 1] - self.q[i])

    def resample(self, spacing: float) -> "Path":
        """Nodes every ``spacing`` metres of travel or closer, keeping the original nodes."""
        if self.length <= 0:
            return self
        n = max(int(np.ceil(self.length / spacing)), 1)
        s = np.union1d(self.s, np.linspace(0.0, 1.0, n + 1))
        return Path(self.at(s), s, self.length)
