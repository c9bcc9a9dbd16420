import json
from pathlib import Path

import numpy as np
import pytest

from humo.errors import ArtifactError
from humo.io import artifacts as art


def _sample(kind="HMP", T=7):
    q = np.arange(T * 38, dtype=float).reshape(T, 38) / 100.0
    return art.Artifact(kind, q, np.linspace(0, 1, T), {"seed": 3, "note": "x"}, {"s": np.linspace(0, 1, T)})


def test_roundtrip(tmp_path):
    a = _sample()
    p = art.save(tmp_path / "hmp.npz", a)
    b = art.load(p, "HMP")
    assert b.kind == "HMP" and np.array_equal(b.q, a.q) and np.array_equal(b.t, a.t)
    assert b.meta == {"seed": 3, "note": "x"} and np.array_equal(b.arrays["s"], a.arrays["s"])
    assert list(tmp_path.iterdir()) == [p]  # no temporary left behind


def test_optional_t(tmp_path):
    a = art.Artifact("HMT-II", np.zeros((3, 38)))
    assert art.load(art.save(tmp_path / "x.npz", a)).t is None


def test_make_meta_records_provenance(tmp_path, model):
    scene = tmp_path / "s.yaml"
    scene.write_text("a: 1\n")
    m = art.make_meta(scene_path=scene, model=model, seed=5, seconds={"plan": 1.5})
    assert m["scene_sha256"] == art.sha256_file(scene) and m["model_sha256"] == model.sha256
    assert m["seed"] == 5 and m["seconds"] == {"plan": 1.5} and "humo_version" in m and "command" in m


def test_interrupted_write_keeps_previous_file(tmp_path, monkeypatch):
    p = tmp_path / "hmp.npz"
    art.save(p, _sample(T=5))
    before = p.read_bytes()

    def boom(*a, **k):
        raise KeyboardInterrupt  # killed mid-write

    monkeypatch.setattr(np, "savez", boom)
    with pytest.raises(KeyboardInterrupt):
        art.save(p, _sample(T=9))
    assert p.read_bytes() == before
    assert [x.name for x in tmp_path.iterdir()] == ["hmp.npz"]


def _write_raw(path, **arrays):
    np.savez(path, **arrays)
    return path


def _good_raw(**over):
    d = dict(kind=np.array("HMP"), schema_version=np.array(1), q=np.zeros((4, 38)), meta=np.array(json.dumps({})))
    d.update(over)
    return {k: v for k, v in d.items() if v is not None}


@pytest.mark.parametrize("case, over, match", [
    ("wrong kind", {"kind": np.array("MAP")}, "is a MAP artifact, expected HMP"),
    ("unknown kind", {"kind": np.array("FOO")}, "unknown kind 'FOO'"),
    ("newer schema", {"schema_version": np.array(99)}, "schema version 99 is newer"),
    ("missing q", {"q": None}, "missing key 'q'"),
    ("missing meta", {"meta": None}, "missing key 'meta'"),
    ("q wrong shape", {"q": np.zeros((4, 37))}, r"shape \(T, 38\)"),
    ("q with nan", {"q": np.full((2, 38), np.nan)}, "NaN"),
    ("t wrong shape", {"t": np.zeros(3)}, r"t must have shape \(4,\)"),
    ("meta not json", {"meta": np.array("{oops")}, "not valid JSON"),
])
def test_bad_artifacts_name_file_and_problem(tmp_path, case, over, match):
    p = _write_raw(tmp_path / "bad.npz", **_good_raw(**over))
    with pytest.raises(ArtifactError, match=match) as e:
        art.load(p, "HMP")
    assert str(p) in str(e.value)


def test_not_an_npz(tmp_path):
    p = tmp_path / "junk.npz"
    p.write_bytes(b"this is not a zip")
    with pytest.raises(ArtifactError, match="not a readable .npz"):
        art.load(p)
    with pytest.raises(ArtifactError, match="no such file"):
        art.load(tmp_path / "none.npz")


def test_constructor_checks_shapes():
    with pytest.raises(ArtifactError):
        art.Artifact("HMP", np.zeros((3, 10)))
    with pytest.raises(ArtifactError):
        art.Artifact("HMP", np.zeros((3, 38)), t=np.zeros(4))
    with pytest.raises(ArtifactError):
        art.Artifact("NOPE", np.zeros((3, 38)))
