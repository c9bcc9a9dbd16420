"""Segment inertial parameters of de Leva (1996), adult male.

P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
J. Biomechanics 29(9):1223-1230, 1996, Table 4 (males, 73.0 kg, 1.741 m).

Each row: segment length [mm] of the reference subject, mass [% of body mass], CoM position
[% of length from the segment's *origin* point], radii of gyration [% of length] about the
sagittal (antero-posterior), transverse (medio-lateral) and longitudinal axes, and de Leva's
origin -> end landmarks.  humo's YAML names the segment and the two landmarks as points in
the body frame; :func:`segment_inertia` turns that into mass, CoM and a 3x3 inertia.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Reference stature of de Leva's male sample [m] and the total of his listed lengths.
REFERENCE_HEIGHT_MM = 1741.0


@dataclass(frozen=True)
class DeLevaSegment:
    length_mm: float
    mass_pct: float
    com_pct: float
    r_sagittal_pct: float
    r_transverse_pct: float
    r_longitudinal_pct: float
    origin: str
    end: str


TABLE: dict[str, DeLevaSegment] = {
    "head": DeLevaSegment(242.9, 6.94, 59.76, 36.2, 37.6, 31.2, "VERT", "CERV"),
    "upper_trunk": DeLevaSegment(242.1, 15.96, 29.99, 71.6, 45.4, 65.9, "CERV", "XYPH"),
    "middle_trunk": DeLevaSegment(215.5, 16.33, 45.02, 48.2, 38.3, 46.8, "XYPH", "OMPH"),
    "lower_trunk": DeLevaSegment(145.7, 11.17, 61.15, 61.5, 55.1, 58.7, "OMPH", "MIDH"),
    "upper_arm": DeLevaSegment(281.7, 2.71, 57.72, 28.5, 26.9, 15.8, "SJC", "EJC"),
    "forearm": DeLevaSegment(268.9, 1.62, 45.74, 27.6, 26.5, 12.1, "EJC", "WJC"),
    "hand": DeLevaSegment(86.2, 0.61, 79.00, 62.8, 51.3, 40.1, "WJC", "MET3"),
    "thigh": DeLevaSegment(422.2, 14.16, 40.95, 32.9, 32.9, 14.9, "HJC", "KJC"),
    "shank": DeLevaSegment(434.0, 4.33, 44.59, 25.5, 24.9, 10.3, "KJC", "LMAL"),
    "foot": DeLevaSegment(258.1, 1.37, 44.15, 25.7, 24.5, 12.4, "HEEL", "TTIP"),
}


def segment_inertia(
    name: str,
    origin: np.ndarray,
    end: np.ndarray,
    body_mass: float,
    share: tuple[float, float] = (0.0, 1.0),
) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], CoM (3,) [m] and inertia about the CoM (3, 3) [kg m^2] in the body frame.

    ``origin`` and ``end`` are de Leva's two landmarks of the segment, (3,) in the body frame.
    ``share = (a, b)`` gives this body the part of the segment between fractions ``a`` and
    ``b`` of the way from origin to end (a body that holds half a trunk segment).  A share
    gets the mass fraction ``b - a`` of the segment; its CoM is the midpoint of its part,
    shifted by the segment's own CoM offset from mid-length, so that the shares of one
    segment add up to de Leva's mass and CoM; its transverse inertia is reduced by the
    parallel-axis term so that the shares add up to de Leva's inertia about the whole CoM.
    """
    seg = TABLE[name]
    origin = np.asarray(origin, float)
    end = np.asarray(end, float)
    axis = end - origin
    length = float(np.linalg.norm(axis))
    if length <= 0:
        raise ValueError(f"de Leva segment {name!r} has zero length")
    u = axis / length
    a, b = share
    frac = b - a
    mass = body_mass * seg.mass_pct / 100.0 * frac
    f_com = seg.com_pct / 100.0
    f_piece = 0.5 * (a + b) + (f_com - 0.5)
    com = origin + f_piece * axis
    d = (f_piece - f_com) * length  # offset of this share's CoM from the whole segment's CoM
    r_s, r_t, r_l = (seg.r_sagittal_pct / 100 * length, seg.r_transverse_pct / 100 * length,
                     seg.r_longitudinal_pct / 100 * length)
    i_s = mass * max(r_s**2 - d**2, 0.05 * r_s**2)
    i_t = mass * max(r_t**2 - d**2, 0.05 * r_t**2)
    i_l = mass * r_l**2
    # Principal frame: longitudinal along the segment; sagittal axis is the one closest to the
    # body's forward x; transverse completes the frame.
    ap = np.array([1.0, 0.0, 0.0]) - u[0] * u
    if np.linalg.norm(ap) < 1e-6:  # a segment along x (the foot): sagittal axis is then z
        ap = np.array([0.0, 0.0, 1.0]) - u[2] * u
    ap /= np.linalg.norm(ap)
    ml = np.cross(u, ap)
    E = np.stack([ap, ml, u], axis=1)
    inertia = E @ np.diag([i_s, i_t, i_l]) @ E.T
    return mass, com, inertia
