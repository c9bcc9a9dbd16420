"""Fixtures for the mocap tests: real CMU clips from ../shared (skipped without them) and
small synthetic files.  Puts this folder on sys.path for ``mocap_helpers``."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def cmu(shared_dir):
    d = shared_dir / "cmu"
    if not d.is_dir():
        pytest.skip("../shared/cmu is not present")
    return d


@pytest.fixture(scope="session")
def cmu_bvh(shared_dir):
    d = shared_dir / "cmu-bvh"
    if not d.is_dir():
        pytest.skip("../shared/cmu-bvh is not present")
    return d


@pytest.fixture(scope="session")
def pybullet_motions():
    pytest.importorskip("pybullet_data")
    from humo.mocap.deepmimic import pybullet_motions_dir

    return pybullet_motions_dir()
