"""A default timing for a planned path and the dynamic-balance (ZMP) pass.

The default velocity profile is a minimum-jerk time scaling of the path parameter,
``s(t) = 10 u^3 - 15 u^4 + 6 u^5`` with ``u = t / T``, and a duration T chosen so that no
joint turns faster than ``joint_speed`` rad/s and the root moves no faster than ``root_speed``
m/s at the profile's peak (1.875 times the mean rate), counting each DOF's total variation
along the path.  The
mapping stage later replaces it with the mocap clip's timing.

Dynamic balance: with that timing, the ZMP of every frame (inverse dynamics) must lie in the
support polygon with ``zmp_margin``.  Frames where it does not are perturbed by the same IK
as static balance, with the CoM target shifted by the frame's ZMP - CoM offset (the ZMP is a
linear function of q when q̇ and q̈ are fixed: moving the CoM by d moves the ZMP by d); a
perturbed frame is kept only if it is collision-free.  When violations remain, the motion is
slowed down by ``slowdown`` (accelerations, hence ZMP - CoM, shrink with the square of the
duration) and the pass repeats.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.model import kinematics as kin
from humo.model.dynamics import inverse_dynamics, time_derivatives
from humo.plan import ik
from humo.plan.balance import hull_margin
from humo.plan.path import Path
from humo.plan.spaces import StepContext, check_configurations


@dataclass(frozen=True)
class TimingConfig:
    joint_speed: float = 1.5    # [rad/s] peak joint speed of the default profile
    root_speed: float = 0.8     # [m/s] peak root speed
    fps: float = 30.0           # frames per second of the output
    min_duration: float = 1.0   # [s]
    zmp_margin: float = 0.0     # [m] required ZMP distance inside the support polygon
    rounds: int = 8
    slowdown: float = 1.3


def min_jerk(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u)


def default_duration(path: Path, cfg: TimingConfig) -> float:
    """Duration [s] of the default profile for a path (see the module docstring)."""
    variation = np.abs(np.diff(path.q, axis=0)).sum(axis=0)  # (38,) total travel per DOF
    limits = np.full(len(variation), cfg.joint_speed)
    limits[:3] = cfg.root_speed
    return max(cfg.min_duration, 1.875 * float((variation / limits).max()))


def retime(path: Path, duration: float, fps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames (T, 38), their path parameters (T,) and times (T,) [s] of the min-jerk profile."""
    n = max(int(np.ceil(duration * fps)) + 1, 3)
    t = np.linspace(0.0, duration, n)
    s = min_jerk(t / duration)
    return path.at(s), s, t


@dataclass
class ZmpReport:
    duration: float
    rounds: int
    perturbed_frames: int
    slowdowns: int
    zmp_margin_min: float
    zmp_margin_p5: float
    zmp_margin_mean: float
    violations: int

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def zmp_margins(ctx: StepContext, Q: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T,) ZMP margins [m] in the support polygon and (T, 2) ZMP - CoM offsets."""
    Qd, Qdd = time_derivatives(Q, t)
    r = inverse_dynamics(ctx.model, Q, Qd, Qdd)
    c = kin.com(ctx.model, Q)[:, :2]
    return hull_margin(ctx.hull, r.zmp), r.zmp - c


def dynamic_balance(ctx: StepContext, path: Path, cfg: TimingConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, ZmpReport]:
    """Time the path and make every frame's ZMP lie in the support polygon.

    Returns frames Q (T, 38), path parameters s (T,), times t (T,) [s] and a report.  Frames
    stay collision-free, within limits and with the feet held.
    """
    weights = ctx.weights
    duration = default_duration(path, cfg)
    perturbed = slowdowns = 0
    rounds = 0
    current = path
    for rounds in range(1, cfg.rounds + 1):
        Q, s, t = retime(current, duration, cfg.fps)
        margin, offset = zmp_margins(ctx, Q, t)
        bad = np.flatnonzero(margin < cfg.zmp_margin)
        if len(bad) == 0:
            break
        # IK perturbation of the violating frames, then keep those that stay valid.
        r = ik.solve(ctx.model, Q[bad], hold=ctx.support, anchors=np.broadcast_to(ctx.anchor, Q[bad].shape),
                     support=ctx.support, margin=max(cfg.zmp_margin, 0.0) + 0.005, com_offset=offset[bad],
                     iterations=20)
        ok = r.ok & check_configurations(ctx, r.q, None)
        if ok.any():
            Q2 = Q.copy()
            Q2[bad[ok]] = r.q[ok]
            cand = Path.from_nodes(Q2, weights)
            fine = cand.resample(ctx.resolution).q
            if check_configurations(ctx, fine, None).all():
                current = cand
                perturbed += int(ok.sum())
                duration = max(duration, default_duration(cand, cfg))
                continue
        duration *= cfg.slowdown
        slowdowns += 1
    Q, s, t = retime(current, duration, cfg.fps)
    margin, _ = zmp_margins(ctx, Q, t)
    report = ZmpReport(duration, rounds, perturbed, slowdowns, float(margin.min()),
                       float(np.percentile(margin, 5)), float(margin.mean()), int((margin < cfg.zmp_margin).sum()))
    # Express s along the path that was actually timed, in the caller's parameter.
    return Q, s, t, report
