"""Per-model tables the checker needs: self-collision pairs, axis samples, support capsules,
and the Lipschitz bound of body-point motion per unit of joint change.

Self-collision pairs.  Two capsules are tested against each other unless they belong to the
same body or their bodies are in ``model.allowed_body_pairs``: a body and its parent (always),
the soft-tissue pairs listed in ``configs/human38.yaml`` (``allowed_self_contacts``: thigh on
belly in a squat, shank on thigh when kneeling, upper arm on the upper back, ...), and a held
object with the hand and forearm that hold it (``humo.model.skeleton.attach``), and any pair
of *different* bodies whose capsules already overlap in the model's neutral ``stand`` posture
(with ``configs/human38.yaml`` that is only the pelvis and the upper-back "belly" capsule,
which overlap by 2.7 cm upright: a modelling overlap, not a collision).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.model.skeleton import DOF, HumanModel


@dataclass(frozen=True, eq=False)
class BodyTables:
    radius: np.ndarray        # (C,) [m]
    half_length: np.ndarray   # (C,) [m] half the segment length
    pairs: np.ndarray         # (P, 2) capsule index pairs tested for self-collision
    samples: tuple            # per capsule: fractions (K_c,) along the segment
    spacing: np.ndarray       # (C,) [m] distance between neighbouring samples
    fine_samples: tuple       # the same every centimetre, for capsules near a surface
    fine_spacing: np.ndarray  # (C,) [m]
    lipschitz: np.ndarray     # (38,) [m per unit of q]: max speed of any body point per DOF
    reach: float              # [m] max distance of any capsule surface point from the root

    def support_capsules(self, model: HumanModel, support) -> np.ndarray:
        """(C,) bool: capsules on the bodies of the ``support`` contact groups."""
        bodies = {model.contacts[s][0] for s in support}
        return np.isin(model.capsule_body, list(bodies))


def tables(model: HumanModel, sample_spacing: float = 0.03) -> BodyTables:
    key = ("collision-tables", sample_spacing)
    if key in model._cache:
        return model._cache[key]
    a, b = model.capsule_a, model.capsule_b
    L = np.linalg.norm(b - a, axis=1)
    C = len(L)
    rest = _rest_overlaps(model)
    pairs = []
    for i in range(C):
        for j in range(i + 1, C):
            bi, bj = int(model.capsule_body[i]), int(model.capsule_body[j])
            if bi == bj or (min(bi, bj), max(bi, bj)) in model.allowed_body_pairs or (i, j) in rest:
                continue
            pairs.append((i, j))
    def along(step):
        fr, sp = [], np.zeros(C)
        for c in range(C):
            k = max(2, int(np.ceil(L[c] / step)) + 1)
            fr.append(np.linspace(0.0, 1.0, k))
            sp[c] = L[c] / (k - 1)
        return tuple(fr), sp

    samples, spacing = along(sample_spacing)
    fine_samples, fine_spacing = along(0.01)

    # Distance from each body's joint to the farthest capsule surface point it carries
    # (own capsules and all descendants'), along the kinematic chain: a rigid bound.
    nb = model.n_bodies
    own = np.zeros(nb)
    for c in range(C):
        bc = model.capsule_body[c]
        own[bc] = max(own[bc], max(np.linalg.norm(a[c]), np.linalg.norm(b[c])) + model.capsule_radius[c])
    sub = own.copy()
    for bdy in range(nb - 1, 0, -1):  # bodies are topologically ordered: children after parents
        p = model.body_parent[bdy]
        sub[p] = max(sub[p], np.linalg.norm(model.body_origin[bdy]) + sub[bdy])
    lip = np.zeros(DOF)
    lip[:3] = 1.0
    lip[3:6] = sub[0]
    for bdy in range(1, nb):
        for s in range(3):
            d = model.body_dof[bdy, s]
            if d >= 0:
                lip[d] = sub[bdy]
    t = BodyTables(radius=np.asarray(model.capsule_radius, float), half_length=L / 2.0,
                   pairs=np.array(pairs, dtype=np.int64).reshape(-1, 2), samples=samples,
                   spacing=spacing, fine_samples=fine_samples, fine_spacing=fine_spacing, lipschitz=lip, reach=float(sub[0]))
    model._cache[key] = t
    return t


def _rest_overlaps(model: HumanModel) -> set:
    """Capsule pairs (i, j), i < j, that overlap in the ``stand`` posture (none if absent)."""
    from humo.collision.geometry import segment_segment_distance
    from humo.model.kinematics import capsules

    if "stand" not in model.postures:
        return set()
    p0, p1, r = capsules(model, model.postures["stand"])
    i, j = np.triu_indices(len(r), 1)
    d = segment_segment_distance(p0[i], p1[i], p0[j], p1[j])
    touch = d < r[i] + r[j]
    return {(int(a), int(b)) for a, b in zip(i[touch], j[touch])}
