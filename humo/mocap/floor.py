"""Putting a retargeted clip on the floor, from the contacts that carry weight.

The floor is set by the soles, toes and knees (kneeling) of humo's model, never by the
hands: humo's hand is rigid with the wrist, so where an actor puts a hand flat on the floor
humo's hand reaches lower than the actor's and would lift the whole clip.

A capture volume's floor is rarely exactly level in the file (CMU's walks climb 4-6 cm
over 3.5 m: about 1 degree), so the floor is a plane fitted under the *supported* frames
(the lowest weight-bearing point standing still), and the clip is turned rigidly, about the
vertical through the origin, so that plane is level.  Tilts above :data:`MAX_TILT_DEG` are
not a capture artefact (stairs, uneven terrain) and are left alone.

Then the height (:func:`floor_height`):

1. *The floor is the lowest support level.*  An actor also stands on steps and sits with the
   feet still in the air (CMU 14_21 climbs steps 18, 40 and 62 cm high; in 14_27 the feet
   hang from a stool for a third of the clip), so a percentile over every supported frame
   lands between levels.  The floor is the lowest band :data:`LEVEL_BAND` high that holds at
   least :data:`LEVEL_SHARE` of the supported frames, and :data:`FLOOR_PERCENTILE` of the
   lowest points in it (or below it) is the first estimate.
2. *Both soles equally.*  humo's legs are symmetric and the source's are not (CMU's
   calibrated skeletons differ by up to 1.5 cm between left and right femur + tibia, and
   the feet's rest pitch differs too), so reproducing the directions puts one sole up to
   2.3 cm above the other.  A rigid shift cannot remove that; the one that keeps the worse
   foot closest to the floor puts the floor midway between the two soles' median heights in
   floor stance (stance less than :data:`RAISED` above the first estimate).  With only one
   foot in floor stance, that foot's median.  Without any, the first estimate.

*Floor stance* (:func:`floor_stance`): a foot in stance (:func:`sole_heights`) less than
:data:`RAISED` above the floor; stance higher up is on a raised support (a step, a stool's
rung) or no support at all (feet hanging still), and does not count as floor contact.

Shapes: q (T, 38) [m, rad]; heights [m]; fps [Hz].
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from humo.model.kinematics import points_soa, pose_soa
from humo.model.skeleton import HumanModel

#: Contact groups that carry weight and so set the floor: soles, toes, and knees (kneeling).
FLOOR_CONTACTS = ("lfoot", "rfoot", "ltoe", "rtoe", "lknee", "rknee")
SOLE_CONTACTS = ("lfoot", "rfoot")
#: Percentile of the supported frames' lowest point put at z = 0.
FLOOR_PERCENTILE = 40.0
#: A contact is standing still below this speed [m/s] ...
STANCE_SPEED = 0.3
#: ... measured over +-this window [s] (converted files carry frame-to-frame jitter).
STANCE_WINDOW = 0.05
#: A foot is in stance when still and at most this above the other foot [m].
STANCE_ABOVE_OTHER = 0.03
#: Floor planes tilted more than this are terrain, not calibration, and are not levelled [deg].
MAX_TILT_DEG = 3.0
#: A floor slope is fitted along a direction the supported points spread over this far [m].
MIN_SPREAD = 1.0
#: Points more than this above the fitted plane are left out of the next fit [m].
PLANE_BAND = 0.02
#: The floor level is the lowest band this high [m] ...
LEVEL_BAND = 0.04
#: ... holding at least this share of the supported frames.
LEVEL_SHARE = 0.10
#: A foot in stance this far above the floor stands on something raised [m]: floor stance
#: spreads +-2.3 cm (left/right asymmetry, jitter); steps and stool rungs are 10 cm and up.
RAISED = 0.05
#: A foot's median enters the balance with at least this many floor-stance frames.
MIN_FOOT_FRAMES = 10


def contact_points(model: HumanModel, q: np.ndarray, groups=FLOOR_CONTACTS) -> np.ndarray:
    """(K, 3, T) world positions of the contact points of ``groups``."""
    pose = pose_soa(model, q)
    return np.concatenate([points_soa(pose, np.full(len(model.contacts[g][1]), model.contacts[g][0]),
                                      model.contacts[g][1]) for g in groups])


def lowest_points(model: HumanModel, q: np.ndarray) -> np.ndarray:
    """(T,) height [m] of the lowest weight-bearing contact point per frame (never a hand)."""
    return contact_points(model, q)[:, 2].min(axis=0)


def windowed_speed(p: np.ndarray, fps: float) -> np.ndarray:
    """Speed [m/s] of points p (..., 3, T) over a +-:data:`STANCE_WINDOW` window -> (..., T)."""
    T = p.shape[-1]
    w = max(1, int(round(STANCE_WINDOW * fps)))
    t = np.arange(T)
    lo, hi = np.maximum(t - w, 0), np.minimum(t + w, T - 1)
    span = np.maximum(hi - lo, 1) / fps
    return np.linalg.norm(p[..., hi] - p[..., lo], axis=-2) / span


def supported(model: HumanModel, q: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """The lowest weight-bearing point per frame (T, 3), and whether it stands still (T,)."""
    P = contact_points(model, q)
    k = np.argmin(P[:, 2], axis=0)
    t = np.arange(P.shape[-1])
    speed = windowed_speed(P, fps)[k, t]
    return P[k, :, t], speed < STANCE_SPEED


def fit_floor_plane(pts: np.ndarray) -> np.ndarray | None:
    """Plane z = a + b x + c y under points (N, 3), or None when no slope can be told.

    A slope is fitted only along horizontal directions the points spread over by at least
    :data:`MIN_SPREAD` (a walk's lateral spread is the feet's width, where left and right
    soles differ by a centimetre or two: not a floor slope).  Least squares, refitted on the
    points within :data:`PLANE_BAND` above (or anywhere below) the last fit.
    """
    if len(pts) < 20:
        return None
    c = pts[:, :2].mean(axis=0)
    U = np.linalg.svd(pts[:, :2] - c, full_matrices=False)[2]      # rows: principal directions
    uv = (pts[:, :2] - c) @ U.T
    dirs = [k for k in range(2) if np.ptp(uv[:, k]) >= MIN_SPREAD]
    if not dirs:
        return None
    keep = np.ones(len(pts), dtype=bool)
    for _ in range(4):
        X = np.column_stack([np.ones(keep.sum())] + [uv[keep, k] for k in dirs])
        sol = np.linalg.lstsq(X, pts[keep, 2], rcond=None)[0]
        g = np.zeros(2)
        g[dirs] = sol[1:]
        res = pts[:, 2] - (sol[0] + uv @ g)
        new = res < PLANE_BAND
        if new.sum() < 20 or np.array_equal(new, keep):
            break
        keep = new
    slope = U.T @ g                                                # back to x, y
    return np.array([sol[0] - c @ slope, slope[0], slope[1]])


def tilt(coef: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) that turns the plane z = a + b x + c y level."""
    n = np.array([-coef[1], -coef[2], 1.0])
    n /= np.linalg.norm(n)
    from humo.mocap.rotfit import minimal_rotation

    return minimal_rotation(n, np.array([0.0, 0.0, 1.0]))


def sole_heights(model: HumanModel, q: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Per frame and foot (left, right): the lowest sole point's height [m] (T, 2), and
    whether the foot is in stance (T, 2) bool: its sole's centre moves slower than
    :data:`STANCE_SPEED` and it is at most :data:`STANCE_ABOVE_OTHER` above the other foot."""
    H, speed = [], []
    for g in SOLE_CONTACTS:
        p = contact_points(model, q, (g,))
        H.append(p[:, 2].min(axis=0))
        speed.append(windowed_speed(p.mean(axis=0), fps))
    H, speed = np.stack(H, axis=1), np.stack(speed, axis=1)
    return H, (speed < STANCE_SPEED) & (H - H[:, ::-1] <= STANCE_ABOVE_OTHER)


def lowest_level(z: np.ndarray) -> float:
    """Lower edge [m] of the lowest band :data:`LEVEL_BAND` high holding at least
    :data:`LEVEL_SHARE` of the heights ``z`` (N,) (at least one)."""
    zs = np.sort(np.asarray(z, dtype=float))
    count = np.searchsorted(zs, zs + LEVEL_BAND, side="right") - np.arange(len(zs))
    need = max(1, int(np.ceil(LEVEL_SHARE * len(zs))))
    return float(zs[np.argmax(count >= need)])


def floor_height(model: HumanModel, q: np.ndarray, fps: float, z: np.ndarray) -> float:
    """Height [m] of the floor under the clip q (T, 38), from the supported lowest points'
    heights ``z`` (N,): the lowest support level, balanced between the two soles (see the
    module docstring)."""
    lo = lowest_level(z)
    first = float(np.percentile(z[z <= lo + LEVEL_BAND], FLOOR_PERCENTILE))
    H, stance = sole_heights(model, q, fps)
    on = stance & (H - first < RAISED)
    med = [np.median(H[on[:, k], k]) for k in range(2) if on[:, k].sum() >= MIN_FOOT_FRAMES]
    return float(np.mean(med)) if med else first


def floor_stance(model: HumanModel, q: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Of a clip on the floor (z = 0): sole heights (T, 2) [m] as :func:`sole_heights`, floor
    stance (T, 2) bool (stance less than :data:`RAISED` above the floor), and stance on a
    raised support (T, 2) bool (the rest of the stance)."""
    H, stance = sole_heights(model, q, fps)
    on = stance & (H < RAISED)
    return H, on, stance & ~on


class SoleStats(NamedTuple):
    """A clip's soles in stance [m]: ``median`` over both feet in floor stance, ``left`` and
    ``right`` per foot (NaN without floor stance), ``frames`` foot-frames in floor stance and
    ``raised`` the share of stance on a raised support (0..1)."""

    median: float
    left: float
    right: float
    frames: int
    raised: float

    @property
    def worst_foot(self) -> float:
        """The larger |per-foot median| [m] (NaN when neither foot has floor stance)."""
        v = np.abs([self.left, self.right])
        return float(np.nanmax(v)) if np.isfinite(v).any() else float("nan")


def sole_stats(model: HumanModel, q: np.ndarray, fps: float) -> SoleStats | None:
    """The sole heights of a clip on the floor, q (T, 38); None without floor stance."""
    H, on, raised = floor_stance(model, q, fps)
    if not on.any():
        return None
    foot = [float(np.median(H[on[:, k], k])) if on[:, k].any() else float("nan") for k in range(2)]
    return SoleStats(float(np.median(H[on])), foot[0], foot[1], int(on.sum()),
                     float(raised.sum() / (on.sum() + raised.sum())))
