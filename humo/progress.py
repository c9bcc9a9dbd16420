"""Progress reporting for long steps, on stderr.

Library code never prints: it takes an optional ``progress`` object and calls
``progress.update(done, total, text)``.  The CLI passes a :class:`Progress` that draws a bar
when stderr is a terminal and ``--quiet`` is off, and stays silent otherwise (logs, CI,
cluster jobs).
"""
from __future__ import annotations

import sys
import time
from typing import Protocol


class Reporter(Protocol):
    def update(self, done: float, total: float, text: str = "") -> None: ...
    def close(self) -> None: ...


class Silent:
    """A reporter that reports nothing."""

    def update(self, done: float, total: float, text: str = "") -> None:
        pass

    def close(self) -> None:
        pass


class Progress:
    """A one-line bar on stderr, redrawn at most 10 times a second: label, bar, percentage,
    seconds so far, the estimated seconds left, and a short text (e.g. "frame 3/8").

    Usable as a context manager (``with Progress("render") as bar: ...``), which closes it.
    """

    enabled_default = True  # set False by ``humo -q``

    def __init__(self, label: str, stream=None, enabled: bool | None = None):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)()
        self.enabled = (Progress.enabled_default and isatty) if enabled is None else enabled
        self._last = 0.0
        self._t0 = time.perf_counter()
        self._drawn = False

    def update(self, done: float, total: float, text: str = "") -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1 and done < total:
            return
        self._last = now
        frac = 0.0 if total <= 0 else min(max(done / total, 0.0), 1.0)
        width = 24
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        spent = now - self._t0
        # a linear estimate; shown once there is something to extrapolate from
        eta = f" eta {spent * (1.0 - frac) / frac:5.1f}s" if 0.0 < frac < 1.0 and spent > 0.5 else ""
        line = f"\r{self.label} [{bar}] {100 * frac:5.1f}% {spent:6.1f}s{eta} {text}"
        self.stream.write(line[:120].ljust(80))
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        if self.enabled and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
