"""Exact batched collision checking of the capsule human against scene meshes.

``Checker(scene, model)`` builds, once per scene, the Embree BVH of the obstacles, a
triangle grid for the exact narrow phase and a conservative distance field (cached on disk
by content hash); see :mod:`humo.collision.checker`.
"""
from humo.collision.checker import Checker

__all__ = ["Checker"]
