"""Hypothesis fuzzing of the YAML scene loader: mutated text, mutated structure and raw bytes
either load into a Scene or raise an error of the HumoError family, never anything else (the
pattern of tests/mocap/test_fuzz.py).  HUMO_FUZZ_EXAMPLES sets the budget (``make fuzz``)."""
from __future__ import annotations

import copy
import os
import tempfile
from pathlib import Path
from unittest import mock

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers import mutated

from humo import scene as scene_mod
from humo.errors import HumoError
from humo.scene import loader

#: The suite's budget per test; ``make fuzz`` raises it.
EXAMPLES = int(os.environ.get("HUMO_FUZZ_EXAMPLES", "60"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                                 HealthCheck.function_scoped_fixture])
ALPHABET = "0123456789.-+eE \t\n{}:#[],\"'&*!|>%@`abcxyz_"

SEED = """\
name: fuzz
floor: {height: 0.0}
bounds: {lo: [-1.0, -1.0, 0.0], hi: [1.5, 1.0, 1.5]}
obstacles:
  - name: block
    type: box
    params: {size: [0.4, 0.4, 0.4]}
    pose: {translation: [1.0, 0.0, 0.2], rotation: {z: 10}}
  - name: slab
    type: rounded_box
    params: {size: [0.3, 0.6, 0.1], radius: 0.02, detail: 2, flat: 1}
    pose: {translation: [1.0, 0.5, 1.2]}
    scale: [1.0, 1.0, 2.0]
  - name: post
    type: cylinder
    params: {radius: 0.05, height: 1.0, axis: z, sections: 8}
    pose: {translation: [-0.8, 0.6, 0.5]}
held:
  - name: cup
    body: rwrist
    mass: 0.3
    capsules:
      - {name: body, a: [0.0, 0.0, -0.05], b: [0.0, 0.0, 0.05], radius: 0.04}
start: {posture: stand}
goal:
  posture: stand
  root: {x: 0.1, yaw: 5}
  targets: [{frame: rhand, position: [0.3, -0.2, 1.0]}]
task: {time_limit: 10, seed: 3}
"""
#: Small enough that no mutated ``detail`` makes an example slow; the cap itself is tested in
#: test_bad_inputs.py.
FUZZ_TRIANGLES = 20_000


def _load(text: str | bytes, model):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "scene.yaml"
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text, encoding="utf-8", errors="surrogatepass")
        with mock.patch.object(loader, "MAX_TRIANGLES", FUZZ_TRIANGLES):
            try:
                sc = scene_mod.load(p, model)
            except HumoError as exc:
                msg = str(exc)
                assert msg and "\n" not in msg and str(p) in msg, msg  # one line naming the file
                return None
    assert sc.start.shape == (38,) and np.isfinite(sc.start).all() and np.isfinite(sc.goal).all()
    assert all(np.isfinite(o.mesh.vertices).all() for o in sc.obstacles)
    assert sc.triangle_count() <= FUZZ_TRIANGLES
    return sc


def test_the_seed_scene_loads(model):
    sc = _load(SEED, model)
    assert sc is not None and len(sc.obstacles) == 3 and sc.seed == 3 and len(sc.held) == 1




@SETTINGS
@given(text=mutated(SEED, ALPHABET))
def test_fuzz_scene_text(model, text):
    _load(text, model)


values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**20, 10**20) | st.text(max_size=6)
    | st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0, -1, 1e-9, 1e9, 512, 513, "auto", "z"]),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=6) | st.sampled_from(
        ["size", "radius", "detail", "x", "z", "name", "type", "params"]), kids, max_size=3),
    max_leaves=12)


def _paths(node, prefix=()):
    """Every key path of a parsed document."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


SEED_DATA = yaml.safe_load(SEED)
SEED_PATHS = list(_paths(SEED_DATA))


@SETTINGS
@given(where=st.lists(st.sampled_from(SEED_PATHS[1:]), min_size=1, max_size=3), new=st.lists(values, min_size=3,
                                                                                               max_size=3))
def test_fuzz_scene_structure(model, where, new):
    data = copy.deepcopy(SEED_DATA)
    for path, value in zip(where, new):
        node = data
        try:
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = value
        except (KeyError, IndexError, TypeError):  # an earlier replacement removed the path
            continue
    _load(yaml.safe_dump(data), model)


@settings(max_examples=max(10, EXAMPLES // 2), deadline=None)
@given(data=st.binary(max_size=300) | st.text(max_size=200).map(lambda s: s.encode("utf-8", "surrogatepass")))
def test_fuzz_scene_bytes(model, data):
    _load(data, model)
