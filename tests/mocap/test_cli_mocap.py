"""``humo mocap index / info / accuracy / compare`` through the CLI entry point."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from humo import model as humo_model
from humo.cli.main import main
from humo.mocap.database import PostureDB


@pytest.fixture(scope="module")
def small_tree(cmu, tmp_path_factory):
    root = tmp_path_factory.mktemp("tree")
    (root / "16").mkdir()
    for f in ("16.asf", "16_33.amc"):
        shutil.copy(cmu / "16" / f, root / "16" / f)
    return root


def test_index_then_info(small_tree, tmp_path, capsys):
    out = tmp_path / "db.npz"
    assert main(["-q", "mocap", "index", str(small_tree), "-o", str(out), "--threshold", "0.3", "--jobs", "1"]) == 0
    text = capsys.readouterr().out
    assert "1 clips, 285 frames" in text and "threshold 0.300 rad" in text and f"wrote {out}" in text
    db = PostureDB.load(out)
    assert db.threshold == 0.3 and db.meta["files"][0]["path"] == "16/16_33.amc"
    assert db.meta["files"][0]["sha256"] and db.meta["files"][0]["asf_sha256"]
    assert main(["mocap", "info", str(out), "--clips"]) == 0
    info = capsys.readouterr().out
    for c in ("A1", "A2", "A3", "A4", "A5"):
        assert f"\n{c} " in info
    assert "16_33" in info and "compression" in info and "joint limits" in info
    assert main(["mocap", "index", str(small_tree), "-o", str(tmp_path / "raw.npz"), "--no-clip", "--jobs", "1"]) == 0
    raw = PostureDB.load(tmp_path / "raw.npz")
    assert not raw.meta["limits"]["clipped"]
    m = humo_model.load()
    outside = ((raw.clips[0].q[:, 6:] < m.lower[6:] - 1e-9) | (raw.clips[0].q[:, 6:] > m.upper[6:] + 1e-9)).any()
    assert np.array_equal(raw.clips[0].q, db.clips[0].q) == (not outside)  # clipping changed exactly those


def test_bad_inputs_are_one_line_errors(small_tree, tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    out = tmp_path / "x.npz"
    for argv, expect in [
        (["mocap", "index", str(empty), "-o", str(out)], "no motion files"),
        (["mocap", "info", str(small_tree / "16" / "16.asf")], "not a readable .npz"),
        (["mocap", "index", str(small_tree), "-o", str(out), "--threshold", "-1"], "--threshold"),
        (["mocap", "index", str(small_tree), "-o", str(out), "--joint-map", "dazz"], "did you mean 'daz'"),
    ]:
        rc = main(argv)
        err = capsys.readouterr().err
        assert rc == 2, argv
        assert err.startswith("error: ") and err.count("\n") == 1 and expect in err, err
        assert not out.exists()


def test_accuracy_and_compare(small_tree, cmu, cmu_bvh, capsys, tmp_path):
    bad = tmp_path / "tree"
    shutil.copytree(small_tree, bad)
    (bad / "16" / "16_99.amc").write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 4 5 6\nlknee 1\n")
    assert main(["-q", "mocap", "accuracy", str(bad)]) == 0  # goes on past a bad file, as index does
    out = capsys.readouterr().out
    rows = {ln.split()[0]: [float(x) if x != "-" else np.nan for x in ln.split()[1:10]] for ln in out.splitlines()
            if ln[:1].isalpha() and len(ln.split()) in (10, 11) and ln.split()[1][:1].isdigit()}
    # stored (within limits), unconstrained, stored vs unconstrained: mean p95 max each
    assert rows["lfemur"][0] < 1e-3 and rows["upperback"][0] < 5 and rows["lhand"][0] > 5
    assert rows["lfemur"][3] < 1e-3 and rows["lowerback"][6] < 1.0
    assert "skipped" in out and "16_99.amc" in out and "median sole height in floor stance" in out
    # each target's figure beside it, per clip
    import re

    n = len([f for f in bad.rglob("*.amc") if f.name != "16_99.amc"])
    assert re.search(rf"per clip: within both targets in {n} of {n} clips; largest mean 0\.\d\d deg", out), out
    assert re.search(rf"under 1 cm \(target\) in {n} of {n} clips", out), out
    assert main(["mocap", "compare", str(cmu / "02" / "02_02.amc"), str(cmu_bvh / "02_02.bvh"), "--skip", "3"]) == 0
    out = capsys.readouterr().out
    assert "295 frames" in out and "lfemur" in out


def test_discover_follows_symlinked_subject_folders(tmp_path, shared_dir):
    import os

    from humo.mocap.library import discover

    lib = tmp_path / "lib"
    lib.mkdir()
    os.symlink((shared_dir / "cmu" / "16").resolve(), lib / "16")
    os.symlink((shared_dir / "cmu" / "16").resolve(), lib / "again")   # the same folder twice: once
    found = discover(lib)
    assert len(found) == len(list((shared_dir / "cmu" / "16").glob("*.amc")))
    assert all(p.suffix == ".amc" for p in found)
