"""Helpers shared by tests (importable because pytest puts tests/ on sys.path)."""
from __future__ import annotations

import numpy as np


def random_configurations(model, rng, n: int, spread: float = 1.0) -> np.ndarray:
    """n configurations uniformly inside the joint limits (root within 2 m, |angles| <= 2)."""
    lo = np.maximum(model.lower, -2.0)
    hi = np.minimum(model.upper, 2.0)
    mid = 0.5 * (lo + hi)
    return mid + spread * (rng.uniform(lo, hi, size=(n, model.dof)) - mid)
