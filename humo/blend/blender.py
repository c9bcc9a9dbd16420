"""The motion blender: from the path, its mapped mocap and the criteria to HMT-I.

Components are blended parent first (A1, then A2, then A3-A5), each over all frames:

- **Perturbation** (every frame whose rule is not inference): q* is the database posture
  nearest to q_i in the conditional distance, the parent condition tested on the *blended*
  parent (so the child is natural relative to the parent it ends up with);
  q~_i = mu q_i + (1 - mu) q*_i with the rule's mu (:func:`humo.blend.rule.perturbation_weight`).
- **Inference** (rule 0): in frame order,
  q~_i(t) = argmin_d ||q_d,i - q_m,i(t)||_C + lambda ||q_d,i - q~_i(t-1)||_C,
  q_m the mapped mocap posture and q~_i(t-1) the previous frame's result; the parent
  condition again on the blended parent.  Where no posture passes the parent condition, the
  frame falls back to perturbation.
- The result holds discrete database postures, so it steps where the chosen posture changes;
  a Gaussian filter over time (``smoothing`` [s], standard deviation) on the blended
  component's DOFs removes the steps.  The root's horizontal position and heading always
  stay the path's: the path decides where the body goes.

A1 is compared, perturbed and inferred on its key DOFs (root height, pitch, roll and the
legs); nothing here holds the feet on the floor or the CoM over them, and HMT-I may collide:
replanning makes it valid.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from humo.blend.protocols import PostureDatabase
from humo.blend.rule import INFERENCE, PERTURB_OPEN, perturbation_weight
from humo.blend.similarity import _own_and_parent
from humo.mocap.database import component_key
from humo.model.skeleton import HumanModel


@dataclass(frozen=True)
class BlendConfig:
    sigma2: float = 0.02      # [rad²] scale of the perturbation weight mu (RMS per-DOF distances)
    lam: float = 0.5          # weight of the smoothness term of inference
    eps: float = 0.3          # [rad] parent condition of the conditional distance (RMS per DOF)
    smoothing: float = 0.05   # [s] standard deviation of the temporal filter (0: none)


class BlendResult(NamedTuple):
    q: np.ndarray        # (T, 38) HMT-I
    mu: np.ndarray       # (T, 5) perturbation weight of q (nan on inference frames)
    chosen: np.ndarray   # (T, 5) int64 database posture used (nearest or inferred), -1 none
    fallback: np.ndarray  # (T, 5) bool: inference fell back to perturbation


def blend(model: HumanModel, db: PostureDatabase, q: np.ndarray, qm: np.ndarray, t: np.ndarray,
          rule: np.ndarray, cfg: BlendConfig | None = None) -> BlendResult:
    """Blend path frames q (T, 38) with mapped mocap qm (T, 38) at times t (T,) [s] under rule
    codes (T, 5) into HMT-I."""
    cfg = cfg or BlendConfig()
    q = np.asarray(q, float)
    out = q.copy()
    T = len(q)
    names = list(model.components)
    mu_all = np.full((T, len(names)), np.nan)
    chosen = np.full((T, len(names)), -1, np.int64)
    fallback = np.zeros((T, len(names)), bool)
    for k, comp in enumerate(names):
        P = np.asarray(db.postures[comp], float)
        own = component_key(model, comp)
        if len(P) == 0:
            continue
        r = rule[:, k]
        # Perturbation, all frames at once.
        d_own, d_par = _own_and_parent(model, comp, q, P, parent_of=out)
        dc = np.where(d_par <= cfg.eps, d_own, np.inf)
        near = np.argmin(dc, axis=1)
        dn = dc[np.arange(T), near]
        mu = perturbation_weight(dn, r == PERTURB_OPEN, cfg.sigma2)
        ok = np.isfinite(dn)
        new = q[:, own].copy()
        new[ok] = mu[ok, None] * q[ok][:, own] + (1.0 - mu[ok, None]) * P[near[ok]][:, own]
        chosen[ok, k] = near[ok]
        mu_all[:, k] = mu
        # Inference, frame by frame (each depends on the last).
        infer = np.flatnonzero(r == INFERENCE)
        if len(infer):
            dm_own, dm_par = _own_and_parent(model, comp, qm[infer], P, parent_of=out[infer])
            cond = dm_par <= cfg.eps                      # (n, K) parent condition
            cost_m = np.where(cond, dm_own, np.inf)
            Pown = P[:, own]
            for j, f in enumerate(infer):
                prev = new[f - 1] if f > 0 else q[f, own]
                smooth = np.sqrt(((Pown - prev) ** 2).mean(1))
                cost = cost_m[j] + cfg.lam * np.where(cond[j], smooth, np.inf)
                best = int(np.argmin(cost))
                if np.isfinite(cost[best]):
                    new[f] = Pown[best]
                    chosen[f, k] = best
                    mu_all[f, k] = np.nan
                else:
                    fallback[f, k] = True
        if cfg.smoothing > 0 and T > 2:
            new = _gaussian_in_time(new, np.asarray(t, float), cfg.smoothing)
        out[:, own] = np.clip(new, model.lower[own], model.upper[own])
    return BlendResult(out, mu_all, chosen, fallback)


def _gaussian_in_time(X: np.ndarray, t: np.ndarray, sd: float) -> np.ndarray:
    """Gaussian-weighted average of rows X (T, d) over times t (T,) [s], standard deviation sd
    [s].  The ends are not pinned: pinning them would put a kink (an acceleration spike) in
    the first and last frames."""
    dt = t[:, None] - t[None, :]
    W = np.exp(-0.5 * (dt / sd) ** 2)
    return (W @ X) / W.sum(1, keepdims=True)
