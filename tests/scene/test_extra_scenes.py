"""The easy reach scenes of ``scenes/extra`` (benchmarks of issue 14, not the paper's): each
loads, and ``humo scene check`` passes it with the goal ``humo plan`` uses reaching its target."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from humo import scene as scene_mod
from humo.cli.main import main

EXTRA = Path(__file__).resolve().parents[2] / "scenes" / "extra"


@pytest.mark.parametrize("name", ["reach_shelf", "reach_car"])
def test_extra_scene_checks(name, model, capsys):
    sc = scene_mod.load(EXTRA / f"{name}.yaml", model)
    assert sc.goal_targets and sc.locomotion is None
    assert np.allclose(sc.start[:2], sc.goal[:2], atol=0.2)  # a reach on the spot, no walk
    rc = main(["scene", "check", str(EXTRA / f"{name}.yaml")])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "the goal humo plan uses" in out
    within = re.search(r"the goal reaches it within ([0-9.]+) cm", out)
    assert within and float(within.group(1)) <= 0.5, out
