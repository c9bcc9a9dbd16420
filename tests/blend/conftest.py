"""Fixtures of the blend tests: the CMU posture database (../shared, skipped without it),
a small scene with one box that can be moved towards the body, and the picking HMP."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from humo import scene as scene_mod

REPO = Path(__file__).resolve().parents[2]
_CACHE: dict = {}

BOX_SCENE = """
name: box
floor: {{height: 0.0}}
bounds: {{lo: [-0.3, -0.3, 0.5], hi: [0.3, 0.3, 1.1]}}
obstacles:
  - name: box
    type: rounded_box
    params: {{size: [0.3, 1.0, 2.0], radius: 0.01, detail: 2}}
    pose: {{translation: [{x}, 0.0, 1.0]}}
start: {{posture: stand, support: [lfoot, rfoot]}}
goal: {{posture: stand, support: [lfoot, rfoot]}}
task: {{time_limit: 10, seed: 0}}
"""


@pytest.fixture(scope="session")
def cmu_db(model, shared_dir):
    if "cmu" not in _CACHE:
        from humo.mocap import load_database

        _CACHE["cmu"] = load_database(shared_dir / "cmu", model)
    return _CACHE["cmu"]


@pytest.fixture(scope="session")
def box_scene(tmp_path_factory):
    """x -> a scene with a 30 cm thick wall whose near face is at x - 0.15 m."""
    root = tmp_path_factory.mktemp("box")

    def make(x: float):
        p = root / f"box_{x:.3f}.yaml"
        p.write_text(BOX_SCENE.format(x=x))
        return scene_mod.load(p)

    return make


@pytest.fixture(scope="session")
def picking_hmp(model, tmp_path_factory):
    """The HMP of scenes/picking.yaml (planned once, ~3 s)."""
    if "hmp" not in _CACHE:
        from humo.cli.main import main

        out = tmp_path_factory.mktemp("hmp") / "hmp.npz"
        assert main(["-q", "plan", str(REPO / "scenes" / "picking.yaml"), "-o", str(out)]) == 0
        _CACHE["hmp"] = out
    return _CACHE["hmp"]
