"""Broken source data: bones far outside human range, or flipping between frames.

Real takes hold bones folded back on themselves (a head at 165 degrees on the neck, a joint
solved the wrong way round by the capture software).  Such frames are *named* (clip, bone,
frames) and, by default, left out of the posture database for the body component that holds
the bone; the rest of the frame is kept.

Checks, on the angles each humo body wanted (its unconstrained fit, before limits):

- **far outside**: a DOF beyond the model's joint limit by more than :data:`FAR_DEG`.
  The model's limits are a generous human range; the worst real, unbroken CMU frames go
  21 degrees past them (a deep forward bend), the broken ones 100 degrees and more.
- **flip**: the bone direction, in its parent's frame, turns by more than :data:`FLIP_DEG` in one frame *and*
  faster than :data:`FLIP_SPEED`; the frames from such a jump to the jump back are broken.

Shapes: q (T, 38) [rad]; frames are 0-based indices into the clip as read.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.model.kinematics import pose_soa
from humo.model.skeleton import HumanModel

FAR_DEG = 45.0
FLIP_DEG = 45.0
FLIP_SPEED = 2500.0  # deg/s


@dataclass(frozen=True)
class BrokenBone:
    """One humo body whose source data is broken in ``frames`` (K,) int."""

    body: str
    component: str
    frames: np.ndarray
    reason: str

    def describe(self, clip: str) -> str:
        return f"{clip}: bone {self.body} ({self.component}) {self.reason} in {len(self.frames)} frame(s), counted from 0: " \
               f"{frame_ranges(self.frames)}"


def frame_ranges(frames: np.ndarray, limit: int = 6) -> str:
    """'3-9, 40, 52-60' for sorted frame indices (at most ``limit`` ranges shown)."""
    frames = np.asarray(frames)
    if frames.size == 0:
        return "none"
    cut = np.flatnonzero(np.diff(frames) > 1)
    starts = np.r_[frames[0], frames[cut + 1]]
    ends = np.r_[frames[cut], frames[-1]]
    parts = [f"{a}" if a == b else f"{a}-{b}" for a, b in zip(starts, ends)]
    more = f" ... ({len(parts) - limit} more ranges)" if len(parts) > limit else ""
    return ", ".join(parts[:limit]) + more


def find_broken(model: HumanModel, wanted: np.ndarray, fps: float) -> list[BrokenBone]:
    """The humo bodies whose wanted angles (T, 38) are far outside the limits or flip."""
    T = len(wanted)
    over = np.maximum(model.lower - wanted, 0.0) + np.maximum(wanted - model.upper, 0.0)
    over[:, :4] = 0.0  # root translation and yaw have no human range
    comp_of = {}
    for c, idx in model.components.items():
        for i in np.asarray(idx):
            comp_of[int(i)] = c
    R = pose_soa(model, wanted).R                              # (B, 3, 3, T)
    d = model.body_bone / np.maximum(np.linalg.norm(model.body_bone, axis=1, keepdims=True), 1e-12)
    # in the parent's frame: a child carried along by a flipping parent is not itself broken
    Rloc = np.einsum("bjit,bjkt->btik", R[model.body_parent], R)
    dirs = np.einsum("btij,bj->bti", Rloc, d)                  # (B, T, 3)
    out = []
    for b in range(1, model.n_bodies):
        dofs = model.body_dof[b][model.body_dof[b] >= 0]
        if dofs.size == 0:
            continue
        far = np.degrees(over[:, dofs].max(axis=1)) > FAR_DEG
        flip = np.zeros(T, dtype=bool)
        if T > 1 and np.linalg.norm(d[b]) > 0:
            step = np.degrees(np.arccos(np.clip(np.sum(dirs[b, 1:] * dirs[b, :-1], axis=1), -1, 1)))
            jumps = np.flatnonzero((step > FLIP_DEG) & (step * fps > FLIP_SPEED))
            # frames jumps[0]+1 .. jumps[1], jumps[2]+1 .. jumps[3], ...: out and back
            for k in range(0, len(jumps), 2):
                a = jumps[k] + 1
                e = jumps[k + 1] + 1 if k + 1 < len(jumps) else a + 1
                flip[a:e] = True
        bad = far | flip
        if not bad.any():
            continue
        reasons = []
        if far.any():
            reasons.append(f"beyond its joint limits by up to {np.degrees(over[far][:, dofs].max()):.0f} deg")
        if flip.any():
            reasons.append("flips between frames")
        out.append(BrokenBone(model.body_names[b], comp_of[int(dofs[0])], np.flatnonzero(bad), " and ".join(reasons)))
    return out


def component_mask(model: HumanModel, broken: list[BrokenBone], T: int) -> np.ndarray:
    """(T, C) bool, C = model.components in order: frames broken for each component.

    A component is also broken where its parent component is: its database postures record
    the parent's configuration (the conditional distance of the blend criteria uses it).
    """
    comps = list(model.components)
    mask = np.zeros((T, len(comps)), dtype=bool)
    for bb in broken:
        mask[bb.frames, comps.index(bb.component)] = True
    for k, c in enumerate(comps):  # components are listed parents first
        par = model.parent_component[c]
        if par is not None:
            mask[:, k] |= mask[:, comps.index(par)]
    return mask
