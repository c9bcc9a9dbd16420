"""`humo plan` on the real benchmark scenes: exit codes, artifacts, determinism."""
import time
from pathlib import Path

import numpy as np
import pytest

from humo.cli.main import main
from humo.io import artifacts

REPO = Path(__file__).resolve().parents[2]


def _scene_with(tmp_path, name, old, new):
    src = (REPO / "scenes" / f"{name}.yaml").read_text()
    assert old in src
    p = tmp_path / f"{name}_edit.yaml"
    p.write_text(src.replace(old, new))
    # mesh paths are relative to the YAML: these scenes are generated, so no files to copy
    return p


def test_goal_inside_an_obstacle_exits_1_quickly(tmp_path, capsys):
    # move the goal 40 cm back: the body stands inside the grate
    bad = _scene_with(tmp_path, "picking", "  root: {x: 0.1008}", "  root: {x: -0.3}")
    out = tmp_path / "hmp.npz"
    t0 = time.perf_counter()
    rc = main(["plan", str(bad), "-o", str(out), "--time-limit", "30"])
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert rc == 1
    assert err.startswith("error: ") and "goal" in err and "grate" in err and err.count("\n") == 1
    assert not out.exists()
    assert elapsed < 15.0  # well inside its 30 s limit


def test_bad_scene_file_exits_2(tmp_path, capsys):
    bad = _scene_with(tmp_path, "picking", "task: {time_limit: 60, seed: 1}", "task: {time_limit: -3, seed: 1}")
    rc = main(["plan", str(bad), "-o", str(tmp_path / "x.npz")])
    assert rc == 2 and capsys.readouterr().err.startswith("error: ")
    assert not (tmp_path / "x.npz").exists()
