"""What a check derives from an artifact's timing: joint speed, acceleration and jerk, and the
zero moment point.

Derivatives are second-order finite differences along ``t``
(:func:`humo.model.dynamics.time_derivatives`, one more ``np.gradient`` for the jerk), so
uneven frame spacing (the planner's slow-downs, certify's inserted frames) is taken into
account.  The ZMP is that of :func:`humo.model.dynamics.inverse_dynamics` on the floor plane.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from humo.model.dynamics import inverse_dynamics, time_derivatives
from humo.model.skeleton import HumanModel

JOINTS = slice(6, None)  # joint angles; the root's six DOFs are not joints


class Derivatives(NamedTuple):
    """(T, 38) first, second and third time derivatives of the frames [units/s^k]."""

    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray


def check_times(t: np.ndarray) -> str | None:
    """None when ``t`` (T,) is finite and strictly increasing, else what is wrong."""
    t = np.asarray(t, float)
    if not np.isfinite(t).all():
        return "t holds NaN or inf"
    d = np.diff(t)
    if (d <= 0).any():
        i = int(np.flatnonzero(d <= 0)[0])
        return f"t is not strictly increasing (frame {i + 1}: {t[i + 1]:.6g} s after {t[i]:.6g} s)"
    return None


def derivatives(Q: np.ndarray, t: np.ndarray) -> Derivatives:
    """Time derivatives of frames Q (T, 38) at times t (T,) [s]."""
    qd, qdd = time_derivatives(np.asarray(Q, float), np.asarray(t, float))
    qddd = np.gradient(qdd, t, axis=0, edge_order=2) if len(t) > 2 else np.zeros_like(qdd)
    return Derivatives(qd, qdd, qddd)


def peak(x: np.ndarray) -> tuple[float, int, int]:
    """Largest |x| of (T, D) over frames and joint DOFs: (value, frame, dof index in 0..37)."""
    a = np.abs(x[:, JOINTS])
    f, j = np.unravel_index(int(np.argmax(a)), a.shape)
    return float(a[f, j]), int(f), int(j) + JOINTS.start


def zmp(model: HumanModel, Q: np.ndarray, d: Derivatives, floor_z: float) -> np.ndarray:
    """(T, 2) [m] zero moment point of the frames on the floor plane (NaN without vertical
    ground force, e.g. in free fall)."""
    return inverse_dynamics(model, Q, d.qd, d.qdd, ground=floor_z).zmp
