"""A motion as read from a file, before retargeting: the source skeleton, its per-frame local
joint rotations and root path, and the source's own forward kinematics.

Every reader (ASF/AMC, BVH, DeepMimic) produces a :class:`Motion`.  Conventions:

- J joints in topological order (a parent before its children), joint 0 is the root.
- Source units and axes throughout (CMU: y up, x to the subject's left, z forward, lengths in
  the file's unit).  The joint map says how source axes map to humo's (x forward, y left,
  z up); retargeting applies it.
- At rest (identity local rotations) every joint frame is parallel to the source's world frame
  (true of ASF, BVH and DeepMimic), so a joint's world rotation is the product of the local
  rotations down the chain.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from humo.errors import MocapError

#: CMU and its BVH conversions: x left, y up, z forward -> humo x forward, y left, z up.
CMU_AXES = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A source skeleton.  Shapes: J joints.

    names:   (J,) joint names as in the file.
    parent:  (J,) int, -1 for the root.
    offset:  (J, 3) joint position in the parent's rest frame [source units].
    tail:    (J, 3) the segment a joint moves, from the joint to its end, rest frame
             [source units] (ASF: direction x length; BVH: the first child's offset or the End
             Site; zero when unknown).
    hinge:   (J, 3) unit axis of a one-DOF joint in its rest frame, zero when not a hinge.
    unit:    metres per source length unit, NaN when the file does not say (BVH).
    kind:    the reader that made it: "asf", "bvh" or "deepmimic".

    The source's axes are the joint map's business (:mod:`humo.mocap.jointmap`).
    """

    names: tuple[str, ...]
    parent: np.ndarray
    offset: np.ndarray
    tail: np.ndarray
    hinge: np.ndarray
    unit: float = float("nan")
    kind: str = ""

    def __post_init__(self):
        J = len(self.names)
        for name, shape in (("parent", (J,)), ("offset", (J, 3)), ("tail", (J, 3)), ("hinge", (J, 3))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"Skeleton.{name} must have shape {shape}")
        if J == 0 or self.parent[0] != -1:
            raise ValueError("joint 0 must be the root")
        if np.any(self.parent[1:] >= np.arange(1, J)) or np.any(self.parent[1:] < 0):
            raise ValueError("joints must be in topological order")

    @property
    def n_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(name) from None

    def children(self, j: int) -> np.ndarray:
        return np.flatnonzero(self.parent == j)

    def rest_positions(self) -> np.ndarray:
        """(J, 3) joint positions at rest, root at the origin [source units]."""
        p = np.zeros((self.n_joints, 3))
        for j in range(1, self.n_joints):
            p[j] = p[self.parent[j]] + self.offset[j]
        return p


@dataclass(frozen=True, eq=False)
class Motion:
    """A clip in source form.  Shapes: T frames, J joints.

    local:      (T, J, 3, 3) joint rotations relative to the parent (root: world).
    root:       (T, 3) root joint position [source units, source axes].
    translation: (T, J, 3) per-frame joint translations added to ``offset`` (BVH position
                channels on non-root joints), or None.
    broken:     (B,) indices of frames that held invalid data (missing bones, NaN); their
                values were filled from the nearest good frames.  Reported, never silent.
    """

    name: str
    source: str
    fps: float
    skeleton: Skeleton
    local: np.ndarray
    root: np.ndarray
    translation: np.ndarray | None = None
    broken: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    notes: tuple[str, ...] = ()
    extra: Mapping[str, object] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return self.local.shape[0]

    def world_rotations(self) -> np.ndarray:
        """(T, J, 3, 3) world rotation of every joint frame (source axes)."""
        sk = self.skeleton
        R = np.empty_like(self.local)
        R[:, 0] = self.local[:, 0]
        for j in range(1, sk.n_joints):
            R[:, j] = R[:, sk.parent[j]] @ self.local[:, j]
        return R

    def world_positions(self, R: np.ndarray | None = None) -> np.ndarray:
        """(T, J, 3) world joint positions [source units, source axes]."""
        sk = self.skeleton
        R = self.world_rotations() if R is None else R
        p = np.empty(R.shape[:2] + (3,))
        p[:, 0] = self.root
        for j in range(1, sk.n_joints):
            off = sk.offset[j] if self.translation is None else sk.offset[j] + self.translation[:, j]
            p[:, j] = p[:, sk.parent[j]] + np.einsum("tij,tj->ti", R[:, sk.parent[j]], np.broadcast_to(off, (R.shape[0], 3)))
        return p

    def take(self, frames: np.ndarray) -> "Motion":
        """A copy holding only ``frames`` (an index array or slice)."""
        import dataclasses

        tr = None if self.translation is None else self.translation[frames]
        idx = np.arange(self.n_frames)[frames]
        keep = np.isin(self.broken, idx)
        remap = np.searchsorted(idx, self.broken[keep])
        return dataclasses.replace(self, local=self.local[frames], root=self.root[frames],
                                   translation=tr, broken=remap)


def fill_broken(values: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """Replace rows ``bad`` (T,) bool of ``values`` (T, ...) by the nearest good row before
    them (or after, at the start).  Raises ValueError when no row is good."""
    if not bad.any():
        return values
    good = np.flatnonzero(~bad)
    if len(good) == 0:
        raise ValueError("no good frames")
    T = len(values)
    prev = np.maximum.accumulate(np.where(~bad, np.arange(T), -1))
    src = np.where(prev >= 0, prev, good[0])
    return values[src]


def nice_fps(fps: float) -> float:
    """Round a frame rate that a file rounded ("Frame Time: 0.00833333") back to its integer."""
    r = round(fps)
    return float(r) if r > 0 and abs(fps - r) < 1e-3 * fps else float(fps)


def require(cond: bool, path, line: int | None, message: str) -> None:
    """Raise :class:`MocapError` naming the file (and line) unless ``cond``."""
    if not cond:
        raise MocapError(where(path, line) + message)


def where(path, line: int | None = None) -> str:
    return f"{path}:{line}: " if line is not None else f"{path}: "
