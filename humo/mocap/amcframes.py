"""AMC frame parsing: a vectorised pass for regular files and a line-by-line pass that
names the line at fault (used only when the vectorised pass gives up).

Both return ``(values, present, bad)``: per bone a (T, n) array in the bone's dof order,
a (T, B) mask of which bones each frame gave, and a (T,) mask of frames holding
non-finite or absurd values.
"""
from __future__ import annotations

import itertools
import warnings

import numpy as np

from humo.errors import MocapError
from humo.mocap.source import where
from humo.mocap.text import ABSURD, BAD_NUMBER


def amc_header(path, lines, degrees) -> tuple[int, bool]:
    for i, raw in enumerate(lines):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        if s.startswith(":"):
            key = s[1:].split()[0].upper() if len(s) > 1 else ""
            if key == "DEGREES":
                degrees = True
            elif key == "RADIANS":
                degrees = False
            continue
        if s.isdigit():
            return i, degrees
        raise MocapError(where(path, i + 1) + f"expected a frame number, got {s[:40]!r}")
    raise MocapError(where(path) + "no frames")


def amc_fast(lines, start, n_dof):
    """Vectorised parse of a regular AMC: every frame lists the same bones in the same order.
    Returns None when the file is not regular (the slow parser then explains why)."""
    pattern = []
    i = start + 1
    while i < len(lines):
        tok = lines[i].split()
        if not tok:
            i += 1
            continue
        if len(tok) == 1 and tok[0].isdigit():
            break
        pattern.append((tok[0], len(tok) - 1))
        i += 1
    if not pattern or any(n not in n_dof or n_dof[n] != k for n, k in pattern) \
            or len({n for n, _ in pattern}) != len(pattern):
        return None
    P = 1 + sum(1 + k for _, k in pattern)
    tokens = "\n".join(lines[start:]).split()
    if not tokens or len(tokens) % P:
        return None
    T = len(tokens) // P
    pos = 1
    for n, k in pattern:  # every frame names the same bone at the same place
        if set(tokens[pos::P]) != {n}:
            return None
        pos += 1 + k
    frame_tok = tokens[0::P]
    if not all(t.isdigit() for t in frame_tok):
        return None
    if np.any(np.diff(np.array(frame_tok, dtype=np.int64)) != 1):
        return None
    # The numbers without the names, parsed in C; anything odd (nan, 1.#IND, junk) makes the
    # count come out wrong and sends the file to the line parser.
    keep = [True]
    for _, k in pattern:
        keep += [False] + [True] * k
    numeric = " ".join(itertools.compress(tokens, keep * T))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            nums = np.fromstring(numeric, dtype=float, sep=" ")
        except ValueError:  # newer numpy raises on junk instead of stopping
            return None
    width = P - len(pattern)
    if nums.size != T * width:
        return None
    tab = nums.reshape(T, width)
    values = {}
    col = 1
    for n, k in pattern:
        values[n] = tab[:, col:col + k]
        col += k
    present = np.ones((T, len(n_dof)), dtype=bool)
    names = list(n_dof)
    for k, n in enumerate(names):
        if n not in values:
            present[:, k] = False
            values[n] = np.zeros((T, n_dof[n]))
    bad = np.zeros(T, dtype=bool)
    for n in values:
        bad |= ~np.all(np.isfinite(values[n]) & (np.abs(values[n]) < ABSURD), axis=1)
    return values, present, bad


def amc_slow(path, lines, start, n_dof):
    names = list(n_dof)
    col = {n: k for k, n in enumerate(names)}
    frames: list[dict] = []
    bad: list[bool] = []
    expect = None
    for ln0 in range(start, len(lines)):
        ln = ln0 + 1
        tok = lines[ln0].split()
        if not tok:
            continue
        if len(tok) == 1 and tok[0].isdigit():
            num = int(tok[0])
            if expect is not None and num != expect:
                raise MocapError(where(path, ln) + f"frame count mismatch: expected frame {expect}, found {num}")
            expect = num + 1
            frames.append({})
            bad.append(False)
            continue
        name = tok[0]
        if name not in n_dof:
            if name[:1].isdigit() or name[:1] in "+-.":
                raise MocapError(where(path, ln) + f"malformed line {lines[ln0].strip()[:40]!r} (expected a bone name or a frame number)")
            raise MocapError(where(path, ln) + f"unknown bone {name!r}")
        if len(tok) - 1 != n_dof[name]:
            raise MocapError(where(path, ln) + f"bone {name!r} takes {n_dof[name]} values, got {len(tok) - 1}")
        fr = frames[-1]
        if name in fr:
            raise MocapError(where(path, ln) + f"bone {name!r} appears twice in one frame")
        vals = []
        for t in tok[1:]:
            try:
                vals.append(float(t))
            except ValueError:
                if BAD_NUMBER.match(t):
                    vals.append(np.nan)
                else:
                    raise MocapError(where(path, ln) + f"not a number: {t[:20]!r}") from None
        v = np.array(vals)
        if not np.all(np.isfinite(v) & (np.abs(v) < ABSURD)):
            bad[-1] = True
        fr[name] = v
    T = len(frames)
    present = np.zeros((T, len(names)), dtype=bool)
    values = {n: np.zeros((T, n_dof[n])) for n in names}
    for t, fr in enumerate(frames):
        for n, v in fr.items():
            present[t, col[n]] = True
            values[n][t] = v
    return values, present, np.array(bad, dtype=bool)


def amc_truncation(path, lines, start, n_dof) -> tuple[list[str], str]:
    """A file cut short: its last frame lists a prefix of the previous frame's bones, the
    last line possibly cut in the middle (``lowern``, or fewer values than the bone takes).
    Returns the lines without that frame and a note naming the line, or the lines unchanged
    and "" when the last frame is complete or broken in some other way (the parsers then say
    what is wrong)."""
    frame_at = [i for i in range(start, len(lines)) if lines[i].strip().isdigit()]
    if len(frame_at) < 2:
        return lines, ""
    last, prev = frame_at[-1], frame_at[-2]
    ref = [lines[i].split()[0] for i in range(prev + 1, last) if lines[i].strip()]
    body = [(i, lines[i].split()) for i in range(last + 1, len(lines)) if lines[i].strip()]
    names = [t[0] for _, t in body]

    def whole(tok):
        if tok[0] not in n_dof or len(tok) - 1 != n_dof[tok[0]]:
            return False
        try:
            [float(x) for x in tok[1:]]
        except ValueError:
            return BAD_NUMBER.match(next(x for x in tok[1:] if not _is_float(x))) is not None
        return True

    if names == ref and all(whole(t) for _, t in body):
        return lines, ""                                   # complete
    if not all(whole(t) for _, t in body[:-1]) or names[:-1] != ref[:len(names) - 1] or len(names) > len(ref):
        return lines, ""                                   # not a clean cut: let the parser explain
    if body and whole(body[-1][1]) and names != ref[:len(names)]:
        return lines, ""
    if body and not whole(body[-1][1]):
        tok = body[-1][1]
        cut = tok[0] != ref[len(names) - 1] and ref[len(names) - 1].startswith(tok[0]) \
            or tok[0] == ref[len(names) - 1] and len(tok) - 1 < n_dof.get(tok[0], 0)
        if not cut:
            return lines, ""
    at = body[-1][0] + 1 if body else last + 1
    kept = len(frame_at) - 1
    return lines[:last], (f"truncated at line {at}: frame {lines[last].strip()} is incomplete; kept the {kept} "
                          f"complete frames")


def _is_float(x: str) -> bool:
    try:
        float(x)
        return True
    except ValueError:
        return False
