"""DeepMimic motion files (JSON ``{"Loop": ..., "Frames": [[...], ...]}``), as shipped in the
``pybullet`` package under ``pybullet_data/data/motions/humanoid3d_*.txt``.

Frame layout (read from pybullet's own loader, ``pybullet_envs/deep_mimic/env/
humanoid_pose_interpolator.py``; a test checks it against that code): 44 numbers,

    0 duration [s] | 1:4 root position [m] | 4:8 root orientation (w, x, y, z, world)
    8:12 chest | 12:16 neck | 16:20 right hip | 20 right knee [rad] | 21:25 right ankle
    25:29 right shoulder | 29 right elbow [rad] | 30:34 left hip | 34 left knee
    35:39 left ankle | 39:43 left shoulder | 43 left elbow

Quaternions are (w, x, y, z) local joint rotations; knees and elbows are revolute about the
joint's z axis.  Axes: y up, x forward (the way the character faces), z to its right.  The
skeleton is pybullet's ``humanoid/humanoid.urdf`` at ``globalScaling=0.25`` (the scale
``humanoid_stable_pd.py`` loads it with); a test checks these constants against the URDF.
At rest the character stands with its arms hanging down, not in CMU's T-pose: the joint map
(``jointmaps/deepmimic.yaml``) compensates.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from humo.errors import MocapError
from humo.mocap.text import ABSURD
from humo.mocap.rotfit import elementary
from humo.mocap.source import Motion, Skeleton, nice_fps, where
from humo.model.rotations import quat_to_matrix

log = logging.getLogger(__name__)

#: DeepMimic (x forward, y up, z right) -> humo (x forward, y left, z up).
DEEPMIMIC_AXES = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
URDF_SCALE = 0.25
FRAME_WIDTH = 44

# name, parent, offset in the parent frame (URDF units, x URDF_SCALE), first column of the
# frame row, kind ("q" quaternion, "a" revolute angle about z), tail (URDF units)
_JOINTS = (
    ("root", -1, (0.0, 0.0, 0.0), 4, "q", (0.0, 0.944604, 0.0)),
    ("chest", 0, (0.0, 0.944604, 0.0), 8, "q", (0.0, 0.895576, 0.0)),
    ("neck", 1, (0.0, 0.895576, 0.0), 12, "q", (0.0, 0.7, 0.0)),
    ("right_hip", 0, (0.0, 0.0, 0.339548), 16, "q", (0.0, -1.686184, 0.0)),
    ("right_knee", 3, (0.0, -1.686184, 0.0), 20, "a", (0.0, -1.63948, 0.0)),
    ("right_ankle", 4, (0.0, -1.63948, 0.0), 21, "q", (0.534, -0.2, 0.0)),
    ("right_shoulder", 1, (-0.0962, 0.974, 0.73244), 25, "q", (0.0, -1.099152, 0.0)),
    ("right_elbow", 6, (0.0, -1.099152, 0.0), 29, "a", (0.0, -1.035788, 0.0)),
    ("left_hip", 0, (0.0, 0.0, -0.339548), 30, "q", (0.0, -1.686184, 0.0)),
    ("left_knee", 8, (0.0, -1.686184, 0.0), 34, "a", (0.0, -1.63948, 0.0)),
    ("left_ankle", 9, (0.0, -1.63948, 0.0), 35, "q", (0.534, -0.2, 0.0)),
    ("left_shoulder", 1, (-0.0962, 0.974, -0.73244), 39, "q", (0.0, -1.099152, 0.0)),
    ("left_elbow", 11, (0.0, -1.099152, 0.0), 43, "a", (0.0, -1.035788, 0.0)),
)
JOINT_NAMES = tuple(j[0] for j in _JOINTS)


def skeleton() -> Skeleton:
    """The DeepMimic humanoid, metres, DeepMimic axes."""
    J = len(_JOINTS)
    hinge = np.zeros((J, 3))
    for k, j in enumerate(_JOINTS):
        if j[4] == "a":
            hinge[k] = (0.0, 0.0, 1.0)
    return Skeleton(
        names=JOINT_NAMES,
        parent=np.array([j[1] for j in _JOINTS]),
        offset=np.array([j[2] for j in _JOINTS]) * URDF_SCALE,
        tail=np.array([j[5] for j in _JOINTS]) * URDF_SCALE,
        hinge=hinge,
        unit=1.0,
        kind="deepmimic",
    )


def looks_like_deepmimic(path: str | Path) -> bool:
    """A cheap sniff: a JSON object whose first bytes mention "Frames"."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(512)
    except OSError:
        return False
    return head.lstrip()[:1] == b"{" and b'"Frames"' in head


def read_deepmimic(path: str | Path) -> Motion:
    """Read a DeepMimic motion file.  Raises :class:`MocapError` naming the file (and the
    frame's line where a frame is malformed)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise MocapError(f"{path}: no such file") from None
    except OSError as exc:
        raise MocapError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MocapError(where(path, exc.lineno) + f"not valid JSON ({exc.msg})") from None
    except RecursionError:
        raise MocapError(where(path) + "not valid JSON (nested too deeply)") from None
    if not isinstance(doc, dict) or "Frames" not in doc:
        raise MocapError(where(path) + "a DeepMimic motion is a JSON object with a \"Frames\" list")
    frames = doc["Frames"]
    if not isinstance(frames, list) or not frames:
        raise MocapError(where(path) + "\"Frames\" must be a non-empty list")
    for k, fr in enumerate(frames):
        if not isinstance(fr, list) or len(fr) != FRAME_WIDTH or \
                not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in fr):
            raise MocapError(where(path, _frame_line(text, k)) +
                             f"frame {k} must be a list of {FRAME_WIDTH} numbers (duration, root position, "
                             "quaternions and angles)")
    data = np.array(frames, dtype=float)
    T = data.shape[0]
    # non-finite or absurd (a root a thousand km away, a quaternion that overflows) values
    bad = ~np.all(np.isfinite(data) & (np.abs(data) < ABSURD), axis=1)
    data = np.where(np.isfinite(data) & (np.abs(data) < ABSURD), data, 0.0)
    sk = skeleton()
    local = np.empty((T, sk.n_joints, 3, 3))
    for k, (_, _, _, col, kind, _) in enumerate(_JOINTS):
        if kind == "q":
            q = data[:, col:col + 4]
            n = np.linalg.norm(q, axis=1)
            bad |= ~(n > 1e-6)
            local[:, k] = quat_to_matrix(np.where((n > 1e-6)[:, None], q, [1.0, 0, 0, 0]))
        else:
            local[:, k] = elementary(2, data[:, col])
    notes = []
    if bad.all():
        raise MocapError(where(path) + "every frame is broken (zero quaternions, non-finite or absurd values)")
    if bad.any():
        from humo.mocap.source import fill_broken

        idx = np.flatnonzero(bad)
        notes.append(f"{len(idx)} broken frame(s) (zero quaternions, non-finite or absurd values), filled from the "
                     "previous good frame: " + ", ".join(map(str, idx[:10])) + (" ..." if len(idx) > 10 else ""))
        log.warning("%s: %s", path, notes[-1])
        local = fill_broken(local, bad)
        data = fill_broken(data, bad)
    # A frame's duration is the time to the next one; the last frame's is 0 (nothing follows).
    dur = data[:-1, 0] if T > 1 else data[:, 0]
    if not np.all(dur > 0):
        raise MocapError(where(path) + "frame durations must be positive (all but the last frame)")
    dt = float(np.median(dur))
    if np.any(np.abs(dur - dt) > 1e-3 * dt):
        notes.append(f"frame durations vary ({dur.min():.5f}..{dur.max():.5f} s); using the median {dt:.5f} s")
        log.warning("%s: %s", path, notes[-1])
    return Motion(name=path.stem, source=str(path), fps=nice_fps(1.0 / dt), skeleton=sk, local=local,
                  root=data[:, 1:4].copy(), broken=np.flatnonzero(bad), notes=tuple(notes),
                  extra={"loop": doc.get("Loop")})


def pybullet_motions_dir() -> Path:
    """pybullet_data's DeepMimic motions folder.  Raises :class:`MocapError` with the install
    hint when pybullet is missing."""
    try:
        import pybullet_data  # noqa: PLC0415 - optional dependency
    except ImportError:
        raise MocapError("the embedded 'deepmimic' motions come from the optional pybullet package; "
                         "install it with: pip install 'humo[demo]'  (or: pip install pybullet)") from None
    d = Path(pybullet_data.getDataPath()) / "data" / "motions"
    if not d.is_dir():
        raise MocapError(f"pybullet is installed but {d} is missing; reinstall it: pip install --force-reinstall pybullet")
    return d


def pybullet_clips() -> list[Path]:
    """The humanoid DeepMimic clips shipped with pybullet (sorted)."""
    return sorted(pybullet_motions_dir().glob("humanoid3d_*.txt"))


def _frame_line(text: str, k: int) -> int | None:
    """1-based line of the k-th frame list inside "Frames" (a best effort for messages)."""
    i = text.find('"Frames"')
    if i < 0:
        return None
    i = text.find("[", i)
    depth, count = 0, -1
    for pos in range(i, len(text)):
        c = text[pos]
        if c == "[":
            depth += 1
            if depth == 2:
                count += 1
                if count == k:
                    return text.count("\n", 0, pos) + 1
        elif c == "]":
            depth -= 1
    return None
