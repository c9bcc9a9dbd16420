"""glTF 2.0 binary (.glb) export: the scene's obstacles and the animated body.

What the file holds:

- a top node ``humo`` that turns humo's z-up world into glTF's y-up one (x_gl = y, y_gl = z,
  z_gl = x: the figure faces +Z, the front of a glTF asset), so Blender (File > Import >
  glTF 2.0) and web viewers show it upright;
- one node per body (CMU bone names, the skeleton's hierarchy), each carrying one mesh whose
  primitives are that body's capsules (held objects included), coloured per component;
  every body node is animated by ``translation`` and ``rotation`` channels (LINEAR) at the
  motion's timing.  No skinning: the capsules are rigid on their bones;
- one node per obstacle, its mesh decimated when the obstacles together exceed
  :data:`humo.export.decimate.TRIANGLE_BUDGET` triangles; a floor quad at ``floor_z``.

The container is written here (JSON chunk + BIN chunk, 4-byte aligned, every accessor with
the min/max the spec asks for); readers such as trimesh and pygltflib check it in the tests,
and so does the Khronos validator when Node is present.
"""
from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import trimesh

import humo
from humo.export.colors import FLOOR_SRGB, OBSTACLE_SRGB, component_colors, srgb_to_linear
from humo.export.decimate import TRIANGLE_BUDGET, decimate, split_budget
from humo.io.atomic import write_atomic
from humo.export.geometry import capsule_mesh, local_rotations
from humo.export.timing import timeline
from humo.model.rotations import matrix_to_quat
from humo.model.skeleton import CMU_TO_HUMO, HumanModel
from humo.model.kinematics import capsules

_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_FLOAT, _UINT32 = 5126, 5125
_TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}


@dataclass(frozen=True)
class GlbInfo:
    """What :func:`write_glb` wrote."""

    path: Path
    frames: int
    duration: float            # [s]
    body_triangles: int
    obstacle_triangles: int    # after decimation
    obstacle_triangles_in: int  # before


class _Builder:
    """Collects binary data, buffer views and accessors for one GLB file."""

    def __init__(self):
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, data: np.ndarray, target: int | None = None, minmax: bool = False) -> int:
        """Append an array (count, k) float32 or (count,) uint32; returns its accessor index."""
        data = np.ascontiguousarray(data)
        raw = data.tobytes()
        pad = (-self.size) % 4
        if pad:
            self.chunks.append(b"\0" * pad)
            self.size += pad
        view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        self.chunks.append(raw)
        self.size += len(raw)
        k = 1 if data.ndim == 1 else data.shape[1]
        acc = {"bufferView": len(self.views) - 1, "componentType": _UINT32 if data.dtype == np.uint32 else _FLOAT,
               "count": int(data.shape[0]), "type": _TYPES[k]}
        if minmax:
            flat = data.reshape(len(data), -1)
            acc["min"] = [float(x) for x in flat.min(axis=0)]
            acc["max"] = [float(x) for x in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def binary(self) -> bytes:
        blob = b"".join(self.chunks)
        return blob + b"\0" * ((-len(blob)) % 4)


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    """(T, 3, 3) -> (T, 4) glTF quaternions (x, y, z, w), signs kept continuous in time so
    that linear interpolation between keys takes the short way."""
    q = matrix_to_quat(R)  # (w, x, y, z)
    if len(q) > 1:
        flip = np.sign(np.einsum("ti,ti->t", q[1:], q[:-1]))
        flip[flip == 0] = 1.0
        q[1:] *= np.cumprod(flip)[:, None]
    return q[:, [1, 2, 3, 0]]


def _material(name: str, rgb: np.ndarray, double_sided: bool = False, roughness: float = 0.6) -> dict:
    return {"name": name, "doubleSided": double_sided,
            "pbrMetallicRoughness": {"baseColorFactor": [float(c) for c in rgb] + [1.0],
                                     "metallicFactor": 0.0, "roughnessFactor": roughness}}


def glb_bytes(model: HumanModel, Q: np.ndarray, t: np.ndarray | None = None, *,
              obstacles: Sequence[tuple[str, trimesh.Trimesh]] = (), floor_z: float | None = None,
              fps: float | None = None, colors: np.ndarray | None = None,
              budget: int = TRIANGLE_BUDGET, extras: dict | None = None) -> tuple[bytes, dict]:
    """The .glb file for (T, 38) configurations timed by ``t`` (T,) [s] (None: ``fps``,
    default 30 fps), with ``obstacles`` (name, mesh in the world frame [m]) and a floor at
    ``floor_z`` [m] (None: no floor).  ``colors`` (C, 3) linear RGB per capsule (default: by
    component).  Returns (bytes, statistics)."""
    Q = np.asarray(Q, dtype=float).reshape(-1, 38)
    times = timeline(len(Q), t, fps)
    colors = component_colors(model) if colors is None else np.asarray(colors, float)
    if colors.shape != (len(model.capsule_names), 3):
        raise ValueError(f"colors must have shape ({len(model.capsule_names)}, 3), got {colors.shape}")
    B = _Builder()
    nodes: list[dict] = [{"name": "humo", "children": [],
                          # rotation taking humo's z-up axes to glTF's y-up ones: v_gl = P^T v
                          "rotation": [float(x) for x in _quat_xyzw(CMU_TO_HUMO.T[None])[0]]}]
    meshes: list[dict] = []
    materials: list[dict] = []
    mat_index: dict[tuple, int] = {}

    def material_for(rgb: np.ndarray, name: str) -> int:
        key = tuple(np.round(rgb, 6))
        if key not in mat_index:
            mat_index[key] = len(materials)
            materials.append(_material(name, rgb))
        return mat_index[key]

    # --- body: one node per body, its capsules as primitives of its mesh --------------------
    comp_names = list(model.components)
    comp_of_body = {b: c for c, bodies in model.component_bodies.items() for b in bodies}
    body_tris = 0
    body_node = {}
    L = local_rotations(model, Q)  # (T, B, 3, 3)
    for b, name in enumerate(model.body_names):
        prims = []
        for c in np.flatnonzero(model.capsule_body == b):
            v, n, f = capsule_mesh(model.capsule_a[c], model.capsule_b[c], float(model.capsule_radius[c]))
            cname = model.capsule_names[c]
            label = "held" if cname.startswith("held:") else comp_of_body.get(b, comp_names[0])
            prims.append({
                "attributes": {"POSITION": B.add(v.astype(np.float32), _ARRAY_BUFFER, minmax=True),
                               "NORMAL": B.add(n.astype(np.float32), _ARRAY_BUFFER)},
                "indices": B.add(f.reshape(-1).astype(np.uint32), _ELEMENT_ARRAY_BUFFER),
                "material": material_for(colors[c], label),
            })
            body_tris += len(f)
        node = {"name": name, "translation": [float(x) for x in (Q[0, :3] if b == 0 else model.body_origin[b])],
                "rotation": [float(x) for x in _quat_xyzw(L[:1, b])[0]]}
        if prims:
            node["mesh"] = len(meshes)
            meshes.append({"name": name, "primitives": prims})
        body_node[b] = len(nodes)
        nodes.append(node)
    for b in range(1, model.n_bodies):
        nodes[body_node[int(model.body_parent[b])]].setdefault("children", []).append(body_node[b])
    nodes[0]["children"].append(body_node[0])

    # --- animation ------------------------------------------------------------------------
    t_acc = B.add(times.astype(np.float32), minmax=True)
    samplers, channels = [], []
    for b in range(model.n_bodies):
        trans = Q[:, :3] if b == 0 else np.broadcast_to(model.body_origin[b], (len(Q), 3))
        for path, data in (("translation", trans), ("rotation", _quat_xyzw(L[:, b]))):
            samplers.append({"input": t_acc, "output": B.add(np.asarray(data, np.float32)), "interpolation": "LINEAR"})
            channels.append({"sampler": len(samplers) - 1, "target": {"node": body_node[b], "path": path}})

    # --- obstacles and floor --------------------------------------------------------------
    counts = np.array([len(m.faces) for _, m in obstacles], dtype=int)
    limits = split_budget(counts, budget) if len(counts) else counts
    obst_mat = len(materials)
    if len(obstacles):
        materials.append(_material("obstacle", srgb_to_linear(OBSTACLE_SRGB), double_sided=True, roughness=0.8))
    obst_tris = 0
    for (name, mesh), limit in zip(obstacles, limits):
        m = decimate(mesh, int(limit))
        V = np.asarray(m.vertices, np.float32)
        F = np.asarray(m.faces, np.uint32).reshape(-1)
        if len(F) == 0:
            continue
        meshes.append({"name": name, "primitives": [{
            "attributes": {"POSITION": B.add(V, _ARRAY_BUFFER, minmax=True)},
            "indices": B.add(F, _ELEMENT_ARRAY_BUFFER), "material": obst_mat}]})
        nodes[0]["children"].append(len(nodes))
        nodes.append({"name": name, "mesh": len(meshes) - 1})
        obst_tris += len(F) // 3
    if floor_z is not None:
        p0, p1, _ = capsules(model, Q)
        pts = np.concatenate([p0.reshape(-1, 3), p1.reshape(-1, 3)] + [np.asarray(m.vertices) for _, m in obstacles])
        lo, hi = pts[:, :2].min(axis=0) - 1.0, pts[:, :2].max(axis=0) + 1.0
        V = np.array([[lo[0], lo[1], floor_z], [hi[0], lo[1], floor_z], [hi[0], hi[1], floor_z], [lo[0], hi[1], floor_z]], np.float32)
        F = np.array([0, 1, 2, 0, 2, 3], np.uint32)
        materials.append(_material("floor", srgb_to_linear(FLOOR_SRGB), double_sided=True, roughness=0.9))
        meshes.append({"name": "floor", "primitives": [{
            "attributes": {"POSITION": B.add(V, _ARRAY_BUFFER, minmax=True),
                           "NORMAL": B.add(np.tile(np.float32([0, 0, 1]), (4, 1)), _ARRAY_BUFFER)},
            "indices": B.add(F, _ELEMENT_ARRAY_BUFFER), "material": len(materials) - 1}]})
        nodes[0]["children"].append(len(nodes))
        nodes.append({"name": "floor", "mesh": len(meshes) - 1})

    binary = B.binary()
    doc = {
        "asset": {"version": "2.0", "generator": f"humo {humo.__version__}", "extras": dict(extras or {})},
        "scene": 0,
        "scenes": [{"name": "humo", "nodes": [0]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "animations": [{"name": "motion", "samplers": samplers, "channels": channels}],
        "accessors": B.accessors,
        "bufferViews": B.views,
        "buffers": [{"byteLength": len(binary)}],
    }
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * ((-len(js)) % 4)
    total = 12 + 8 + len(js) + 8 + len(binary)
    data = (struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(js), 0x4E4F534A) + js
            + struct.pack("<II", len(binary), 0x004E4942) + binary)
    stats = {"frames": len(Q), "duration": float(times[-1] - times[0]), "body_triangles": body_tris,
             "obstacle_triangles": obst_tris, "obstacle_triangles_in": int(counts.sum())}
    return data, stats


def write_glb(path: str | Path, model: HumanModel, Q: np.ndarray, t: np.ndarray | None = None, **kw) -> GlbInfo:
    """Write :func:`glb_bytes` to ``path`` atomically; keyword arguments as there."""
    data, stats = glb_bytes(model, Q, t, **kw)
    return GlbInfo(write_atomic(path, data), **stats)
