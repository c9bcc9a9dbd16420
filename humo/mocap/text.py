"""Text helpers shared by the readers: reading a file's lines, numbers, the spellings of
NaN that real files hold, and what counts as an absurd value."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from humo.errors import MocapError
from humo.mocap.source import where

#: NaN and infinity as files spell them (Windows printf writes 1.#IND, 1.#QNAN).
BAD_NUMBER = re.compile(r"^[-+]?(1\.#(ind|qnan|snan|inf)\d*|nan|inf|infinity)$", re.IGNORECASE)
#: A value this large (degrees or length units) is garbage, like NaN: its frame is broken.
ABSURD = 1e6
#: A rotation value beyond this [deg] is not garbage enough to drop, but no joint or root
#: turn recorded frame by frame needs it: it is reported.
PLAUSIBLE_DEG = 1000.0


def read_lines(path: Path) -> list[str]:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise MocapError(f"{path}: no such file") from None
    except OSError as exc:
        raise MocapError(f"{path}: cannot read ({exc.strerror})") from None
    if b"\x00" in data[:4096]:
        raise MocapError(f"{path}: not a text file")
    return data.decode("utf-8", errors="replace").splitlines()


def number(tok: str, path, line, allow_inf: bool = False) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise MocapError(where(path, line) + f"not a number: {tok[:20]!r}") from None
    if not np.isfinite(v) and not (allow_inf and np.isinf(v)):
        raise MocapError(where(path, line) + f"not a finite number: {tok[:20]!r}")
    return v


def implausible(values, bad, names, first_line: int | None = None) -> str:
    """A note naming the largest rotation value beyond :data:`PLAUSIBLE_DEG`, or "".

    values (T, n) degrees; bad (T,) frames already counted broken (skipped); names (n,) the
    channel of each column; first_line: the file line of frame 0 (frames one per line)."""
    if values.size == 0:
        return ""
    v = np.where(bad[:, None] | ~np.isfinite(values), 0.0, np.abs(values))
    over = v > PLAUSIBLE_DEG
    if not over.any():
        return ""
    t, c = np.unravel_index(int(np.argmax(v)), v.shape)
    at = f" (line {first_line + t})" if first_line is not None else ""
    return (f"implausible rotation values above {PLAUSIBLE_DEG:.0f} deg in {int(over.any(axis=1).sum())} frame(s); "
            f"largest {values[t, c]:.0f} deg, {names[c]}, frame {t}{at}; kept as read")
