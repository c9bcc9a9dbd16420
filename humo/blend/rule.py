"""The blend rule (paper "Blend Strategy"): per node and component, inference or perturbation.

Inference replaces a component's posture by mocap where it is in open space and does not
look natural:

    infer  <=>  CLR > T1  and  (PS < T2  or  TV > T3)

Everywhere else the posture is perturbed towards its nearest database posture, with a weight
that differs between open space (CLR > T1: natural look matters more) and constrained space
(collision-freedom matters more).  Codes, as stored in HMT-I's ``rule`` array:
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

INFERENCE, PERTURB_OPEN, PERTURB_CONSTRAINED = 0, 1, 2
RULE_NAMES = ("inference", "perturbation (open space)", "perturbation (constrained space)")


@dataclass(frozen=True)
class RuleConfig:
    t1: float = 0.5       # CLR above which a component is in open space (the paper's 50 %)
    t2: float = 0.3       # PS below which a posture looks unnatural
    t3: float = 3.0       # TV above which a posture's torques look unnatural


def classify(clr: np.ndarray, ps: np.ndarray, tv: np.ndarray, cfg: RuleConfig) -> np.ndarray:
    """(T, 5) int8 rule codes from criteria CLR, PS, TV, each (T, 5)."""
    clr, ps, tv = (np.asarray(a, float) for a in (clr, ps, tv))
    if not clr.shape == ps.shape == tv.shape:
        raise ValueError(f"criteria shapes differ: CLR {clr.shape}, PS {ps.shape}, TV {tv.shape}")
    open_space = clr > cfg.t1
    unnatural = (ps < cfg.t2) | (tv > cfg.t3)
    return np.where(open_space & unnatural, INFERENCE,
                    np.where(open_space, PERTURB_OPEN, PERTURB_CONSTRAINED)).astype(np.int8)


def perturbation_weight(distance: np.ndarray, open_space: np.ndarray, sigma2: float) -> np.ndarray:
    """mu of q~ = mu q + (1 - mu) q*: exp(-d²/sigma²) in open space, 1 - exp(-d²/sigma²) in
    constrained space, for conditional distances d (T,) [rad] to the nearest posture q*.
    Where no database posture satisfies the parent condition (d = inf), mu = 1: q is kept."""
    d = np.asarray(distance, float)
    e = np.exp(-np.where(np.isfinite(d), d, 0.0) ** 2 / sigma2)
    mu = np.where(open_space, e, 1.0 - e)
    return np.where(np.isfinite(d), mu, 1.0)
