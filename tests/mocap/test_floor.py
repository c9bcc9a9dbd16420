"""The floor under a retargeted clip (issue 13): the lowest support level, balanced between
the soles; stance on a raised support is not floor stance; the median sole height in floor
stance under 1 cm on every shared clip."""
from __future__ import annotations

import numpy as np
import pytest

from humo.mocap import floor as ground
from humo.mocap.library import discover, read_motion
from humo.mocap.retarget import place_on_floor, retarget


def _standing(model, T: int) -> np.ndarray:
    return np.repeat(model.posture("stand")[None], T, axis=0)


def test_a_step_held_most_of_the_clip_is_not_the_floor(model):
    """30% of the clip on the floor, then 70% on a 20 cm step: a percentile over all
    supported frames would put the floor on the step."""
    Q = _standing(model, 400)
    Q[120:, 2] += 0.20
    Q[:, 2] += 0.5
    placed, _ = place_on_floor(model, Q, 120.0, True)
    H, on, raised = ground.floor_stance(model, placed, 120.0)
    assert np.abs(H[:110]).max() < 0.005
    assert np.all(H[130:] > 0.19)
    assert on[:110].all() and not on[130:].any() and raised[130:].all()
    st = ground.sole_stats(model, placed, 120.0)
    assert abs(st.median) < 0.005 and st.raised > 0.65


def test_uneven_soles_are_balanced_about_the_floor(model):
    """One knee bent, the foot flat: that sole stands higher; the floor lies midway, so
    neither foot is further off than half the difference."""
    Q = _standing(model, 200)
    H0, _ = ground.sole_heights(model, Q, 120.0)
    Q[:, model.dof_index("ltibia_rx")] += np.radians(20)
    Q[:, model.dof_index("lfemur_rx")] -= np.radians(10)
    Q[:, model.dof_index("lfoot_rx")] -= np.radians(10)
    H1, _ = ground.sole_heights(model, Q, 120.0)
    gap = float(np.median(H1[:, 0] - H1[:, 1]))
    assert 0.005 < gap < ground.STANCE_ABOVE_OTHER  # still both in stance
    placed, _ = place_on_floor(model, Q + 0.0, 120.0, True)
    st = ground.sole_stats(model, placed, 120.0)
    assert st.left == pytest.approx(gap / 2, abs=1e-6) and st.right == pytest.approx(-gap / 2, abs=1e-6)
    assert st.worst_foot == pytest.approx(gap / 2, abs=1e-6) and st.raised == 0.0


def test_lowest_level_needs_a_share_of_the_frames():
    z = np.r_[np.full(5, -0.30), np.full(300, 0.0), np.full(600, 0.40)]
    assert ground.lowest_level(z) == pytest.approx(0.0)        # 5 of 905 frames: a glitch
    assert ground.lowest_level(np.r_[np.full(200, -0.2), z]) == pytest.approx(-0.2)


@pytest.mark.parametrize("folder", ["cmu", "cmu-bvh"])
def test_median_sole_height_in_floor_stance_on_every_shared_clip(shared_dir, model, folder):
    files = discover(shared_dir / folder) if (shared_dir / folder).is_dir() else []
    if not files:
        pytest.skip(f"../shared/{folder} is not present")
    out = {}
    for f in files:
        mo = read_motion(f)
        st = ground.sole_stats(model, retarget(mo, model, clip=True).q, mo.fps)
        assert st is not None and st.frames > 0.05 * mo.n_frames, f.name
        out[f.stem] = st
    bad = {k: round(100 * v.median, 2) for k, v in out.items() if not abs(v.median) < 0.01}
    assert not bad, f"median sole height in floor stance >= 1 cm [cm]: {bad}"
    # the soles' left/right asymmetry stays within what the sources' skeletons explain
    assert max(v.worst_foot for v in out.values()) < 0.015
    # level walks are all floor; the steps and the stool are recognised as raised
    if folder == "cmu":
        for k in ("14_21", "14_27", "14_28"):
            assert out[k].raised > 0.3, (k, out[k])
        assert all(out[k].raised < 0.02 for k in out if k.startswith(("02_", "16_")))
