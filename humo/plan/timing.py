"""A default timing for a planned path and the dynamic-balance (ZMP) pass.

The default velocity profile is a minimum-jerk time scaling of the path parameter,
``s(t) = 10 u^3 - 15 u^4 + 6 u^5`` with ``u = t / T``, and a duration T chosen so that no
joint turns faster than ``joint_speed`` rad/s and the root moves no faster than ``root_speed``
m/s at the profile's peak (1.875 times the mean rate), counting each DOF's total variation
along the path.  The
mapping stage later replaces it with the mocap clip's timing.

Dynamic balance: with that timing, the ZMP of every frame (inverse dynamics) must lie in the
support polygon with ``zmp_margin``.  Where it does not, the motion is slowed down *locally*,
by what the frame needs: stretching time by k around a frame scales its velocities by 1 / k
and its accelerations by 1 / k^2, so its ZMP - CoM offset o (every term of it quadratic in
the time derivatives) becomes o / k^2, and the largest alpha = 1 / k^2 that puts CoM + alpha
o inside the polygon has a closed form (the polygon is an intersection of half-planes).  That
leaves the geometry, hence collision-freedom, untouched.  A frame that no slow-down can fix
(its CoM itself closer to the polygon's edge than ``zmp_margin``) is perturbed by the same IK
as static balance, with the CoM target shifted by the frame's ZMP - CoM offset (the paper:
the ZMP is a linear function of q when q̇ and q̈ are fixed); a perturbed frame is kept only
if it passes every check.  The pass repeats until no frame violates (``rounds`` at most).

Perturbing every violating frame first, as this pass once did, moved frames by up to the
offset (20-40 cm where a short motion turns sharply) and so put new accelerations, hence
new violations, into their neighbours.  ``benchmarks/bench_zmp.py`` runs both rules on the
same timed frames: on the easy shelf reach the old one takes 8 rounds and stretches the
motion to 2.9 s, this one 2 rounds and 1.05 s, with a jerk cost 390x lower; on Picking it
leaves no violation (the old one 2 in 5 seeds) at a 3x lower jerk cost; on Placing both give
the same; on More Bending this one is shorter (2.66 against 2.93 s) and its median jerk
cost 1.5x higher.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.errors import PlanningFailed
from humo.model import kinematics as kin
from humo.model.dynamics import inverse_dynamics, time_derivatives
from humo.motion import ik
from humo.motion.balance import hull_margin
from humo.motion.path import Path
from humo.plan.spaces import StepContext, check_configurations


@dataclass(frozen=True)
class TimingConfig:
    joint_speed: float = 1.5    # [rad/s] peak joint speed of the default profile
    root_speed: float = 0.8     # [m/s] peak root speed
    fps: float = 30.0           # frames per second of the output
    min_duration: float = 1.0   # [s]
    zmp_margin: float = 0.0     # [m] required ZMP distance inside the support polygon
    rounds: int = 12
    max_slowdown: float = 3.0   # largest local time stretch per round (the closed form's k, capped)
    min_slowdown: float = 1.05  # smallest: a frame just outside still gets a step that counts
    zmp_slack: float = 0.003    # [m] the closed form aims this far inside zmp_margin (the bump
                                # stretches the neighbours less than the frame itself)
    smooth_sigma: float = 0.15  # [s] Gaussian smoothing of the timed frames


def join_phases(parts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Phases one after another: ``parts`` a sequence of (frames (n_i, 38), times (n_i,) [s]
    from 0, phase id).  Each later phase starts on the frame the one before ends on, so its
    first frame is dropped, and its times continue from the end of the last.  -> frames
    (T, 38), times (T,), phase ids (T,)."""
    Q = np.concatenate([q if i == 0 else q[1:] for i, (q, _, _) in enumerate(parts)])
    ts, offset = [], 0.0
    for i, (_, tp, _) in enumerate(parts):
        ts.append((tp if i == 0 else tp[1:]) + offset)
        offset += tp[-1]
    phase = np.concatenate([np.full(len(q) - (i > 0), pid) for i, (q, _, pid) in enumerate(parts)])
    return Q, np.concatenate(ts), phase


def min_jerk(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u)


def smooth_frames(ctx: StepContext, Q: np.ndarray, sigma: float) -> tuple[np.ndarray, int]:
    """Gaussian smoothing of timed frames Q (T, 38) over ``sigma`` frames, ends pinned.

    A shortcut path is a polyline: at its corners the velocity jumps and the accelerations
    (hence the ZMP) of any timing spike.  The filtered frames round the corners; the feet
    are put back by IK, and every frame and every piece between frames is checked again.
    Frames (with a window of 2 sigma around them) where the smoothed motion fails a check keep
    their original values.  Returns the frames and how many were smoothed.
    """
    from scipy.ndimage import gaussian_filter1d

    T = len(Q)
    if T < 5 or sigma <= 0:
        return Q, 0
    S = gaussian_filter1d(Q, sigma, axis=0, mode="nearest")
    w = np.clip(np.minimum(np.arange(T), np.arange(T)[::-1]) / (2.0 * sigma), 0.0, 1.0)[:, None]
    S = (1 - w) * Q + w * S  # ends pinned: start and goal stay exact
    if ctx.balance and ctx.support:
        S[1:-1] = ik.solve(ctx.model, S[1:-1], hold=ctx.support, anchors=np.broadcast_to(ctx.anchor, S[1:-1].shape),
                           support=ctx.support, margin=ctx.margin, iterations=10).q
    ok = np.ones(T, bool)
    ok[1:-1] = check_configurations(ctx, S[1:-1], None)
    mids = 0.5 * (S[:-1] + S[1:])
    good_mid = check_configurations(ctx, mids, None)
    ok[:-1] &= good_mid
    ok[1:] &= good_mid
    bad = np.flatnonzero(~ok)
    keep = np.ones(T, bool)
    r = int(np.ceil(2 * sigma))
    for i in bad:  # a few windows at most
        keep[max(0, i - r): i + r + 1] = False
    out = np.where(keep[:, None], S, Q)
    # the seams between kept and reverted windows must be valid too
    seams = np.flatnonzero(keep[:-1] != keep[1:])
    if len(seams):
        seam_ok = check_configurations(ctx, 0.5 * (out[seams] + out[seams + 1]), None)
        for i in seams[~seam_ok]:
            keep[max(0, i - r): i + r + 2] = False
        out = np.where(keep[:, None], S, Q)
    return out, int(keep[1:-1].sum())


def default_duration(path: Path, cfg: TimingConfig) -> float:
    """Duration [s] of the default profile for a path (see the module docstring)."""
    variation = np.abs(np.diff(path.q, axis=0)).sum(axis=0)  # (38,) total travel per DOF
    limits = np.full(len(variation), cfg.joint_speed)
    limits[:3] = cfg.root_speed
    return max(cfg.min_duration, 1.875 * float((variation / limits).max()))


def retime(path: Path, duration: float, fps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames (T, 38), their path parameters (T,) and times (T,) [s] of the min-jerk profile,
    uniform in time every 1 / ``fps`` seconds.  The pieces between frames are chords of the
    path: :func:`certify` checks them and refines where one fails."""
    n = max(int(np.ceil(duration * fps)) + 1, 3)
    u = np.linspace(0.0, 1.0, n)
    s = min_jerk(u)
    return path.at(s), s, u * duration


@dataclass
class ZmpReport:
    duration: float
    rounds: int
    perturbed_frames: int
    slowdowns: int
    smoothed_frames: int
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
    """Time the path and make every frame's ZMP lie in the support polygon (see the module
    docstring): the default profile, its frames smoothed, then :func:`balance_frames`.

    Returns frames Q (T, 38), path parameters s (T,), times t (T,) [s] and a report.
    """
    duration = default_duration(path, cfg)
    Q, s, t = retime(path, duration, cfg.fps)
    Q, t, report = balance_frames(ctx, Q, t, cfg)
    return Q, s, t, report


def needed_slowdown(ctx: StepContext, com: np.ndarray, offset: np.ndarray, target: float) -> np.ndarray:
    """(m,) the local time stretch k each frame needs: the smallest k >= 1 that puts its ZMP,
    CoM + offset / k^2, at least ``target`` [m] inside the support polygon, for CoM ground
    points com (m, 2) and ZMP - CoM offsets (m, 2) [m].  inf where no k does (the CoM itself
    is less than ``target`` inside); 1 where the frame is inside already."""
    n, b = ctx.hull.normals, ctx.hull.offsets           # inside: x . n_i - b_i >= 0 for every i
    slack = com @ n.T - b - target                      # (m, H) at alpha = 0 (no dynamics)
    toward = offset @ n.T                               # (m, H) the offset's pull across each edge
    with np.errstate(divide="ignore", invalid="ignore"):
        limit = np.where(toward < 0, slack / -toward, np.inf)
    alpha = np.minimum(limit.min(axis=1), 1.0)
    alpha = np.where((slack < 0).any(axis=1), 0.0, alpha)
    with np.errstate(divide="ignore"):
        return np.where(alpha > 0, 1.0 / np.sqrt(np.maximum(alpha, 1e-300)), np.inf)


def balance_frames(ctx: StepContext, Q: np.ndarray, t: np.ndarray, cfg: TimingConfig) -> tuple[np.ndarray, np.ndarray, ZmpReport]:
    """The dynamic-balance pass on timed frames Q (T, 38) at times t (T,) [s]: smoothing, then
    rounds of local slow-downs sized by :func:`needed_slowdown`, and the IK perturbation of
    the frames no slow-down can fix (see the module docstring).  Returns the frames, the new
    times and the report."""
    Q, smoothed = smooth_frames(ctx, Q, cfg.smooth_sigma * cfg.fps)
    dt = np.diff(t)
    perturbed = slowdowns = 0
    rounds = 0
    for rounds in range(1, cfg.rounds + 1):
        t = np.concatenate([[0.0], np.cumsum(dt)])
        margin, offset = zmp_margins(ctx, Q, t)
        bad = np.flatnonzero(margin < cfg.zmp_margin)
        if len(bad) == 0:
            break
        k_need = needed_slowdown(ctx, kin.com(ctx.model, Q[bad])[:, :2], offset[bad], cfg.zmp_margin + cfg.zmp_slack)
        # IK perturbation of the frames a slow-down cannot fix (not the pinned ends), kept where valid.
        stuck = bad[~np.isfinite(k_need)]
        Q, fixed = perturb_frames(ctx, Q, stuck, offset, cfg)
        if len(fixed):
            perturbed += len(fixed)
            keep = ~np.isin(bad, fixed)                  # perturbed: no slow-down for them this round
            bad, k_need = bad[keep], k_need[keep]
        # Local slow-down around every violating frame, by a smooth bump (3 frames wide) in the
        # time steps: a step change in dt would itself put a spike into the finite-difference
        # accelerations at the edge of the slowed stretch.  Each frame gets the stretch it
        # needs (capped per round; a frame the IK could not fix gets the cap).
        if not len(bad):
            continue
        k = np.clip(np.where(np.isfinite(k_need), k_need, cfg.max_slowdown), cfg.min_slowdown, cfg.max_slowdown)
        j = np.arange(len(dt))[:, None]
        bump = np.exp(-0.5 * ((j - bad[None, :] + 0.5) / 3.0) ** 2)
        dt = dt * np.exp((bump * np.log(k)[None, :]).max(axis=1))
        slowdowns += 1
    t = np.concatenate([[0.0], np.cumsum(dt)])
    margin, _ = zmp_margins(ctx, Q, t)
    report = ZmpReport(float(t[-1]), rounds, perturbed, slowdowns, smoothed, float(margin.min()),
                       float(np.percentile(margin, 5)), float(margin.mean()), int((margin < cfg.zmp_margin).sum()))
    return Q, t, report


def perturb_frames(ctx: StepContext, Q: np.ndarray, frames: np.ndarray, offset: np.ndarray,
                   cfg: TimingConfig) -> tuple[np.ndarray, np.ndarray]:
    """The paper's ZMP perturbation: the frames (indices into Q (T, 38); the pinned ends are
    left out) moved by the balance IK with their CoM target shifted by the ZMP - CoM offset
    (T, 2) [m], each correction spread to its neighbours (:func:`_spread`), and kept only when
    the moved frames and the midpoints next to them pass every check.  -> (frames (T, 38),
    the indices that were moved; empty when nothing was kept)."""
    inner = frames[(frames > 0) & (frames < len(Q) - 1)]
    none = np.zeros(0, int)
    if not len(inner):
        return Q, none
    r = ik.solve(ctx.model, Q[inner], hold=ctx.support, anchors=np.broadcast_to(ctx.anchor, Q[inner].shape),
                 support=ctx.support, margin=max(cfg.zmp_margin, 0.0) + 0.005, com_offset=offset[inner],
                 iterations=20)
    ok = r.ok & check_configurations(ctx, r.q, None)
    if not ok.any():
        return Q, none
    Q2 = _spread(ctx, Q, inner[ok], r.q[ok])
    moved = np.flatnonzero(np.any(Q2 != Q, axis=1))
    mids = np.concatenate([0.5 * (Q2[moved] + Q2[moved - 1]), 0.5 * (Q2[moved] + Q2[moved + 1])])
    if len(moved) and check_configurations(ctx, np.concatenate([Q2[moved], mids]), None).all():
        return Q2, inner[ok]
    return Q, none


def _spread(ctx: StepContext, Q: np.ndarray, idx: np.ndarray, Qp: np.ndarray, width: float = 2.0) -> np.ndarray:
    """Frames Q (T, 38) with the IK corrections Qp - Q[idx] applied smoothly: each correction
    reaches its frame in full and its neighbours with Gaussian weights (``width`` frames),
    averaged where they overlap, so that correcting single frames does not put kinks (hence
    acceleration spikes, hence new ZMP violations) into the motion.  The ends stay pinned;
    feet and static balance are put back by IK on the frames that moved."""
    T = len(Q)
    D = Qp - Q[idx]
    k = np.arange(T)[:, None]
    W = np.exp(-0.5 * ((k - idx[None, :]) / width) ** 2)          # (T, n)
    W[W < 1e-3] = 0.0
    cover = W.sum(axis=1, keepdims=True)
    Ds = (W @ D) / np.maximum(cover, 1.0)
    Ds[[0, -1]] = 0.0
    Q2 = Q + Ds
    moved = np.flatnonzero(np.abs(Ds).max(axis=1) > 0)
    if len(moved) and ctx.support:
        r = ik.solve(ctx.model, Q2[moved], hold=ctx.support, anchors=np.broadcast_to(ctx.anchor, Q2[moved].shape),
                     support=ctx.support, margin=ctx.margin, iterations=10)
        Q2[moved] = r.q
    Q2[[0, -1]] = Q[[0, -1]]
    return Q2


def certify(ctx: StepContext, path: Path, Q: np.ndarray, s: np.ndarray, t: np.ndarray, support,
            rounds: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Make every piece between consecutive frames pass the collision checker's certified
    edge test, and check it.

    Where a chord fails (it cuts a corner of the path), the path's own points go between the
    two frames, at the checker's resolution, with times interpolated; the new chords are
    checked again, up to ``rounds`` times.  A chord that still fails has a frame that the
    smoothing or the ZMP perturbation moved off the path: such frames go back to the path's
    point at their parameter (collision-free beats the ZMP margin there), and the pieces are
    refined and checked once more.  Raises PlanningFailed when even that leaves an unverified
    piece.  Returns the frames, parameters, times and the number of frames added."""
    sup = tuple(support)

    def chords_free(Q):
        return np.asarray(ctx.checker.edge_free(Q[:-1], Q[1:], support=sup), bool)

    added = 0
    ok = chords_free(Q)
    for attempt in range(2):
        for _ in range(rounds):
            if ok.all():
                return Q, s, t, added
            Q, s, t, n = _refine(ctx, path, Q, s, t, ok)
            added += n
            ok = chords_free(Q)
            if n == 0:
                break
        if ok.all() or path is None or attempt:
            break
        off = np.zeros(len(Q), bool)
        off[:-1] |= ~ok
        off[1:] |= ~ok
        Q = Q.copy()
        Q[off] = path.at(s[off])
        ok = chords_free(Q)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise PlanningFailed(f"the timed motion could not be certified collision-free between frames {i} "
                             f"and {i + 1} (t = {t[i]:.2f} s)")
    return Q, s, t, added


def _refine(ctx, path, Q, s, t, ok):
    """Put the path's own points (checker resolution) inside every failing piece."""
    bad = np.flatnonzero(~ok & (s[1:] > s[:-1])) if path is not None else np.zeros(0, int)
    if not len(bad):
        return Q, s, t, 0
    n = np.maximum(np.ceil((s[bad + 1] - s[bad]) * path.length / ctx.checker.resolution).astype(int), 2)
    si = np.concatenate([np.linspace(s[i], s[i + 1], k + 1)[1:-1] for i, k in zip(bad, n)])
    at = np.repeat(bad, n - 1)  # piece of each new point
    ti = t[at] + (si - s[at]) / (s[at + 1] - s[at]) * (t[at + 1] - t[at])
    return (np.insert(Q, at + 1, path.at(si), axis=0), np.insert(s, at + 1, si), np.insert(t, at + 1, ti),
            len(si))
