"""`humo run` on Picking with the real clips: every artifact, summary.json, the pictures, the
same bytes for the same seed; the pipeline's schemas."""
import json
from pathlib import Path

import numpy as np
import pytest

from humo import pipeline
from humo.cli.main import main
from humo.errors import ArtifactError
from humo.io import artifacts
from humo.io.artifacts import Artifact

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.realdata
def test_run_writes_everything_and_repeats_its_bytes(shared_dir, tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    args = ["run", str(REPO / "scenes" / "picking.yaml"), "--mocap", str(shared_dir / "cmu")]
    assert main(["-q", *args, "-o", str(a)]) == 0
    assert main(["-q", *args, "-o", str(b), "--no-pictures"]) == 0
    for name in ("hmp", "map", "criteria-hmp", "hmt1", "criteria-hmt1", "hmt2", "criteria-hmt2"):
        assert (a / f"{name}.npz").exists()
    for name in ("hmt2-sheet.png", "hmt2.gif", "hmt1-rules.png", "fig7.png", "hmt2.bvh", "hmt2.glb"):
        assert (a / name).stat().st_size > 1000
    assert not (b / "fig7.png").exists()
    h2a, h2b = artifacts.load(a / "hmt2.npz", "HMT-II"), artifacts.load(b / "hmt2.npz", "HMT-II")
    assert h2a.q.tobytes() == h2b.q.tobytes() and h2a.t.tobytes() == h2b.t.tobytes()
    pipeline.validate(h2a, "hmt2")
    s = json.loads((a / "summary.json").read_text())
    assert set(s["seconds"]) == {"planning", "search_mapping", "ps", "tv", "clr", "blend", "replanning", "sum"}
    assert s["seconds"]["sum"] == pytest.approx(sum(v for k, v in s["seconds"].items() if k != "sum"))
    assert s["check"]["hmp"]["ok"] and s["check"]["hmt2"]["ok"]
    assert s["check"]["hmt2"]["min_clearance"]["value"] > 0
    assert set(s["ps"]) == {"HMP", "HMT-I", "HMT-II"} and set(s["ps"]["HMP"]) == {"A1", "A2", "A3", "A4", "A5"}
    # the BVH is at exactly 30 fps
    assert "Frame Time: 0.0333333" in (a / "hmt2.bvh").read_text()


def test_validate_names_the_missing_array(model):
    q = np.repeat(model.postures["stand"][None], 4, axis=0)
    art = Artifact("HMT-II", q, np.arange(4) / 30, {}, {"phase": np.ones(4, int), "com_margin": np.zeros(4)})
    with pytest.raises(ArtifactError, match="zmp_margin"):
        pipeline.validate(art, "x.npz")
    art = Artifact("HMT-II", q, np.arange(4) / 30, {}, {"phase": np.ones(3, int), "com_margin": np.zeros(4),
                                                        "zmp_margin": np.zeros(4)})
    with pytest.raises(ArtifactError, match="phase.*shape"):
        pipeline.validate(art, "x.npz")
    assert [s[0] for s in pipeline.STAGES] == ["plan", "map", "criteria", "blend", "replan"]


def test_replan_refuses_a_non_hmt1(tmp_path, capsys, model):
    p = tmp_path / "hmp.npz"
    artifacts.save(p, Artifact("HMP", np.repeat(model.postures["stand"][None], 3, axis=0), None, {},
                               {"s": np.linspace(0, 1, 3), "phase": np.ones(3, int)}))
    assert main(["replan", str(p), "-o", str(tmp_path / "x.npz")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "HMT-I" in err and not (tmp_path / "x.npz").exists()


def test_run_with_a_bad_mocap_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["run", str(REPO / "scenes" / "picking.yaml"), "--mocap", str(tmp_path / "none"), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and "none" in err and err.count("\n") == 1
    assert not out.exists()


def test_a_text_file_is_not_an_artifact(tmp_path, capsys):
    assert main(["replan", str(REPO / "scenes" / "picking.yaml"), "-o", str(tmp_path / "x.npz")]) == 2
    assert "not a zip archive" in capsys.readouterr().err
