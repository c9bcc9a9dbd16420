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
