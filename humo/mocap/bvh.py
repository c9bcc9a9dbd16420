"""Biovision BVH: a joint hierarchy with offsets and per-joint channels, then one line of
channel values per frame.

- Channel order is per joint and arbitrary (``Zrotation Xrotation Yrotation`` is the common
  CMU conversion, not a rule).  A joint's rotation is the product of its rotation channels in
  the order listed (the first is outermost): ``Zrotation Xrotation Yrotation`` -> Rz Rx Ry.
  Angles are degrees.  Position channels may appear on any joint; on the root they give its
  position, elsewhere a translation added to the joint's OFFSET.
- At zero channels every joint frame is parallel to the world: the OFFSETs describe the rest
  skeleton, which may differ from the ASF the clip was converted from (rest compensation is
  the joint map's job, see :mod:`humo.mocap.jointmap`).
- Converted CMU clips often start with one frame in the rest pose, so they hold one frame
  more than the AMC.  ``drop_rest_frame="auto"`` drops frame 0 when the jump from it to
  frame 1 is far larger than the clip's typical frame step (:func:`is_rest_frame`), in any
  naming; the Motion's notes say so.
- A file cut short (fewer frame lines than ``Frames:`` says, the last one possibly cut in
  the middle) keeps its complete frames, with a note naming the line.

:func:`parse_bvh` is humo's one BVH parser (the export's reader of humo-skeleton files reads
through it too); :func:`read_bvh` turns its result into a :class:`Motion`.  The MOTION block
is parsed in one vectorised call; only a block that does not parse goes
line by line to name the line at fault.  Non-finite values make a frame *broken*: reported
and filled from the previous good frame.
"""
from __future__ import annotations

import dataclasses
import logging
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from humo.errors import MocapError
from humo.mocap.text import ABSURD, BAD_NUMBER, implausible, read_lines
from humo.mocap.rotfit import elementary
from humo.mocap.source import Motion, Skeleton, fill_broken, nice_fps, where

log = logging.getLogger(__name__)

_CHANNELS = {"xposition": ("t", 0), "yposition": ("t", 1), "zposition": ("t", 2),
             "xrotation": ("r", 0), "yrotation": ("r", 1), "zrotation": ("r", 2)}
#: A frame 0 whose rotations are all within this of the rest pose counts as a rest frame [deg].
REST_TOLERANCE_DEG = 12.0
#: Frame 0 is a rest frame when its step to frame 1 is this many times the typical step ...
REST_JUMP_FACTOR = 10.0
#: ... and larger than this [deg].
REST_JUMP_MIN_DEG = 5.0


_NAMES = {v: k.capitalize() for k, v in _CHANNELS.items()}   # (kind, axis) -> "Xrotation"


@dataclass(frozen=True, eq=False)
class BvhData:
    """A BVH file as parsed, before any skeleton convention: J joints in file order.

    names (J,); parent (J,) int, -1 for the root; offset (J, 3) and tail (J, 3) [file units]
    (tail: the first child's offset or the End Site, zero when neither); channels per joint
    as ``(kind, axis)`` pairs, kind ``"t"`` (position) or ``"r"`` (rotation), axis 0..2;
    frame_time [s]; values (T, sum of channel counts) [file units, degrees], broken frames
    (non-finite or absurd values, frame indices in ``broken``) filled from the previous good
    frame; notes: what the reader had to say (truncation, broken or implausible values).
    """

    names: tuple[str, ...]
    parent: np.ndarray
    offset: np.ndarray
    tail: np.ndarray
    channels: tuple[tuple[tuple[str, int], ...], ...]
    frame_time: float
    values: np.ndarray
    broken: np.ndarray
    notes: tuple[str, ...]

    def columns(self, j: int) -> slice:
        """The columns of ``values`` that hold joint ``j``'s channels."""
        start = sum(len(c) for c in self.channels[:j])
        return slice(start, start + len(self.channels[j]))

    def channel_names(self, j: int) -> tuple[str, ...]:
        """Joint ``j``'s channels as named in BVH (``Xposition`` ... ``Zrotation``), in order."""
        return tuple(_NAMES[c] for c in self.channels[j])

    def local_rotations(self) -> np.ndarray:
        """(T, J, 3, 3) every joint's rotation, its rotation channels composed in file order
        (the first outermost)."""
        T, J = len(self.values), len(self.names)
        local = np.broadcast_to(np.eye(3), (T, J, 3, 3)).copy()
        for j, chans in enumerate(self.channels):
            cols = self.values[:, self.columns(j)]
            R = None
            for k, (kind, ax) in enumerate(chans):
                if kind == "r":
                    E = elementary(ax, np.radians(cols[:, k]))
                    R = E if R is None else R @ E
            if R is not None:
                local[:, j] = R
        return local

    def translations(self) -> np.ndarray:
        """(T, J, 3) every joint's position channels (zero where it has none) [file units]."""
        trans = np.zeros((len(self.values), len(self.names), 3))
        for j, chans in enumerate(self.channels):
            cols = self.values[:, self.columns(j)]
            for k, (kind, ax) in enumerate(chans):
                if kind == "t":
                    trans[:, j, ax] = cols[:, k]
        return trans


def parse_bvh(path: str | Path) -> BvhData:
    """Parse a BVH file (any skeleton, any channel order).  A file cut short keeps its
    complete frames (noted); raises :class:`MocapError` naming the file and line."""
    path = Path(path)
    lines = read_lines(path)
    names, parent, offset, tail, channels, motion_line = _hierarchy(path, lines)
    n_ch = sum(len(c) for c in channels)
    T, dt, data, notes = _motion(path, lines, motion_line, n_ch)
    bad = ~np.all(np.isfinite(data) & (np.abs(data) < ABSURD), axis=1)
    rot_cols = np.array([kind == "r" for chans in channels for kind, _ in chans], dtype=bool)
    note = implausible(data[:, rot_cols] if rot_cols.size else data[:, :0], bad,
                       [f"{names[j]} {'XYZ'[ax]}rotation" for j, chans in enumerate(channels)
                        for kind, ax in chans if kind == "r"], first_line=motion_line + 4)
    if note:
        notes.append(note)
        log.warning("%s: %s", path, note)
    if bad.all():
        raise MocapError(where(path) + "every frame is broken (non-finite or absurd values)")
    if bad.any():
        idx = np.flatnonzero(bad)
        notes.append(f"{len(idx)} broken frame(s) (non-finite or absurd values), filled from the previous good frame: "
                     + ", ".join(str(i) for i in idx[:10]) + (" ..." if len(idx) > 10 else ""))
        log.warning("%s: %s", path, notes[-1])
        data = fill_broken(data, bad)
    return BvhData(tuple(names), np.array(parent, dtype=int), offset, tail,
                   tuple(tuple(c) for c in channels), float(dt), data, np.flatnonzero(bad), tuple(notes))


def read_bvh(path: str | Path, drop_rest_frame: str | bool = "auto") -> Motion:
    """Read a BVH file into a :class:`Motion` (source units and axes).  Raises
    :class:`MocapError` naming the file and line."""
    path = Path(path)
    b = parse_bvh(path)
    T, J = len(b.values), len(b.names)
    trans = b.translations()
    has_trans = any(kind == "t" for chans in b.channels[1:] for kind, _ in chans)
    root = b.offset[0] + trans[:, 0]
    sk = Skeleton(b.names, b.parent, b.offset, b.tail, np.zeros((J, 3)), float("nan"), "bvh")
    motion = Motion(name=path.stem, source=str(path), fps=nice_fps(1.0 / b.frame_time), skeleton=sk,
                    local=b.local_rotations(), root=root, translation=trans if has_trans else None,
                    broken=b.broken, notes=b.notes)
    if drop_rest_frame == "auto":
        drop = T > 1 and is_rest_frame(motion)
    else:
        drop = bool(drop_rest_frame) and T > 1
    if drop:
        motion = motion.take(slice(1, None))
        motion = dataclasses.replace(motion, notes=motion.notes + ("frame 0 is the rest pose and was dropped",))
    return motion


def is_rest_frame(motion: Motion) -> bool:
    """True when frame 0 is a rest pose put in front of the motion, by either of two signs:

    - the jump from frame 0 to frame 1 (the largest joint rotation between them) is more than
      ``REST_JUMP_FACTOR`` times the clip's typical frame step (the median of the same
      measure over the later frames) and more than ``REST_JUMP_MIN_DEG``: a rest pose need not
      be all zeros (a 3dsMax-named CMU take starts from a T-pose with 8-21 degree offsets);
    - every joint of frame 0 lies within ``REST_TOLERANCE_DEG`` of the rest pose and frame 1
      clearly further (the Daz conversions, which blend from the rest pose into the motion
      over their first three frames, so their first jump is only ~10 typical steps).
    """
    if motion.n_frames < 3:
        return False
    tr = np.trace(motion.local[:2], axis1=-2, axis2=-1)  # (2, J)
    near = np.degrees(np.arccos(np.clip((tr - 1) / 2, -1, 1)))
    if near[0].max() < REST_TOLERANCE_DEG and near[1].sum() > 2.0 * near[0].sum() + 1.0:
        return True
    L = motion.local
    d = np.einsum("tjki,tjkl->tjil", L[:-1], L[1:])                # (T-1, J, 3, 3) per-step rotation
    ang = np.degrees(np.arccos(np.clip((np.trace(d, axis1=-2, axis2=-1) - 1) / 2, -1, 1))).max(axis=1)
    typical = float(np.median(ang[1:]))
    return bool(ang[0] > REST_JUMP_MIN_DEG and ang[0] > REST_JUMP_FACTOR * max(typical, 0.05))


def _hierarchy(path, lines):
    """Parse HIERARCHY; returns names, parent, offset (J, 3), tail (J, 3), channels per joint
    as [(kind, axis)], and the index of the MOTION line."""
    names, parent, offsets, channels = [], [], [], []
    end_sites: dict[int, np.ndarray] = {}
    stack: list[int | None] = []   # joint index, or None for an End Site block
    pending: int | None | str = "none"   # what the next '{' opens
    seen_root = False
    started = False
    for i, raw in enumerate(lines):
        ln = i + 1
        tok = raw.split()
        if not tok:
            continue
        key = tok[0].upper()
        if pending != "none" and key != "{":
            what = "End Site" if pending is None else f"{'ROOT' if parent[pending] < 0 else 'JOINT'} {names[pending]}"
            raise MocapError(where(path, ln) + f"expected '{{' after {what}")
        if not started:
            if key != "HIERARCHY":
                raise MocapError(where(path, ln) + "a BVH file starts with HIERARCHY")
            started = True
            continue
        if key == "MOTION":
            if stack or not names:
                raise MocapError(where(path, ln) + "MOTION before the hierarchy is closed")
            tails = np.zeros((len(names), 3))
            off = np.array(offsets)
            for j in range(len(names)):
                kids = [k for k in range(len(names)) if parent[k] == j]
                if kids:
                    tails[j] = off[kids[0]]
                elif j in end_sites:
                    tails[j] = end_sites[j]
            return names, parent, off, tails, channels, i
        opens = len(tok) > 1 and tok[-1] == "{" and key in ("ROOT", "JOINT", "END")
        if opens:  # "JOINT name {" on one line
            tok = tok[:-1]
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and (seen_root or stack):
                raise MocapError(where(path, ln) + "only one ROOT is supported")
            if key == "JOINT" and (not stack or stack[-1] is None):
                raise MocapError(where(path, ln) + "JOINT outside a joint block")
            if len(tok) < 2:
                raise MocapError(where(path, ln) + f"{tok[0]} needs a name")
            name = " ".join(tok[1:])
            if name in names:
                raise MocapError(where(path, ln) + f"duplicate joint name {name!r}")
            seen_root = True
            names.append(name)
            parent.append(stack[-1] if key == "JOINT" else -1)
            offsets.append(None)
            channels.append([])
            pending = len(names) - 1
            if opens:
                stack.append(pending)
                pending = "none"
        elif key == "END":
            if not stack or stack[-1] is None:
                raise MocapError(where(path, ln) + "End Site outside a joint block")
            pending = None
            if opens:
                stack.append(None)
                pending = "none"
        elif key == "{":
            if pending == "none" or len(tok) > 1:
                raise MocapError(where(path, ln) + "'{' without a ROOT, JOINT or End Site")
            stack.append(pending)
            pending = "none"
        elif key == "}":
            if not stack:
                raise MocapError(where(path, ln) + "unbalanced '}'")
            closed = stack.pop()
            if closed is not None and offsets[closed] is None:
                raise MocapError(where(path, ln) + f"joint {names[closed]!r} has no OFFSET")
        elif key == "OFFSET":
            if not stack:
                raise MocapError(where(path, ln) + "OFFSET outside a block")
            if len(tok) != 4:
                raise MocapError(where(path, ln) + "OFFSET needs 3 numbers")
            v = np.array([_num(t, path, ln) for t in tok[1:]])
            if stack[-1] is None:
                end_sites[stack[-2]] = v
            else:
                offsets[stack[-1]] = v
        elif key == "CHANNELS":
            if not stack or stack[-1] is None:
                raise MocapError(where(path, ln) + "CHANNELS outside a joint block")
            try:
                n = int(tok[1])
            except (IndexError, ValueError):
                raise MocapError(where(path, ln) + "CHANNELS needs a count") from None
            if n != len(tok) - 2 or n > 6:
                raise MocapError(where(path, ln) + f"CHANNELS says {tok[1]} but lists {len(tok) - 2}")
            chans = []
            for c in tok[2:]:
                if c.lower() not in _CHANNELS:
                    raise MocapError(where(path, ln) + f"unknown channel {c!r}; expected X/Y/Z position or rotation")
                chans.append(_CHANNELS[c.lower()])
            if len(set(chans)) != len(chans):
                raise MocapError(where(path, ln) + "a channel is listed twice")
            channels[stack[-1]] = chans
        else:
            raise MocapError(where(path, ln) + f"unexpected {tok[0][:30]!r} in HIERARCHY")
    raise MocapError(where(path) + ("no HIERARCHY" if not started else "no MOTION section"))


def _motion(path, lines, motion_line, n_ch):
    """Parse the MOTION block -> (frames, frame time [s], values (T, n_ch))."""
    i = motion_line + 1
    hdr = {}
    while i < len(lines) and len(hdr) < 2:
        s = lines[i].strip()
        i += 1
        if not s:
            continue
        key, _, val = s.partition(":")
        key = key.strip().lower()
        if key not in ("frames", "frame time"):
            raise MocapError(where(path, i) + f"expected 'Frames:' and 'Frame Time:', got {s[:40]!r}")
        hdr[key] = (val.strip(), i)
    if len(hdr) < 2:
        raise MocapError(where(path, i) + "missing 'Frames:' or 'Frame Time:'")
    try:
        T = int(hdr["frames"][0])
    except ValueError:
        raise MocapError(where(path, hdr["frames"][1]) + f"Frames must be an integer, got {hdr['frames'][0]!r}") from None
    try:
        dt = float(hdr["frame time"][0])
    except ValueError:
        raise MocapError(where(path, hdr["frame time"][1]) + "Frame Time must be a number") from None
    if not (np.isfinite(dt) and dt > 0):
        raise MocapError(where(path, hdr["frame time"][1]) + "Frame Time must be positive")
    if T <= 0:
        raise MocapError(where(path, hdr["frames"][1]) + "Frames must be positive")
    rows = [(i + j + 1, ln) for j, ln in enumerate(lines[i:]) if ln.strip()]
    if len(rows) > T:
        raise MocapError(where(path, hdr["frames"][1]) + f"frame count mismatch: header says {T} frames, "
                         f"the file holds {len(rows)} lines of values")
    notes = []
    if len(rows) < T:
        # a cut file: keep its complete frames; a last line cut short goes
        cut = rows[-1][0] if rows else hdr["frame time"][1]
        if rows and len(rows[-1][1].split()) != n_ch:
            rows = rows[:-1]
        if not rows:
            raise MocapError(where(path, cut) + f"truncated: the header says {T} frames, the file holds none complete")
        notes.append(f"truncated at line {cut}: the header says {T} frames, kept the {len(rows)} complete ones")
        log.warning("%s: %s", path, notes[-1])
        T = len(rows)
    if n_ch == 0:
        return T, dt, np.zeros((T, 0)), notes
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            nums = np.fromstring(" ".join(r for _, r in rows), dtype=float, sep=" ")
        except ValueError:  # newer numpy raises on junk; the line parser says where
            nums = np.zeros(0)
    if nums.size == T * n_ch:
        return T, dt, nums.reshape(T, n_ch), notes
    # Something is off: find the line and say what.
    data = np.empty((T, n_ch))
    for k, (ln, raw) in enumerate(rows):
        tok = raw.split()
        if len(tok) != n_ch:
            raise MocapError(where(path, ln) + f"expected {n_ch} channel values, got {len(tok)}")
        for c, t in enumerate(tok):
            try:
                data[k, c] = float(t)
            except ValueError:
                if BAD_NUMBER.match(t):
                    data[k, c] = np.nan
                else:
                    raise MocapError(where(path, ln) + f"not a number: {t[:20]!r}") from None
    return T, dt, data, notes


def _num(tok: str, path, line) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise MocapError(where(path, line) + f"not a number: {tok[:20]!r}") from None
    if not np.isfinite(v):
        raise MocapError(where(path, line) + f"not a finite number: {tok[:20]!r}")
    return v
