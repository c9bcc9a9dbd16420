"""A failure says what blocked: the checker remembers the last colliding configurations and
names the body parts and obstacles they met most often; a failed plan's message carries it."""
from __future__ import annotations

import numpy as np
import pytest

from humo import scene as scene_mod
from humo.collision import Checker
from humo.errors import PlanningFailed
from humo.plan.planner import _phase

BOX = """\
name: blocked
bounds: {{lo: [-0.1, -0.1, 0.8], hi: [0.1, 0.1, 1.1]}}
obstacles:
  - {{name: block, type: box, params: {{size: [0.08, 0.08, 0.08]}}, pose: {{translation: [{x}, {y}, {z}]}}}}
start: {{posture: stand}}
goal: {{posture: stand}}
"""


def test_blocked_counts_what_the_last_collisions_met(tmp_path, model):
    p = tmp_path / "s.yaml"
    p.write_text(BOX.format(x=0.03, y=0.27, z=0.85))  # a small block at the left hand
    sc = scene_mod.load(p, model)
    ch = Checker(sc, sc.model(model), cache_dir=tmp_path / "cache", h_min=0.02)
    assert ch.blocked_message() == ""
    rng = np.random.default_rng(0)
    Q = np.tile(sc.start, (50, 1))
    Q[:, 0] += rng.uniform(-0.02, 0.02, 50)
    Q[25:, 0] += 2.0  # half of them far from everything: free
    hit = ch.in_collision(Q)
    assert hit[:25].all() and not hit[25:].any()
    rows = ch.blocked()
    parts = {a for a, b, _, _ in rows if b == "block"}
    assert parts == {"lhand"}
    top = [r for r in rows if r[1] == "block"][0]
    assert top[2] == 4  # BLOCKED_PER_CALL of the 25 colliding rows are remembered, all meet the block
    assert np.allclose(top[3][:2], sc.start[:2], atol=0.02)
    msg = ch.blocked_message()
    assert msg.startswith("the last 4 colliding checks were blocked most often by lhand - block (4 of 4, root near (0.0")


def test_a_failed_phase_names_what_blocked(tmp_path, model):
    """The planner's phase wrapper adds the clause to the failure (deterministically: a phase
    whose searches ran into the block, then gave up)."""
    p = tmp_path / "s.yaml"
    p.write_text(BOX.format(x=0.03, y=0.27, z=0.85))
    sc = scene_mod.load(p, model)
    ch = Checker(sc, sc.model(model), cache_dir=tmp_path / "cache", h_min=0.02)

    def search():
        ch.in_collision(np.tile(sc.start, (3, 1)))
        raise PlanningFailed("no path found within the time limit: step 2 (component A2) failed last")

    with pytest.raises(PlanningFailed) as e:
        _phase("act", search, ch)
    msg = str(e.value)
    assert msg.startswith("act phase: no path found within the time limit: step 2 (component A2) failed last; "
                          "the last 3 colliding checks were blocked most often by lhand - block (3 of 3, root near (0.0, 0.0, 1.01) m)")
    assert "\n" not in msg
    with pytest.raises(PlanningFailed, match=r"^no path$"):  # nothing collided: the message is unchanged
        _phase("", lambda: (_ for _ in ()).throw(PlanningFailed("no path")), Checker(
            sc, sc.model(model), cache_dir=tmp_path / "cache", h_min=0.02))
