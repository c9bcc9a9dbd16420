"""Fixtures for the collision tests: the benchmark scenes, their held models and checkers
(built once per session; the distance fields are cached by content hash)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from humo import scene as scene_mod
from humo.collision import Checker

SCENES = Path(__file__).resolve().parents[2] / "scenes"
_BUILT: dict = {}


@pytest.fixture(scope="session")
def scene_checker(model):
    """name -> (scene, held model, checker) for scenes/<name>.yaml, built once per session."""

    def get(name: str):
        if name not in _BUILT:
            sc = scene_mod.load(SCENES / f"{name}.yaml")
            m = sc.model(model)
            _BUILT[name] = (sc, m, Checker(sc, m))
        return _BUILT[name]

    return get


@pytest.fixture(scope="session")
def near_configs():
    return near_surface_configurations


def near_surface_configurations(scene, model, rng, n: int) -> np.ndarray:
    """n configurations, most of them close to the scene's surfaces: the start or the goal,
    perturbed (joints by up to ~0.6 rad, the root by
    up to 15 cm, most by much less), plus a fifth uniform in the joint limits with the root in the bounds."""
    lo, hi = np.maximum(model.lower, -2.0), np.minimum(model.upper, 2.0)
    k = n // 5
    t = rng.integers(0, 2, (n - k, 1))
    base = scene.start + t * (scene.goal - scene.start)
    scale = rng.uniform(0.0, 1.0, (n - k, 1)) ** 2  # a spread of perturbation sizes, many small
    dq = rng.normal(0.0, 0.3, (n - k, model.dof)) * scale
    dq[:, :3] = rng.normal(0.0, 0.08, (n - k, 3)) * scale
    near = np.clip(base + dq, model.lower, model.upper)
    uni = rng.uniform(lo, hi, (k, model.dof))
    uni[:, :3] = rng.uniform(scene.bounds[0], scene.bounds[1], (k, 3))
    return np.concatenate([near, uni])
