"""Posture similarity, PS, and the conditional distance (paper "Posture Similarity").

The distance of component A_i between a posture q and a database posture q_d is the joint-angle
distance ``|q_i - q_d,i|`` over A_i's DOFs (for A1: root height, pitch, roll and the legs —
horizontal position and heading do not make a posture), *conditioned* on the parent A_j:

    |q_i - q_d,i|_C = |q_i - q_d,i|   if |q_j - q_d,j| <= eps, else infinity.

    PS(q_i) = max_d exp(-|q_i - q_d,i|_C / sigma^2) * omega(q_i)
    omega(q_i) = Σ_{|q_d,i - q_i| <= eps1, |q_d,j - q_j| <= eps2} #q_d / Σ_{|q_d,j - q_j| <= eps2} #q_d

omega is the share, among database postures whose parent looks like q's parent, of those
whose A_i looks like q's too, counted with their cluster sizes #q_d.  A1 has no parent: its
condition is always true and omega is the share of all frames near q_1.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.model.skeleton import HumanModel


@dataclass(frozen=True)
class SimilarityConfig:
    sigma2: float = 1.0     # [rad] scale of the exponential (the paper's sigma^2)
    eps: float = 0.6        # [rad] parent condition of the conditional distance
    eps1: float = 0.6       # [rad] "similar in A_i" for omega
    eps2: float = 0.6       # [rad] "similar in the parent" for omega


def component_dofs(model: HumanModel, component: str) -> np.ndarray:
    """DOFs a component is compared on: its own, without the root's x, y and yaw."""
    idx = np.asarray(model.components[component])
    return idx[~np.isin(idx, [0, 1, 3])]


def _dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, k) Euclidean distances between rows of a (n, d) and b (k, d)."""
    d2 = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    return np.sqrt(np.maximum(d2, 0.0))


def conditional_distances(model: HumanModel, component: str, Q: np.ndarray, postures: np.ndarray,
                          eps: float) -> np.ndarray:
    """(T, K) |q_i - q_d,i|_C of frames Q (T, 38) to database postures (K, 38); inf where the
    parent differs by more than ``eps``."""
    own = component_dofs(model, component)
    d = _dist(Q[:, own], postures[:, own])
    parent = model.parent_component[component]
    if parent is not None:
        pd = component_dofs(model, parent)
        d = np.where(_dist(Q[:, pd], postures[:, pd]) <= eps, d, np.inf)
    return d


def posture_similarity(model: HumanModel, db, Q: np.ndarray, cfg: SimilarityConfig | None = None) -> np.ndarray:
    """PS (T, 5) in [0, 1] for frames Q (T, 38) against a posture database (``db.postures``
    and ``db.counts`` per component)."""
    cfg = cfg or SimilarityConfig()
    Q = np.atleast_2d(Q)
    out = np.zeros((len(Q), len(model.components)))
    for k, comp in enumerate(model.components):
        P = db.postures[comp]
        n = db.counts[comp].astype(float)
        own = component_dofs(model, comp)
        d_own = _dist(Q[:, own], P[:, own])
        parent = model.parent_component[comp]
        if parent is not None:
            pd = component_dofs(model, parent)
            d_par = _dist(Q[:, pd], P[:, pd])
        else:
            d_par = np.zeros_like(d_own)
        dc = np.where(d_par <= cfg.eps, d_own, np.inf)
        best = np.exp(-dc.min(axis=1) / cfg.sigma2)
        par_ok = d_par <= cfg.eps2
        num = ((d_own <= cfg.eps1) & par_ok) @ n
        den = par_ok @ n
        omega = np.where(den > 0, num / np.maximum(den, 1e-12), 0.0)
        out[:, k] = best * omega
    return out


def nearest_postures(model: HumanModel, component: str, Q: np.ndarray, postures: np.ndarray,
                     eps: float) -> tuple[np.ndarray, np.ndarray]:
    """For each frame: the index (T,) of the database posture nearest in the conditional
    distance and that distance (T,) (inf when no posture's parent is within ``eps``)."""
    d = conditional_distances(model, component, Q, postures, eps)
    i = np.argmin(d, axis=1)
    return i, d[np.arange(len(Q)), i]
