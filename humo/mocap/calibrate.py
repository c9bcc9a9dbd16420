"""Measuring a conversion's rest-pose compensation from one take available in two formats.

A converted clip (e.g. CMU's Daz-named BVH) moves every joint frame like the original ASF/AMC
bone frame it was made from, up to a constant rotation per joint: the difference between the
two rest skeletons.  Given the same take in both formats, that constant is the chordal mean
of ``R_src(t)^T R_ref(t)`` over the frames, with R_ref the humo body orientation retargeted
from the reference (ASF/AMC) take and R_src the converted joint's world rotation (humo axes).
The result goes into the joint map as explicit ``rest: [z, y, x]`` angles; the shipped
``jointmaps/daz.yaml`` holds the values measured on take 02_01 (a test re-measures them).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from humo.mocap import rotfit
from humo.mocap.jointmap import JointMap
from humo.mocap.retarget import bind
from humo.mocap.source import Motion
from humo.model.kinematics import pose_soa
from humo.model.rotations import matrix_to_euler_zyx, rotation_angle
from humo.model.skeleton import HumanModel


@dataclasses.dataclass(frozen=True)
class RestFit:
    body: str
    rest: np.ndarray          # (3, 3) O_b, humo axes
    zyx_deg: np.ndarray       # (3,) the same as Z-Y-X Euler angles [deg]
    spread_deg: float         # mean angle between the per-frame estimates and the fit [deg]


def fit_rest(reference_q: np.ndarray, motion: Motion, model: HumanModel, jmap: JointMap,
             frames: slice | np.ndarray = slice(None)) -> list[RestFit]:
    """Fit O_b for every mapped body of ``jmap`` so that ``R_src O_b`` matches the humo body
    orientations of ``reference_q`` (T, 38), frame for frame (``frames`` selects which)."""
    if len(reference_q) != motion.n_frames:
        raise ValueError(f"the reference has {len(reference_q)} frames, the motion {motion.n_frames}")
    binding = bind(jmap, motion.skeleton, model, motion.source)
    P = jmap.axes
    Rs = P @ motion.world_rotations()[frames] @ P.T
    Rref = pose_soa(model, reference_q[frames]).R.transpose(0, 3, 1, 2)  # (B, T, 3, 3)
    out = []
    for b, name in enumerate(model.body_names):
        j = binding.joint[b]
        if j < 0:
            continue
        each = np.swapaxes(Rs[:, j], -1, -2) @ Rref[b]
        O = rotfit.chordal_mean(each, axis=0)
        spread = float(np.degrees(rotation_angle(each, O[None]).mean()))
        out.append(RestFit(name, O, np.degrees(matrix_to_euler_zyx(O)), spread))
    return out


def with_rest(jmap: JointMap, fits: list[RestFit] | str) -> JointMap:
    """A copy of ``jmap`` with explicit rest rotations from ``fits``, or with every body's
    rest set to ``"auto"`` (those with a segment) / ``"inherit"`` when ``fits == "auto"``."""
    bodies = dict(jmap.bodies)
    if isinstance(fits, str):
        for name, bm in bodies.items():
            bodies[name] = dataclasses.replace(bm, rest="auto" if bm.to is not None else "inherit")
    else:
        for f in fits:
            bodies[f.body] = dataclasses.replace(bodies[f.body], rest=f.rest)
    from types import MappingProxyType

    return dataclasses.replace(jmap, bodies=MappingProxyType(bodies))


def rest_yaml(fits: list[RestFit]) -> str:
    """The fitted rests as YAML lines to paste into a joint map's bodies."""
    return "\n".join(f"  {f.body}: rest [{f.zyx_deg[0]:.2f}, {f.zyx_deg[1]:.2f}, {f.zyx_deg[2]:.2f}]"
                     f"   # spread {f.spread_deg:.1f} deg" for f in fits)



