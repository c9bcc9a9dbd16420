"""glTF export: read back with pygltflib and trimesh, node animation against humo's FK, the
Khronos validator when Node has it, and the triangle budget."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import trimesh

from helpers import random_configurations
from humo.export.decimate import cluster_decimate, decimate, split_budget
from humo.export.gltf import write_glb
from humo.kinematics import fk
from humo.model.rotations import quat_to_matrix

pygltflib = pytest.importorskip("pygltflib")
REPO = Path(__file__).resolve().parents[2]


def _accessor(g, blob: bytes, i: int) -> np.ndarray:
    a = g.accessors[i]
    v = g.bufferViews[a.bufferView]
    k = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[a.type]
    dt = {5126: np.float32, 5125: np.uint32}[a.componentType]
    start = (v.byteOffset or 0) + (a.byteOffset or 0)
    arr = np.frombuffer(blob, dtype=dt, count=a.count * k, offset=start)
    return arr.reshape(a.count, k) if k > 1 else arr


def _trs(t, q):
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(np.array([q[3], q[0], q[1], q[2]]))
    T[:3, 3] = t
    return T


@pytest.fixture(scope="module")
def glb(model, tmp_path_factory, scene_obstacles):
    rng = np.random.default_rng(7)
    Q = random_configurations(model, rng, 6)
    t = np.array([0.0, 0.1, 0.25, 0.3, 0.5, 0.8])
    path = tmp_path_factory.mktemp("glb") / "m.glb"
    info = write_glb(path, model, Q, t, obstacles=scene_obstacles, floor_z=0.0, budget=4000)
    return path, info, Q, t, scene_obstacles


def test_animation_matches_fk(model, glb):
    path, info, Q, t, _ = glb
    g = pygltflib.GLTF2().load(str(path))
    blob = g.binary_blob()
    names = [n.name for n in g.nodes]
    anim = g.animations[0]
    assert len(anim.channels) == 2 * model.n_bodies
    by_node = {}
    for ch in anim.channels:
        s = anim.samplers[ch.sampler]
        assert s.interpolation == "LINEAR"
        times = _accessor(g, blob, s.input)
        np.testing.assert_allclose(times, t, atol=1e-6)
        by_node.setdefault(ch.target.node, {})[ch.target.path] = _accessor(g, blob, s.output)
    top = g.nodes[0]
    Ttop = _trs([0, 0, 0], top.rotation)
    # world transform of every body node at every key, by walking the glTF hierarchy
    parent = {c: i for i, n in enumerate(g.nodes) for c in (n.children or [])}
    ref = fk(model, Q)
    for k in range(len(Q)):
        for b, name in enumerate(model.body_names):
            i = names.index(name)
            T = np.eye(4)
            j = i
            while j != 0:
                ch = by_node[j]
                T = _trs(ch["translation"][k], ch["rotation"][k]) @ T
                j = parent[j]
            T = Ttop @ T
            # glTF is y up: humo's z is glTF's y, humo's x is glTF's z
            P = np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]], float)
            assert np.allclose(T[:3, 3], P @ ref[k, b, :3, 3], atol=2e-5)
            assert np.allclose(T[:3, :3], P @ ref[k, b, :3, :3], atol=2e-5)
    assert info.frames == 6 and info.duration == pytest.approx(0.8)


def test_trimesh_loads_scene_and_budget_holds(model, glb):
    path, info, Q, _, obst = glb
    sc = trimesh.load(path)
    assert isinstance(sc, trimesh.Scene)
    names = set(sc.geometry)
    assert {"table", "shelf", "ball", "floor"} <= names
    assert info.obstacle_triangles_in == sum(len(m.faces) for _, m in obst)
    assert info.obstacle_triangles <= 4000 < info.obstacle_triangles_in
    assert len(sc.geometry["table"].faces) == len(obst[0][1].faces)  # small meshes stay whole
    # in world space (y up), the scene stands on the floor and spans the table's height
    lo, hi = sc.bounds
    assert lo[1] == pytest.approx(0.0, abs=1e-4) and 1.5 < hi[1] < 2.5
    body = [n for n in model.body_names if n in names]
    assert len(body) == model.n_bodies  # every body carries at least one capsule


def _validator() -> tuple[str, Path] | None:
    node = shutil.which("node")
    if node is None:
        return None
    for base in (os.environ.get("HUMO_NODE_MODULES"), REPO / ".cache" / "node" / "node_modules",
                 REPO / "node_modules"):
        if base and (Path(base) / "gltf-validator").exists():
            return node, Path(base)
    r = subprocess.run([node, "-e", "require.resolve('gltf-validator')"], capture_output=True)
    return (node, None) if r.returncode == 0 else None


def test_khronos_validator(glb):
    found = _validator()
    if found is None:
        pytest.skip("Node or the npm package gltf-validator is not present "
                    "(npm install --prefix .cache/node gltf-validator)")
    node, base = found
    mod = "gltf-validator" if base is None else str(base / "gltf-validator")
    script = (f"const v=require({json.dumps(mod)});const fs=require('fs');"
              "v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[1])))"
              ".then(r=>console.log(JSON.stringify(r.issues))).catch(e=>{console.error(e);process.exit(3)});")
    r = subprocess.run([node, "-e", script, str(glb[0])], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    issues = json.loads(r.stdout)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"][:5]


def test_single_frame_body_alone_is_valid(model, tmp_path):
    path = tmp_path / "one.glb"
    info = write_glb(path, model, model.posture("stand")[None], None)
    assert info.frames == 1 and info.duration == 0.0 and info.obstacle_triangles == 0
    g = pygltflib.GLTF2().load(str(path))
    used = {p.material for m in g.meshes for p in m.primitives}
    assert used == set(range(len(g.materials)))  # no unused materials
    found = _validator()
    if found is not None:
        test_khronos_validator((path,))


def test_path_without_timing_plays_at_default_rate(model, tmp_path):
    Q = np.linspace(model.posture("stand"), model.posture("crouch"), 31)
    info = write_glb(tmp_path / "p.glb", model, Q, None)
    assert info.duration == pytest.approx(1.0)
    info = write_glb(tmp_path / "p.glb", model, Q, None, fps=10)
    assert info.duration == pytest.approx(3.0)


def test_split_budget():
    rng = np.random.default_rng(1)
    for _ in range(50):
        counts = rng.integers(1, 50000, rng.integers(1, 8))
        budget = int(rng.integers(100, 60000))
        lim = split_budget(counts, budget)
        assert np.all(lim <= counts)
        if counts.sum() <= budget:
            assert np.array_equal(lim, counts)
        else:
            assert lim.sum() <= budget
            assert lim.sum() > budget - len(counts)  # the cap is the largest that fits


@pytest.mark.parametrize("method", [decimate, cluster_decimate])
def test_decimation_keeps_the_shape(method):
    m = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    d = method(m, 2000)
    assert 100 < len(d.faces) <= 2000
    r = np.linalg.norm(d.vertices, axis=1)
    assert np.all(np.abs(r - 1.0) < 0.1)
    assert abs(d.area - m.area) / m.area < 0.1
