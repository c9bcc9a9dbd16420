"""The blend criteria of a timed motion, per frame and component: CLR, PS and TV.

CLR is the costly one (hundreds of collision checks per frame and component), and it changes
only as the body moves, so it is evaluated on frames about ``spacing`` metres of body travel
apart (at most ``max_frames``, always the first and the last) and interpolated along the
travel in between.  PS and TV are evaluated on every frame.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

import numpy as np

from humo.blend.clearance import clearance_ratio
from humo.blend.protocols import CollisionChecker, PostureDatabase, Reporter
from humo.blend.similarity import SimilarityConfig, posture_similarity
from humo.blend.torque import joint_torques, static_torques, torque_variation
from humo.model.skeleton import HumanModel
from humo.motion.metric import travel


@dataclass(frozen=True)
class ClearanceConfig:
    samples: int = 256        # samples per frame and component (Sobol: rounded to a power of 2)
    reach: float = 0.1        # [m] body travel of one DOF's half-range
    sobol: bool = True        # quasi-Monte Carlo (True) or independent uniform samples
    spacing: float = 0.03     # [m] body travel between frames where CLR is evaluated
    max_frames: int = 64      # at most this many such frames per motion


@dataclass(frozen=True)
class TorqueConfig:
    floor: float = 1.0        # [N m] floor of TV's denominator |lerp|


@dataclass(frozen=True)
class CriteriaConfig:
    clr: ClearanceConfig = field(default_factory=ClearanceConfig)
    ps: SimilarityConfig = field(default_factory=SimilarityConfig)
    tv: TorqueConfig = field(default_factory=TorqueConfig)


class Criteria(NamedTuple):
    clr: np.ndarray          # (T, 5) in [0, 1]
    ps: np.ndarray           # (T, 5) in [0, 1]
    tv: np.ndarray           # (T, 5) >= 0
    tv_joint: np.ndarray     # (T, 32) >= 0
    tau: np.ndarray          # (T, 32) [N m]
    clr_frames: np.ndarray   # (n,) frames where CLR was evaluated
    seconds: dict            # clr, ps, tv


def clr_frames(model: HumanModel, Q: np.ndarray, spacing: float, max_frames: int) -> np.ndarray:
    """Frame indices about ``spacing`` metres of body travel apart, first and last included."""
    T = len(Q)
    if T <= 2:
        return np.arange(T)
    cum = np.concatenate([[0.0], np.cumsum(travel(model, Q[:-1], Q[1:]))])
    n = int(np.clip(np.ceil(cum[-1] / max(spacing, 1e-9)) + 1, 2, max_frames))
    idx = np.searchsorted(cum, np.linspace(0.0, cum[-1], n))
    return np.unique(np.clip(idx, 0, T - 1))


def compute(model: HumanModel, checker: CollisionChecker, db: PostureDatabase, Q: np.ndarray, t: np.ndarray,
            rng: np.random.Generator, *, support: Sequence[str] = ("lfoot", "rfoot"),
            config: CriteriaConfig | None = None, progress: Reporter | None = None) -> Criteria:
    """CLR, PS and TV of a motion Q (T, 38) timed by t (T,) [s]."""
    cfg = config or CriteriaConfig()
    Q = np.asarray(Q, float)
    seconds = {}
    t0 = time.perf_counter()
    idx = clr_frames(model, Q, cfg.clr.spacing, cfg.clr.max_frames)
    c = clearance_ratio(model, checker, Q[idx], rng, samples=cfg.clr.samples, reach=cfg.clr.reach,
                        sobol=cfg.clr.sobol, support=support, progress=progress)
    cum = np.concatenate([[0.0], np.cumsum(travel(model, Q[:-1], Q[1:]))]) if len(Q) > 1 else np.zeros(1)
    clr = np.stack([np.interp(cum, cum[idx], c[:, k]) for k in range(c.shape[1])], axis=1)
    seconds["clr"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    ps = posture_similarity(model, db, Q, cfg.ps)
    seconds["ps"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    tau = joint_torques(model, Q, np.asarray(t, float))
    tv = torque_variation(model, tau, t, cfg.tv.floor, ends=static_torques(model, Q[[0, -1]]))
    seconds["tv"] = time.perf_counter() - t0
    return Criteria(clr, ps, tv.per_component, tv.per_joint, tau, idx, seconds)
