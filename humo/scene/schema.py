"""The checked, frozen scene: what ``humo.scene.load`` returns.

Units: metres, radians in arrays (degrees only in the YAML), world z up.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from humo.model.skeleton import HumanModel, attach

FRAMES = ("lhand", "rhand", "lfoot", "rfoot", "head")


@dataclass(frozen=True, eq=False)
class Obstacle:
    """One obstacle in the world frame.

    ``mesh`` is the whole obstacle (posed and scaled).  ``parts`` are its closed pieces when
    it is a solid (``watertight``), for the inside test; an obstacle that is not watertight
    (a real-world scan, an open shell) is a *surface*: only touching its triangles counts.
    """

    name: str
    kind: str                          # "box", "table", ..., or "mesh"
    mesh: trimesh.Trimesh
    watertight: bool
    parts: tuple[trimesh.Trimesh, ...] = ()
    source: str = ""                   # mesh file path, "" for generated ones


@dataclass(frozen=True, eq=False)
class Target:
    """An end-effector goal: a frame of the model reaches ``position`` (3,) [m], with
    ``orientation`` (3, 3) of the frame's body when given."""

    frame: str
    position: np.ndarray
    orientation: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Held:
    """An object held rigidly by a hand body from start to goal (GUIDE section 6).

    ``capsules``: (name, a (3,), b (3,), radius) in the holding body's frame [m]: the object
    is approximated by these few capsules for collision."""

    name: str
    body: str                          # "lwrist" | "rwrist"
    mass: float                        # [kg]
    com: np.ndarray                    # (3,) in the body frame [m]
    capsules: tuple[tuple[str, np.ndarray, np.ndarray, float], ...]


@dataclass(frozen=True, eq=False)
class Scene:
    path: Path
    name: str
    obstacles: tuple[Obstacle, ...]
    floor_z: float                               # [m]
    start: np.ndarray                            # (38,)
    goal: np.ndarray                             # (38,)
    goal_targets: tuple[Target, ...]
    start_support: tuple[str, ...]
    goal_support: tuple[str, ...]
    locomotion: str | None
    held: tuple[Held, ...]
    bounds: tuple[np.ndarray, np.ndarray]        # root box (lo (3,), hi (3,)) [m]
    time_limit: float                            # [s]
    seed: int
    description: str = ""
    sha256: str = ""                             # of the YAML text and every mesh file it names
    floor_from: str = ""                         # obstacle the floor height was taken from, or ""
    floor_dropped: int = 0                       # its floor triangles, dropped from collision
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def model(self, base: HumanModel) -> HumanModel:
        """``base`` with every held object attached (mass, CoM, inertia, capsules)."""
        key = ("model", id(base))
        if key not in self._cache:
            m = base
            for h in self.held:
                caps = [(f"{h.name}.{n}", a, b, r) for n, a, b, r in h.capsules]  # -> "held:book.spine"
                m = attach(m, h.body, mass=h.mass, com=h.com, capsules=caps, label="held")
            self._cache[key] = (base, m)  # keep base alive so that id() stays unique
        return self._cache[key][1]

    def triangle_count(self) -> int:
        return int(sum(len(o.mesh.faces) for o in self.obstacles))

    def obstacle(self, name: str) -> Obstacle:
        for o in self.obstacles:
            if o.name == name:
                return o
        raise KeyError(f"no obstacle {name!r}; obstacles: {', '.join(o.name for o in self.obstacles)}")
