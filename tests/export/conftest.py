"""Fixtures of the export tests: small scenes built with trimesh (no scene files needed)."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh


def table(x: float = 0.75, top: float = 0.72) -> trimesh.Trimesh:
    """A table in front of the body: a 0.8 x 1.2 m top on four legs."""
    parts = [trimesh.creation.box([0.8, 1.2, 0.04], transform=trimesh.transformations.translation_matrix([x, 0, top]))]
    for dx in (-0.35, 0.35):
        for dy in (-0.55, 0.55):
            parts.append(trimesh.creation.box([0.04, 0.04, top], transform=trimesh.transformations.translation_matrix(
                [x + dx, dy, top / 2])))
    return trimesh.util.concatenate(parts)


def shelf() -> trimesh.Trimesh:
    return trimesh.creation.box([0.4, 1.0, 1.6], transform=trimesh.transformations.translation_matrix([0.0, 1.1, 0.8]))


def ball(subdivisions: int = 5) -> trimesh.Trimesh:
    """A dense mesh (20,480 triangles at 5 subdivisions) to exercise decimation."""
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.3)
    m.apply_translation([0.6, -0.9, 0.3])
    return m


def obstacles() -> list[tuple[str, trimesh.Trimesh]]:
    return [("table", table()), ("shelf", shelf()), ("ball", ball())]


def crouch_motion(model, n: int = 20) -> np.ndarray:
    """(n, 38) from standing to crouching."""
    return np.linspace(model.posture("stand"), model.posture("crouch"), n)


@pytest.fixture(scope="session")
def scene_obstacles():
    """[(name, mesh)]: a table, a shelf and a dense ball."""
    return obstacles()


@pytest.fixture(scope="session")
def crouch(model):
    """(20, 38) standing to crouching."""
    return crouch_motion(model, 20)
