"""Shared fixtures: the model (once per session), a seeded generator, random configurations,
and the location of the real CMU data in ../shared (tests that need it skip without it)."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from helpers import random_configurations
from humo import model as model_mod

REPO = Path(__file__).resolve().parents[1]
# The CMU clips live in ../shared next to the checkout (CI has them); HUMO_SHARED overrides.
SHARED = Path(os.environ.get("HUMO_SHARED", REPO.parent / "shared"))


@pytest.fixture(scope="session")
def model():
    return model_mod.load()


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture
def random_q(model, rng):
    return random_configurations(model, rng, 64)


@pytest.fixture(scope="session")
def shared_dir():
    if not SHARED.exists():
        pytest.skip("../shared (the CMU clips) is not present")
    return SHARED


_PIPE: dict = {}


@pytest.fixture(scope="session")
def picking_hmt1(tmp_path_factory, shared_dir):
    """(HMT-I, HMP) of scenes/picking.yaml with the CMU clips, made once per session."""
    if "picking" not in _PIPE:
        from humo.cli.main import main
        from humo.io import artifacts

        d = tmp_path_factory.mktemp("pick")
        assert main(["-q", "plan", str(REPO / "scenes" / "picking.yaml"), "-o", str(d / "hmp.npz")]) == 0
        assert main(["-q", "blend", str(d / "hmp.npz"), "--mocap", str(shared_dir / "cmu"), "-o", str(d / "hmt1.npz")]) == 0
        _PIPE["picking"] = (artifacts.load(d / "hmt1.npz"), artifacts.load(d / "hmp.npz"))
    return _PIPE["picking"]
