"""BVH export of humo motions, and a reader for BVH files with humo's skeleton (through
humo's one BVH parser, :func:`humo.mocap.bvh.parse_bvh`).

What the file holds (a normal CMU-style BVH; Blender, MotionBuilder and any BVH tool read it):

- One JOINT per body of the model, named after the CMU bones (root, lfemur, ltibia, lfoot,
  ..., lowerneck, lhumerus, lradius, lwrist, ...), in depth-first order; each leaf has an
  ``End Site`` at the end of its bone.  ``OFFSET`` is ``model.body_origin`` (the joint in its
  parent's frame; the root's is 0).
- **Y up, CMU axes**: x_bvh = y_humo (the body's left), y_bvh = z_humo (up), z_bvh = x_humo
  (forward), so ``v_bvh = P^T v_humo`` with ``P = CMU_TO_HUMO``.  That is the axis convention
  of the CMU BVH conversions and of Blender's BVH importer defaults (Up: Y, Forward: -Z is
  only the mapping Blender applies; the figure stands upright with no option changed).
- **Units: metres** by default (``unit="cm"`` or ``"in"`` on request), so Blender imports the
  figure at 1.75 m with its default scale of 1.
- Root channels ``Xposition Yposition Zposition Yrotation Xrotation Zrotation``: the root
  position in BVH axes, then humo's yaw, pitch, roll in degrees, unchanged: humo's
  ``Rz(yaw) Ry(pitch) Rx(roll)`` written in y-up axes is ``Ry(yaw) Rx(pitch) Rz(roll)``.
- Joint channels ``Zrotation Yrotation Xrotation`` [deg]: the Z-Y-X Euler angles of the
  joint's local rotation in its parent-aligned BVH axes.  humo's local rotation is
  ``A Rz(rz) Ry(ry) Rx(rx) A^T``; in BVH axes that is ``C Rz Ry Rx C^T`` with ``C = P^T A``,
  the ASF's own axis matrix.  For the spine and neck (ASF axis 0 0 0) the channels are q's
  angles themselves; for the other joints they are the same rotation in the BVH's axes, and
  :func:`read_humo_bvh` recovers q from them exactly (``C^T L C`` -> Euler).

Exactness: frame values carry 10 decimals (1e-10 degree), so q comes back to ~1e-11 rad.
The one exception is a 3-DOF joint at ry = +-90 degrees (the humerus can reach it, at its
limit): there rx and rz are not separate in any rotation encoding, only their sum or
difference is, so the reader returns an equivalent pair; the pose, and every position, is
the same.

**Frame rate: exactly ``fps``** (default 30; ``Frame Time`` is written with the digits that
parse back to ``1 / fps`` exactly, ``0.03333333333333333``), because BVH has one frame time
and Blender and MotionBuilder set their scene rate from it.  A timed motion is resampled
onto ``t[0] + k / fps`` by linear interpolation; the last frame is the first at or past the
end, holding the last configuration (at most one frame's time is added: see
:func:`humo.export.timing.uniform_clock`).  A motion already on that clock, and a path
without ``t`` (one node per frame at ``fps``), are written frame for frame.

Shapes: ``Q`` (T, 38) [m, rad]; B = 17 bodies; angles in the file are degrees.
"""
from __future__ import annotations

import io
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from humo.errors import MocapError
from humo.io.atomic import write_atomic
from humo.export.timing import frame_rate, resample, timeline, uniform_clock
from humo.export.geometry import joint_matrices
from humo.mocap.bvh import parse_bvh
from humo.model.skeleton import CMU_TO_HUMO, DOF, HumanModel

log = logging.getLogger(__name__)

P = CMU_TO_HUMO  # v_humo = P @ v_bvh
UNITS = {"m": 1.0, "cm": 100.0, "in": 1.0 / 0.0254}
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation")
JOINT_CHANNELS = ("Zrotation", "Yrotation", "Xrotation")
_ROT = ("Xrotation", "Yrotation", "Zrotation")
_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


@dataclass(frozen=True)
class BvhInfo:
    """What :func:`write_bvh` wrote: frame count, frame rate [1/s] and frame time
    (``1 / fps``) [s], whether the motion was resampled onto that clock, and how many
    configurations it had before."""

    path: Path
    frames: int
    frame_time: float
    resampled: bool
    fps: float
    source_frames: int


# ------------------------------------------------------------------------------------------
# writing
# ------------------------------------------------------------------------------------------
def dfs_order(model: HumanModel) -> list[int]:
    """Bodies in depth-first order from the root, children in model order: the order of the
    BVH hierarchy and of the channels in each frame line."""
    children = {b: [] for b in range(model.n_bodies)}
    for b in range(1, model.n_bodies):
        children[int(model.body_parent[b])].append(b)
    out: list[int] = []

    def visit(b: int) -> None:
        out.append(b)
        for c in children[b]:
            visit(c)

    visit(0)
    return out


def _axis_frames(model: HumanModel) -> np.ndarray:
    """(B, 3, 3) ``C = P^T A``: each joint's DOF axes in BVH (CMU) axes."""
    return np.einsum("ji,bjk->bik", P, model.body_axes)


def bvh_channels(model: HumanModel, Q: np.ndarray, unit: str = "m") -> np.ndarray:
    """The frame values of a humo BVH: (T, 38) -> (T, 6 + 3 (B - 1)) in :func:`dfs_order`;
    positions in ``unit``, angles in degrees."""
    scale = _scale(unit)
    Qf = np.asarray(Q, dtype=float).reshape(-1, DOF)
    C = _axis_frames(model)
    L = np.einsum("bij,nbjk,blk->nbil", C, joint_matrices(model, Qf), C)  # C M C^T
    zyx = np.degrees(_matrix_to_zyx(L))  # (N, B, 3)
    order = dfs_order(model)
    cols = [(Qf[:, 0:3] @ P) * scale, np.degrees(Qf[:, 3:6])]  # p_bvh = P^T p; yaw, pitch, roll
    cols += [zyx[:, b] for b in order[1:]]
    return np.concatenate(cols, axis=1)


def bvh_text(model: HumanModel, Q: np.ndarray, frame_time: float, unit: str = "m") -> str:
    """A complete BVH file for (T, 38) configurations played every ``frame_time`` seconds."""
    scale = _scale(unit)
    order = dfs_order(model)
    children = {b: [c for c in order if model.body_parent[c] == b] for b in order}
    lines = ["HIERARCHY"]

    def vec(v: np.ndarray) -> str:
        return " ".join(f"{x:.8f}" for x in (P.T @ v) * scale)

    def joint(b: int, depth: int) -> None:
        pad = "\t" * depth
        head = "ROOT" if b == 0 else "JOINT"
        lines.append(f"{pad}{head} {model.body_names[b]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {vec(model.body_origin[b])}")
        ch = ROOT_CHANNELS if b == 0 else JOINT_CHANNELS
        lines.append(f"{pad}\tCHANNELS {len(ch)} {' '.join(ch)}")
        for c in children[b]:
            joint(c, depth + 1)
        if not children[b]:
            lines.append(f"{pad}\tEnd Site")
            lines.append(f"{pad}\t{{")
            lines.append(f"{pad}\t\tOFFSET {vec(model.body_bone[b])}")
            lines.append(f"{pad}\t}}")
        lines.append(f"{pad}}}")

    joint(0, 0)
    values = bvh_channels(model, Q, unit)
    # repr: the shortest digits that parse back to this very float, so 1/30 reads as 1/30
    lines += ["MOTION", f"Frames: {len(values)}", f"Frame Time: {float(frame_time)!r}"]
    buf = io.StringIO()
    np.savetxt(buf, values, fmt="%.10f", delimiter=" ")  # 1e-10 deg: exact well past 1e-6 rad
    return "\n".join(lines) + "\n" + buf.getvalue()


def write_bvh(path: str | Path, model: HumanModel, Q: np.ndarray, t: np.ndarray | None = None, *,
              fps: float | None = None, unit: str = "m") -> BvhInfo:
    """Write (T, 38) configurations as a BVH file at exactly ``fps`` frames per second
    (default 30), atomically.  ``t`` (T,) [s] times them; None plays one configuration per
    frame.  A timed motion not on the clock ``t[0] + k / fps`` is resampled onto it, the
    last frame holding the last configuration."""
    Q = np.asarray(Q, dtype=float)
    rate = frame_rate(fps)
    times = timeline(len(Q), t, rate)
    clock, step = uniform_clock(times, rate)
    resampled = not (len(clock) == len(times) and np.allclose(clock, times, rtol=0, atol=1e-9))
    Qu = resample(Q, times, clock) if resampled else Q
    if resampled:
        log.info("BVH: resampled %d frames over %.4f s onto %d at %g fps", len(Q), times[-1] - times[0],
                 len(Qu), rate)
    path = write_atomic(path, bvh_text(model, Qu, step, unit).encode())
    return BvhInfo(path, len(Qu), step, resampled, rate, len(Q))


# ------------------------------------------------------------------------------------------
# reading
# ------------------------------------------------------------------------------------------
def read_humo_bvh(path: str | Path, model: HumanModel | None = None, unit: str = "m") -> tuple[np.ndarray, np.ndarray]:
    """Read a BVH file with humo's skeleton (as :func:`write_bvh` writes it) back into
    configurations: -> ``Q`` (F, 38) [m, rad], ``t`` (F,) [s].

    Any channel order is accepted; angles come back inside the joint limits where a 2π shift
    puts them there.  Rotation about a DOF the model drops is lost (logged).  A file cut short
    keeps its complete frames (logged), as every BVH read does.  For BVH files with other
    skeletons (the CMU conversions), use the mocap readers.
    """
    from humo import model as model_mod

    model = model if model is not None else model_mod.load()
    path = Path(path)
    scale = _scale(unit)
    bvh = parse_bvh(path)
    index = {n: j for j, n in enumerate(bvh.names)}
    missing = [n for n in model.body_names if n not in index]
    if missing:
        raise MocapError(f"{path}: joint {missing[0]!r} missing: not a humo-skeleton BVH "
                         f"(joints: {', '.join(bvh.names[:6])}...)")
    for b, name in enumerate(model.body_names):
        par = int(model.body_parent[b])
        fpar = int(bvh.parent[index[name]])
        if (par < 0) != (fpar < 0) or (par >= 0 and bvh.names[fpar] != model.body_names[par]):
            raise MocapError(f"{path}: joint {name!r} has the wrong parent for humo's skeleton")

    F = len(bvh.values)
    local = bvh.local_rotations()
    Q = np.zeros((F, DOF))
    r = index["root"]
    cols, ch = bvh.values[:, bvh.columns(r)], bvh.channel_names(r)
    for k, c in enumerate(ch):
        if c in _POS:
            Q[:, _POS[c]] = cols[:, k] / scale
    Q[:, 0:3] = Q[:, 0:3] @ P.T  # p_humo = P p_bvh
    if tuple(c for c in ch if c in _ROT) == ROOT_CHANNELS[3:]:
        rot = [c for c in ch if c in _ROT]
        Q[:, 3:6] = np.radians(cols[:, [ch.index(c) for c in rot]])  # yaw, pitch, roll as written
    else:
        Rh = P @ local[:, r] @ P.T
        zyx = _matrix_to_zyx(Rh)
        zyx[:, 0] = np.unwrap(zyx[:, 0])
        Q[:, 3:6] = zyx

    C = _axis_frames(model)
    lost = 0.0
    for b in range(1, model.n_bodies):
        M = np.einsum("ji,njk,kl->nil", C[b], local[:, index[model.body_names[b]]], C[b])
        slots = model.body_dof[b]
        kept = slots >= 0
        if kept.all():
            zyx = _matrix_to_zyx(M)
            ang = zyx[:, ::-1]  # x, y, z
        elif kept[0] and kept[2] and not kept[1]:  # Rz Rx
            ang = np.stack([np.arctan2(M[:, 2, 1], M[:, 2, 2]), np.zeros(F), np.arctan2(M[:, 1, 0], M[:, 0, 0])], 1)
        elif kept.sum() == 1:
            s = int(np.flatnonzero(kept)[0])
            a = [np.arctan2(M[:, 2, 1], M[:, 2, 2]), np.arctan2(M[:, 0, 2], M[:, 0, 0]),
                 np.arctan2(M[:, 1, 0], M[:, 0, 0])][s]
            ang = np.zeros((F, 3))
            ang[:, s] = a
        else:  # pragma: no cover - the model loader rejects other patterns for kinematics too
            raise MocapError(f"{path}: unsupported DOF pattern on {model.body_names[b]}")
        for s in np.flatnonzero(kept):
            Q[:, slots[s]] = ang[:, s]
        back = joint_matrices(model, Q)[:, b]
        lost = max(lost, float(np.max(np.abs(back - M))) if F else 0.0)
    if lost > 1e-6:
        log.warning("%s: rotation about dropped DOFs was lost (up to %.3g in matrix entries)", path, lost)
    Q[:, 6:] = _into_limits(Q[:, 6:], model.lower[6:], model.upper[6:])
    return Q, np.arange(F) * bvh.frame_time


# ------------------------------------------------------------------------------------------
def _scale(unit: str) -> float:
    try:
        return UNITS[unit]
    except KeyError:
        raise MocapError(f"unknown BVH unit {unit!r}; units: {', '.join(UNITS)}") from None


def _matrix_to_zyx(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 3) Z-Y-X Euler angles (z, y, x) [rad], y in [-pi/2, pi/2].

    The pitch comes from atan2 rather than arcsin, which keeps full precision next to the
    singularity (arcsin loses half the digits there)."""
    cy = np.hypot(R[..., 0, 0], R[..., 1, 0])
    y = np.arctan2(-R[..., 2, 0], cy)
    regular = cy > 1e-12
    z = np.where(regular, np.arctan2(R[..., 1, 0], R[..., 0, 0]), np.arctan2(-R[..., 0, 1], R[..., 1, 1]))
    x = np.where(regular, np.arctan2(R[..., 2, 1], R[..., 2, 2]), 0.0)
    return np.stack([z, y, x], axis=-1)


def _into_limits(a: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Shift angles (..., n) by -2π, 0 or 2π, whichever lands closest to [lo, hi] (0 on ties)."""
    cand = np.stack([a, a - 2 * np.pi, a + 2 * np.pi])
    gap = np.maximum(np.maximum(lo - cand, cand - hi), 0.0)
    k = np.argmin(gap + 1e-12 * (np.arange(3) > 0)[(slice(None),) + (None,) * a.ndim], axis=0)
    return np.take_along_axis(cand, k[None], 0)[0]
