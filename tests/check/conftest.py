"""Fixtures for the ``humo check`` tests: a valid HMP of Picking, planned once per session
through the CLI (about 3 s), and Picking's scene, held model and checker."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from humo import scene as scene_mod
from humo.cli.main import main
from humo.collision import Checker
from humo.io import artifacts

REPO = Path(__file__).resolve().parents[2]
PICKING = REPO / "scenes" / "picking.yaml"


@pytest.fixture(scope="session")
def picking_hmp(tmp_path_factory) -> Path:
    """Path of a valid HMP of scenes/picking.yaml (seed 1), from ``humo plan``."""
    out = tmp_path_factory.mktemp("check") / "picking-hmp.npz"
    rc = main(["-q", "plan", str(PICKING), "-o", str(out)])
    assert rc == 0 and out.exists()
    return out


@pytest.fixture(scope="session")
def picking(model):
    """(scene, held model, checker) of scenes/picking.yaml."""
    sc = scene_mod.load(PICKING)
    m = sc.model(model)
    return sc, m, Checker(sc, m)


@pytest.fixture
def planted(picking_hmp, tmp_path):
    """Write a copy of the valid HMP with ``q`` (and optionally ``t``, ``kind``, arrays)
    replaced: planted(q=..., name=...) -> path."""
    art = artifacts.load(picking_hmp)

    def write(q=None, t="same", kind=None, arrays=None, name="planted.npz", drop=()):
        arr = {k: v for k, v in (art.arrays if arrays is None else arrays).items() if k not in drop}
        new = artifacts.Artifact(kind or art.kind, art.q if q is None else np.asarray(q),
                                 art.t if isinstance(t, str) else t, dict(art.meta), arr)
        return artifacts.save(tmp_path / name, new)

    write.art = art
    return write
