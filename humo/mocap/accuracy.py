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

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from humo.errors import HumoError, MocapError
from humo.mocap.library import discover, read_motion
from humo.mocap.floor import SoleStats, sole_stats
from humo.mocap.retarget import direction_differences, retarget, segment_errors, solve
from humo.model.skeleton import HumanModel

log = logging.getLogger(__name__)

#: Display order; anything else follows.
ORDER = ("root", "lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot", "lowerback", "upperback", "thorax",
         "lowerneck", "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist", "head", "lhand", "rhand")

#: Issue 13's targets: stored vs unconstrained segment direction on unforced frames [deg] ...
KEPT_MEAN_TARGET, KEPT_P95_TARGET = 1.0, 5.0
#: ... and the median sole height in floor stance, per clip [m].
SOLE_TARGET = 0.01


@dataclass(frozen=True)
class Table:
    """Per segment: frames, mean, 95th percentile and max angle [deg].

    ``accuracy`` fills the rest: ``free`` the same rows for the unconstrained fit (``rows`` is
    then what the database stores, the fit inside the joint limits), ``kept`` per segment the
    angle between the stored and the unconstrained direction over the frames where the
    segment's own joint is not held at a limit, ``forced`` per segment the share of frames
    where it is, ``soles`` per clip its soles in floor stance (:class:`SoleStats`), ``skipped``
    the files that could not be read, with the reason.
    """

    rows: dict[str, tuple[int, float, float, float]]
    clips: int
    frames: int
    outside: dict[str, int]      # DOF -> frames outside the model's limits
    frames_outside: int
    free: dict[str, tuple[int, float, float, float]] = field(default_factory=dict)
    kept: dict[str, tuple[int, float, float, float]] = field(default_factory=dict)
    forced: dict[str, float] = field(default_factory=dict)
    soles: dict[str, SoleStats] = field(default_factory=dict)
    skipped: tuple[str, ...] = ()
    #: per clip, the ``kept`` rows of that clip alone
    kept_by_clip: dict[str, dict[str, tuple[int, float, float, float]]] = field(default_factory=dict)

    def format(self, title: str = "") -> str:
        out = [title] if title else []
        order = sorted(self.rows, key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n))
        if not self.free:
            out.append(f"{'segment':<10} {'mean':>6} {'p95':>6} {'max':>6}   (degrees; {self.frames} frames, {self.clips} clips)")
            for name in order:
                n, mean, p95, mx = self.rows[name]
                out.append(f"{name:<10} {mean:>6.2f} {p95:>6.2f} {mx:>6.2f}")
        else:
            out.append(f"segment direction vs the source [deg]; {self.frames} frames, {self.clips} clips")
            out.append(f"{'':<10} {'stored (within limits)':^20}   {'unconstrained fit':^20}   {'stored vs unconstr.':^20}  forced")
            out.append(f"{'segment':<10} " + "   ".join([f"{'mean':>6} {'p95':>6} {'max':>6}"] * 3) + "  frames")
            for name in order:
                cells = []
                for tab in (self.rows, self.free, self.kept):
                    r = tab.get(name)
                    cells.append(f"{r[1]:>6.2f} {r[2]:>6.2f} {r[3]:>6.2f}" if r else f"{'-':>6} {'-':>6} {'-':>6}")
                f = self.forced.get(name)
                out.append(f"{name:<10} " + "   ".join(cells) + (f"  {100 * f:5.1f}%" if f is not None else ""))
            out.append("(stored vs unconstrained: over the frames where the segment's own joint is not held at a "
                       "limit; forced: the share where it is)")
            if self.kept:
                out.extend(self.format_kept())
        if self.outside:
            worst = sorted(self.outside.items(), key=lambda kv: -kv[1])
            out.append(f"frames outside the joint limits: {self.frames_outside} of {self.frames}; by DOF: "
                       + ", ".join(f"{k} {100 * v / self.frames:.1f}%" for k, v in worst))
        if self.soles:
            out.extend(self.format_soles())
        for sk in self.skipped:
            out.append(f"skipped {sk}")
        return "\n".join(out)


    def kept_worst(self) -> dict[str, tuple[float, str, float, str]]:
        """Per clip: the largest segment mean and p95 [deg] of stored vs unconstrained on
        unforced frames, each with its segment."""
        out = {}
        for clip, rows in self.kept_by_clip.items():
            if rows:
                wm = max(rows, key=lambda k: rows[k][1])
                wp = max(rows, key=lambda k: rows[k][2])
                out[clip] = (rows[wm][1], wm, rows[wp][2], wp)
        return out

    def format_kept(self) -> list[str]:
        """Lines on stored vs unconstrained, against the targets, over all and per clip."""
        wm = max(self.kept, key=lambda k: self.kept[k][1])
        wp = max(self.kept, key=lambda k: self.kept[k][2])
        out = [f"stored vs unconstrained, unforced frames, all clips: largest segment mean {self.kept[wm][1]:.2f} deg "
               f"({wm}; target < {KEPT_MEAN_TARGET:g}), largest p95 {self.kept[wp][2]:.2f} deg ({wp}; target < "
               f"{KEPT_P95_TARGET:g})"]
        worst = self.kept_worst()
        if worst:
            ok = sum(m < KEPT_MEAN_TARGET and p < KEPT_P95_TARGET for m, _, p, _ in worst.values())
            cm = max(worst, key=lambda k: worst[k][0])
            cp = max(worst, key=lambda k: worst[k][2])
            out.append(f"  per clip: within both targets in {ok} of {len(worst)} clips; largest mean {worst[cm][0]:.2f} deg "
                       f"({cm} {worst[cm][1]}), largest p95 {worst[cp][2]:.2f} deg ({cp} {worst[cp][3]})")
        return out

    def format_soles(self) -> list[str]:
        """Lines on the soles in floor stance, against the target (median under 1 cm)."""
        med = {k: v.median for k, v in self.soles.items()}
        worst = sorted(med, key=lambda k: -abs(med[k]))[:5]
        feet = sorted(self.soles, key=lambda k: -np.nan_to_num(self.soles[k].worst_foot))[:5]
        raised = {k: v.raised for k, v in self.soles.items() if v.raised > 0.05}
        ok = sum(abs(v) < SOLE_TARGET for v in med.values())
        out = [f"median sole height in floor stance: under 1 cm (target) in {ok} of {len(med)} clips; "
               "largest: " + ", ".join(f"{k} {100 * med[k]:+.2f} cm" for k in worst),
               "  per foot (humo's legs are symmetric, the source's are not): largest |median| "
               + ", ".join(f"{k} {100 * self.soles[k].worst_foot:.2f} cm" for k in feet)]
        if raised:
            out.append("  stance on a raised support (steps, a stool, uneven terrain; not floor stance): "
                       + ", ".join(f"{k} {100 * v:.0f}%" for k, v in sorted(raised.items())))
        return out


def _rows(errs: dict[str, list[np.ndarray]]) -> dict[str, tuple[int, float, float, float]]:
    rows = {}
    for k, v in errs.items():
        a = np.degrees(np.concatenate(v)) if v else np.zeros(0)
        if a.size:
            rows[k] = (int(a.size), float(a.mean()), float(np.percentile(a, 95)), float(a.max()))
    return rows


def _table(errs: dict[str, list[np.ndarray]], clips: int, frames: int, outside=None, frames_outside=0) -> Table:
    return Table(_rows(errs), clips, frames, dict(outside or {}), int(frames_outside))


def accuracy(paths: Sequence[str | Path], model: HumanModel, joint_map=None, progress=None) -> Table:
    """Segment direction errors over every clip under ``paths`` (files or folders): of what
    the database stores (the fit inside the joint limits) and of the unconstrained fit, their
    difference, and the clips' sole heights in stance frames.  A file that cannot be read is
    skipped with a warning (as ``index`` does); raises :class:`MocapError` when none can."""
    files = [f for p in paths for f in discover(p)]
    if not files:
        raise MocapError(f"{', '.join(map(str, paths))}: no motion files found")
    stored: dict[str, list[np.ndarray]] = {}
    free: dict[str, list[np.ndarray]] = {}
    kept: dict[str, list[np.ndarray]] = {}
    kept_by_clip: dict[str, dict[str, tuple[int, float, float, float]]] = {}
    forced: dict[str, list[int]] = {}
    soles: dict[str, SoleStats] = {}
    skipped: list[str] = []
    frames = 0
    outside = np.zeros(model.dof, dtype=np.int64)
    frames_outside = 0
    for k, f in enumerate(files):
        try:
            motion = read_motion(f)
            jm = joint_map if joint_map is not None and motion.skeleton.kind in joint_map.formats else None
            r = retarget(motion, model, jm, clip=True)
            u = retarget(motion, model, jm, clip=False, binding=r.binding)
        except HumoError as exc:
            msg = str(exc)
            log.warning("skipping an unreadable file: %s", msg)
            skipped.append(msg if str(f) in msg else f"{f}: {msg}")
            continue
        for name, e in segment_errors(motion, r.q, model, r.binding, r.level).items():
            stored.setdefault(name, []).append(e)
        for name, e in segment_errors(motion, u.q, model, u.binding, u.level).items():
            free.setdefault(name, []).append(e)
        # before floor placement: each fit levels its own floor, which is no joint's doing
        rq, uq = solve(motion, model, r.binding, bounded=True)[0], solve(motion, model, r.binding)[0]
        mine: dict[str, list[np.ndarray]] = {}
        for name, e in direction_differences(model, rq, uq).items():
            b = model.body_names.index(name) if name in model.body_names else 0
            ok = ~r.at_limit[:, b]
            kept.setdefault(name, []).append(e[ok])
            mine[name] = [e[ok]]
            forced.setdefault(name, []).append(int((~ok).sum()))
        kept_by_clip[_clip_name(f, files)] = _rows(mine)
        st = sole_stats(model, r.q, motion.fps)
        if st is not None:
            soles[_clip_name(f, files)] = st
        frames += len(r.q)
        outside += r.outside
        frames_outside += r.frames_outside
        if progress is not None:
            progress.update(k + 1, len(files), f.name)
    if frames == 0:
        raise MocapError(f"none of the {len(files)} motion files could be read; first problem: {skipped[0]}")
    return Table(_rows(stored), len(files) - len(skipped), frames,
                 {model.dof_names[i]: int(v) for i, v in enumerate(outside) if v}, frames_outside,
                 _rows(free), _rows(kept), {k: sum(v) / frames for k, v in forced.items()}, soles, tuple(skipped),
                 kept_by_clip)


def _clip_name(f: Path, files: Sequence[Path]) -> str:
    """The file's stem, with its suffix when another file has the same stem (02_01.amc and
    02_01.bvh)."""
    return f.name if sum(g.stem == f.stem for g in files) > 1 else f.stem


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
