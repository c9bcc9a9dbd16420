"""The seams of the blend stages: what they need of a collision checker and of a posture
database, as :class:`typing.Protocol` s (``humo.collision.Checker`` and
``humo.mocap.database.PostureDB`` are the real ones; tests pass small fakes)."""
from __future__ import annotations

from typing import Mapping, Protocol, Sequence

import numpy as np

from humo.progress import Reporter

__all__ = ["CollisionChecker", "PostureDatabase", "Reporter"]


class CollisionChecker(Protocol):
    def in_collision(self, Q: np.ndarray, support: Sequence[str] | None = None,
                     capsules: np.ndarray | None = None, *, pairs="any") -> np.ndarray:
        """(..., 38) -> (...) bool; ``capsules`` (C,) bool: only these are tested; ``pairs``
        the self-collision pairs (a (C,) mask W: pairs within W only)."""
        ...


class PostureDatabase(Protocol):
    """Per component c: ``postures[c]`` (K_c, 38) and their frame counts ``counts[c]`` (K_c,)."""

    postures: Mapping[str, np.ndarray]
    counts: Mapping[str, np.ndarray]
