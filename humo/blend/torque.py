"""Torque variation, TV (paper "Torque Variation").

With the timing the mapping gives the path, inverse dynamics gives every joint's torque
τ_j(t).  A natural motion keeps ∫|τ̇|² small, whose minimiser changes τ linearly between the
first and last configuration, so the criterion measures the deviation from that line:

    TV_j(t) = |τ_j(t) - lerp(τ_j(q_s), τ_j(q_g), t)| / |lerp(τ_j(q_s), τ_j(q_g), t)|
    TV(q_i)(t) = max over A_i's joints j of TV_j(t)

The denominator vanishes where a torque changes sign; it is floored at ``floor`` N·m (default
1 N·m, about the gravity torque of a hand at the wrist), which the paper leaves open.  The root
carries no joint torque: A1's TV is over its leg joints.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from humo.model.dynamics import inverse_dynamics, time_derivatives
from humo.model.skeleton import HumanModel


class TorqueVariation(NamedTuple):
    tau: np.ndarray        # (T, 32) joint torques [N m]
    per_joint: np.ndarray  # (T, 32) TV_j, dimensionless
    per_component: np.ndarray  # (T, 5) TV of each component


def joint_torques(model: HumanModel, Q: np.ndarray, t: np.ndarray, rate: float = 60.0) -> np.ndarray:
    """(T, 32) inverse-dynamics torques [N m] of frames Q (T, 38) at times t (T,) [s].

    Frames of a planned path are unevenly spaced in time (dense where the planner eased in and
    out), and second differences over a spacing of microseconds next to one of tenths of a
    second are noise.  So the motion is resampled at ``rate`` Hz (linear in time), differenced
    there, and the torques are interpolated back to the frames' times."""
    Q = np.asarray(Q, float)
    t = np.asarray(t, float)
    if len(t) < 3 or t[-1] <= t[0]:
        Qd, Qdd = time_derivatives(Q, t)
        return inverse_dynamics(model, Q, Qd, Qdd).tau
    n = max(int(np.ceil((t[-1] - t[0]) * rate)) + 1, 3)
    tu = np.linspace(t[0], t[-1], n)
    Qu = np.stack([np.interp(tu, t, Q[:, j]) for j in range(Q.shape[1])], axis=1)
    Qd, Qdd = time_derivatives(Qu, tu)
    tau_u = inverse_dynamics(model, Qu, Qd, Qdd).tau
    return np.stack([np.interp(t, tu, tau_u[:, j]) for j in range(tau_u.shape[1])], axis=1)


def static_torques(model: HumanModel, Q: np.ndarray) -> np.ndarray:
    """(N, 32) torques [N m] holding configurations Q (N, 38) at rest (gravity only)."""
    Q = np.atleast_2d(np.asarray(Q, float))
    z = np.zeros_like(Q)
    return inverse_dynamics(model, Q, z, z).tau


def torque_variation(model: HumanModel, tau: np.ndarray, t: np.ndarray, floor: float = 1.0,
                     ends: np.ndarray | None = None) -> TorqueVariation:
    """TV per joint and per component from torques tau (T, 32) at times t (T,) [s]; the line
    runs from ``ends[0]`` to ``ends[1]`` ((2, 32); default the first and last frame's torque),
    parametrised by time.  The criteria stage passes the static torques of the first and last
    configuration: the motion starts and ends at rest, and tau(q_s), tau(q_g) of the paper are
    torques of configurations, not of the finite differences at the motion's two ends."""
    t = np.asarray(t, float)
    u = (t - t[0]) / max(t[-1] - t[0], 1e-12)
    a, b = (tau[0], tau[-1]) if ends is None else (ends[0], ends[1])
    line = (1 - u)[:, None] * a + u[:, None] * b
    rel = np.abs(tau - line) / np.maximum(np.abs(line), floor)  # (T, 32)
    out = np.zeros((len(t), len(model.components)))
    for k, idx in enumerate(model.components.values()):
        joints = np.asarray(idx)[np.asarray(idx) >= 6] - 6
        out[:, k] = rel[:, joints].max(axis=1)
    return TorqueVariation(tau, rel, out)
