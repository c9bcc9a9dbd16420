"""Artifacts travel: the scene an artifact records (relative to the working directory it was
made in) is found from any working directory, beside the artifact first, checked by its
sha256; messages keep the recorded path."""
from __future__ import annotations

import logging
import shutil

import numpy as np
import pytest

from humo.context import find_scene
from humo.errors import ArtifactError
from humo.export.source import load_source
from humo.io import artifacts

SCENE = """\
name: tiny
obstacles:
  - {name: block, type: box, params: {size: [0.4, 0.4, 0.4]}, pose: {translation: [1.0, 0.0, 0.2]}}
start: {posture: stand}
goal: {posture: stand, root: {x: 0.1}}
"""


def _plan_like(tmp_path, monkeypatch, model, out="out/a.npz"):
    """A project folder tmp/proj with scenes/tiny.yaml and an artifact saved to proj/<out> from
    inside proj, recording the scene as 'scenes/tiny.yaml' (what `humo plan` does)."""
    proj = tmp_path / "proj"
    (proj / "scenes").mkdir(parents=True)
    (proj / "scenes" / "tiny.yaml").write_text(SCENE)
    monkeypatch.chdir(proj)
    meta = artifacts.make_meta(scene_path="scenes/tiny.yaml", model=model, seed=0)
    q = np.tile(model.posture("stand"), (3, 1))
    art = artifacts.Artifact("HMP", q, np.array([0.0, 0.5, 1.0]), meta, {})
    path = artifacts.save(proj / out, art) if not out.startswith("/") else artifacts.save(out, art)
    return proj, path


def test_the_scene_is_found_from_another_working_directory(tmp_path, monkeypatch, model):
    proj, path = _plan_like(tmp_path, monkeypatch, model)
    meta = artifacts.load(path).meta
    assert meta["scene"] == "scenes/tiny.yaml" and meta["scene_from_artifact"] == "../scenes/tiny.yaml"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert find_scene(path, meta["scene"], meta).resolve() == proj / "scenes" / "tiny.yaml"
    src = load_source(path)
    assert src.scene_path.resolve() == proj / "scenes" / "tiny.yaml" and len(src.obstacles) == 1
    # the whole project moved: still found, beside the artifact
    shutil.move(proj, tmp_path / "moved")
    moved = tmp_path / "moved" / "out" / "a.npz"
    assert load_source(moved).scene_path.resolve() == tmp_path / "moved" / "scenes" / "tiny.yaml"


def test_an_artifact_saved_outside_the_project(tmp_path, monkeypatch, model):
    (tmp_path / "outside").mkdir()
    proj, path = _plan_like(tmp_path, monkeypatch, model, out=str(tmp_path / "outside" / "a.npz"))
    monkeypatch.chdir(tmp_path / "outside")
    assert load_source(path).scene_path.resolve() == proj / "scenes" / "tiny.yaml"


def test_the_sha256_picks_the_right_file_and_a_changed_one_warns(tmp_path, monkeypatch, model, caplog):
    proj, path = _plan_like(tmp_path, monkeypatch, model)
    meta = artifacts.load(path).meta
    # another scenes/tiny.yaml in the new working directory, with other contents
    other = tmp_path / "other"
    (other / "scenes").mkdir(parents=True)
    (other / "scenes" / "tiny.yaml").write_text(SCENE.replace("x: 0.1", "x: 0.2"))
    monkeypatch.chdir(other)
    meta_no_rel = {k: v for k, v in meta.items() if k != "scene_from_artifact"}
    # found as recorded (from the working directory) and under the artifact's parents; the hash decides
    assert find_scene(path, meta["scene"], meta_no_rel).resolve() == proj / "scenes" / "tiny.yaml"
    (proj / "scenes" / "tiny.yaml").write_text(SCENE.replace("x: 0.1", "x: 0.3"))
    with caplog.at_level(logging.WARNING, logger="humo.context"):
        got = find_scene(path, meta["scene"], meta)
    assert got.resolve() == proj / "scenes" / "tiny.yaml"  # beside the artifact comes first
    assert "differs from the one it was made with" in caplog.text


def test_a_missing_scene_names_the_recorded_path(tmp_path, monkeypatch, model):
    proj, path = _plan_like(tmp_path, monkeypatch, model)
    (proj / "scenes" / "tiny.yaml").unlink()
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ArtifactError, match=r"a\.npz: its scene scenes/tiny\.yaml is not found; pass --scene PATH"):
        find_scene(path, "scenes/tiny.yaml", artifacts.load(path).meta)
