"""Retargeting accuracy: how far humo's segments point from the source's.

- :func:`accuracy`: for every clip, the angle between each humo segment (FK of the
  retargeted q) and the source segment it stands for (FK of the source's own skeleton), per
  frame; aggregated over all frames of all clips.
- :func:`compare`: the same take in two files (e.g. ASF/AMC and its BVH conversion), both
  retargeted, humo segment against humo segment, frame by frame.

Segments are named after humo bodies (``lfemur`` ...), plus ``root`` (pelvis orientation)
and the joint map's report entries for segments humo folds away (``lhand``, ``head``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from humo.errors import MocapError
from humo.mocap.library import discover, read_motion
from humo.mocap.retarget import direction_differences, retarget, segment_errors
from humo.model.skeleton import HumanModel

#: Display order; anything else follows.
ORDER = ("root", "lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot", "lowerback", "upperback", "thorax",
         "lowerneck", "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist", "head", "lhand", "rhand")


@dataclass(frozen=True)
class Table:
    """Per segment: frames, mean, 95th percentile and max angle [deg]."""

    rows: dict[str, tuple[int, float, float, float]]
    clips: int
    frames: int
    outside: dict[str, int]      # DOF -> frames outside the model's limits
    frames_outside: int

    def format(self, title: str = "") -> str:
        out = [title] if title else []
        out.append(f"{'segment':<10} {'mean':>6} {'p95':>6} {'max':>6}   (degrees; {self.frames} frames, {self.clips} clips)")
        for name in sorted(self.rows, key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n)):
            n, mean, p95, mx = self.rows[name]
            out.append(f"{name:<10} {mean:>6.2f} {p95:>6.2f} {mx:>6.2f}")
        if self.outside:
            worst = sorted(self.outside.items(), key=lambda kv: -kv[1])
            out.append(f"frames outside the joint limits: {self.frames_outside} of {self.frames}; by DOF: "
                       + ", ".join(f"{k} {100 * v / self.frames:.1f}%" for k, v in worst))
        return "\n".join(out)


def _table(errs: dict[str, list[np.ndarray]], clips: int, frames: int, outside=None, frames_outside=0) -> Table:
    rows = {}
    for k, v in errs.items():
        a = np.degrees(np.concatenate(v))
        rows[k] = (int(a.size), float(a.mean()), float(np.percentile(a, 95)), float(a.max()))
    return Table(rows, clips, frames, dict(outside or {}), int(frames_outside))


def accuracy(paths: Sequence[str | Path], model: HumanModel, joint_map=None, progress=None) -> Table:
    """Segment direction errors over every clip under ``paths`` (files or folders)."""
    files = [f for p in paths for f in discover(p)]
    if not files:
        raise MocapError(f"{', '.join(map(str, paths))}: no motion files found")
    errs: dict[str, list[np.ndarray]] = {}
    frames = 0
    outside = np.zeros(model.dof, dtype=np.int64)
    frames_outside = 0
    for k, f in enumerate(files):
        motion = read_motion(f)
        r = retarget(motion, model, joint_map if joint_map is not None and motion.skeleton.kind in joint_map.formats else None)
        for name, e in segment_errors(motion, r.q, model, r.binding).items():
            errs.setdefault(name, []).append(e)
        frames += len(r.q)
        outside += r.outside
        frames_outside += r.frames_outside
        if progress is not None:
            progress.update(k + 1, len(files), f.name)
    return _table(errs, len(files), frames, {model.dof_names[i]: int(v) for i, v in enumerate(outside) if v},
                  frames_outside)


def compare(a: str | Path, b: str | Path, model: HumanModel, skip: int = 0, joint_map_b=None) -> Table:
    """Humo segment directions of one take read from two files, frame by frame, from frame
    ``skip`` on.  The frame counts must agree (a BVH's rest frame is dropped on reading)."""
    ma, mb = read_motion(a), read_motion(b)
    ra = retarget(ma, model)
    rb = retarget(mb, model, joint_map_b)
    if len(ra.q) != len(rb.q):
        raise MocapError(f"{b}: {len(rb.q)} frames, but {a} has {len(ra.q)}; not the same take?")
    d = direction_differences(model, ra.q[skip:], rb.q[skip:])
    return _table({k: [v] for k, v in d.items()}, 1, len(ra.q) - skip)
