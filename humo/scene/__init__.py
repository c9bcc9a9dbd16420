"""Scenes: YAML files read once into checked frozen dataclasses, obstacle meshes generated
from parameters or read from mesh files (see :mod:`humo.scene.loader`)."""
from humo.scene.loader import KINDS, load
from humo.scene.schema import FRAMES, Held, Obstacle, Scene, Target

__all__ = ["FRAMES", "KINDS", "Held", "Obstacle", "Scene", "Target", "load"]
