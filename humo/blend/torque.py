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


def joint_torques(model: HumanModel, Q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(T, 32) inverse-dynamics torques [N m] of frames Q (T, 38) at times t (T,) [s]."""
    Qd, Qdd = time_derivatives(Q, t)
    return inverse_dynamics(model, Q, Qd, Qdd).tau


def torque_variation(model: HumanModel, tau: np.ndarray, t: np.ndarray, floor: float = 1.0) -> TorqueVariation:
    """TV per joint and per component from torques tau (T, 32) at times t (T,) [s]; the line
    runs from the first to the last frame's torque, parametrised by time."""
    t = np.asarray(t, float)
    u = (t - t[0]) / max(t[-1] - t[0], 1e-12)
    line = (1 - u)[:, None] * tau[0] + u[:, None] * tau[-1]
    rel = np.abs(tau - line) / np.maximum(np.abs(line), floor)  # (T, 32)
    out = np.zeros((len(t), len(model.components)))
    for k, idx in enumerate(model.components.values()):
        joints = np.asarray(idx)[np.asarray(idx) >= 6] - 6
        out[:, k] = rel[:, joints].max(axis=1)
    return TorqueVariation(tau, rel, out)
