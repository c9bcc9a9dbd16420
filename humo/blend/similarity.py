"""Posture similarity, PS, and the conditional distance (paper "Posture Similarity").

The distance of component A_i between a posture q and a database posture q_d is the joint-angle
distance ``|q_i - q_d,i|`` over A_i's DOFs (for A1: root height, pitch, roll and the legs —
horizontal position and heading do not make a posture), *conditioned* on the parent A_j:

    |q_i - q_d,i|_C = |q_i - q_d,i|   if |q_j - q_d,j| <= eps, else infinity.

    PS(q_i) = max_d exp(-|q_i - q_d,i|_C / sigma^2) * omega(q_i)
    omega(q_i) = Σ_{|q_d,i - q_i| <= eps1, |q_d,j - q_j| <= eps2} #q_d / Σ_{|q_d,j - q_j| <= eps2} #q_d

omega is the share, among database postures whose parent looks like q's parent, of those
whose A_i looks like q's too, counted with their cluster sizes #q_d.

Two choices the paper leaves open:
- Distances are RMS over the component's DOFs [rad] (root height in metres counts as one
  DOF of A1), ``|x| / sqrt(d)``, so that one threshold means the same for the head's 3 DOFs
  and the lower body's 15.
- A1 has no parent.  Its condition is always true, and its omega is 1: with nothing to
  condition on, omega would be the share of *all* frames near q_1, a measure of what the
  actors happened to do most (walking), not of how natural a crouch is.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.blend.protocols import PostureDatabase
from humo.mocap.database import component_key as component_dofs
from humo.model.skeleton import HumanModel


@dataclass(frozen=True)
class SimilarityConfig:
    sigma2: float = 0.2     # [rad] scale of the exponential (the paper's sigma^2)
    eps: float = 0.3        # [rad] parent condition of the conditional distance
    eps1: float = 0.4       # [rad] "similar in A_i" for omega
    eps2: float = 0.3       # [rad] "similar in the parent" for omega


def _dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, k) RMS per-DOF distances between rows of a (n, d) and b (k, d)."""
    d2 = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    return np.sqrt(np.maximum(d2, 0.0) / max(a.shape[1], 1))


def _own_and_parent(model: HumanModel, component: str, Q: np.ndarray, P: np.ndarray,
                    parent_of: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(T, K) distances of frames Q (T, 38) to postures P (K, 38) in the component's DOFs and
    in its parent's (zeros for A1, which has none).  ``parent_of`` (T, 38): the configurations
    whose parent part is compared (default Q)."""
    own = component_dofs(model, component)
    d_own = _dist(Q[:, own], P[:, own])
    parent = model.parent_component[component]
    if parent is None:
        return d_own, np.zeros_like(d_own)
    pd = component_dofs(model, parent)
    ref = Q if parent_of is None else parent_of
    return d_own, _dist(ref[:, pd], P[:, pd])


def conditional_distances(model: HumanModel, component: str, Q: np.ndarray, postures: np.ndarray,
                          eps: float, parent_of: np.ndarray | None = None) -> np.ndarray:
    """(T, K) |q_i - q_d,i|_C of frames Q (T, 38) to database postures (K, 38); inf where the
    parent (of ``parent_of``, default Q) differs by more than ``eps``."""
    d_own, d_par = _own_and_parent(model, component, Q, postures, parent_of)
    return np.where(d_par <= eps, d_own, np.inf)


def posture_similarity(model: HumanModel, db: PostureDatabase, Q: np.ndarray, cfg: SimilarityConfig | None = None) -> np.ndarray:
    """PS (T, 5) in [0, 1] for frames Q (T, 38) against a posture database (``db.postures``
    and ``db.counts`` per component)."""
    cfg = cfg or SimilarityConfig()
    Q = np.atleast_2d(Q)
    out = np.zeros((len(Q), len(model.components)))
    for k, comp in enumerate(model.components):
        P = db.postures[comp]
        n = np.asarray(db.counts[comp], float)
        d_own, d_par = _own_and_parent(model, comp, Q, P)
        dc = np.where(d_par <= cfg.eps, d_own, np.inf)
        best = np.exp(-dc.min(axis=1) / cfg.sigma2)
        if model.parent_component[comp] is None:
            omega = np.ones(len(Q))  # no parent to condition on: see the module's note
        else:
            par_ok = d_par <= cfg.eps2
            num = ((d_own <= cfg.eps1) & par_ok) @ n
            den = par_ok @ n
            omega = np.where(den > 0, num / np.maximum(den, 1e-12), 0.0)
        out[:, k] = best * omega
    return out


def nearest_postures(model: HumanModel, component: str, Q: np.ndarray, postures: np.ndarray,
                     eps: float, parent_of: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """For each frame: the index (T,) of the database posture nearest in the conditional
    distance and that distance (T,) (inf when no posture's parent is within ``eps``)."""
    d = conditional_distances(model, component, Q, postures, eps, parent_of)
    i = np.argmin(d, axis=1)
    return i, d[np.arange(len(Q)), i]
