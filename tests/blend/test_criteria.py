"""CLR, PS and TV: the laws the issue names, on real scenes and clips."""
import numpy as np
import pytest

from humo.blend.clearance import clearance_ratio, unit_samples
from humo.blend.criteria import clr_frames
from humo.blend.similarity import SimilarityConfig, posture_similarity
from humo.blend.torque import joint_torques, torque_variation
from humo.collision import Checker


def test_clr_is_one_in_empty_space_and_falls_as_obstacles_close_in(model, box_scene, rng):
    q = model.postures["stand"][None].copy()
    q[0, 29] = np.radians(-80)  # left arm forward (lhumerus_ry), towards the wall in +x
    q[0, 34] = np.radians(-80)
    clr = []
    for x in (3.0, 0.6, 0.53, 0.49):     # the wall's near face at 2.85, 0.45, 0.38, 0.34 m; hands reach 0.3 m
        sc = box_scene(x)
        ch = Checker(sc, model)
        clr.append(clearance_ratio(model, ch, q, np.random.default_rng(0), samples=256)[0])
    clr = np.array(clr)                       # (4 distances, 5 components)
    assert np.all(clr[0, 1:] == 1.0)          # far away: every sample free ...
    assert 0.5 < clr[0, 0] < 1.0              # ... but the lower body's, which can sink into the floor
    assert np.all(np.diff(clr[:, 0]) <= 1e-9)  # (and whose root moves the body towards the wall)
    arms = clr[:, 3:5].mean(1)
    assert np.all(np.diff(arms) <= 1e-9) and arms[-1] < arms[0]         # closer -> lower
    assert clr[-1, 0] < clr[0, 0] - 0.05


def test_sobol_samples_estimate_a_fraction_better_than_uniform(rng):
    # the fraction of the unit square under a circle arc: pi/4
    errs = {True: [], False: []}
    for seed in range(20):
        for sobol in (True, False):
            u = unit_samples(2, 256, np.random.default_rng(seed), sobol)
            errs[sobol].append(abs(((u ** 2).sum(1) < 1).mean() - np.pi / 4))
    assert np.mean(errs[True]) < 0.5 * np.mean(errs[False])


def test_clr_frames_are_spread_by_travel(model):
    q = np.repeat(model.postures["stand"][None], 50, axis=0)
    q[:, 0] = np.linspace(0, 1.0, 50) ** 2            # 1 m of root travel, slow then fast
    idx = clr_frames(model, q, 0.1, 64)
    assert idx[0] == 0 and idx[-1] == 49 and 10 <= len(idx) <= 12
    assert np.allclose(np.diff(q[idx, 0]), 0.1, atol=0.06)


@pytest.mark.realdata
def test_ps_is_highest_for_postures_taken_from_the_database(model, cmu_db, rng):
    k = rng.choice(len(cmu_db.postures["A4"]), 60, replace=False)
    Q = cmu_db.postures["A4"][k]                       # database postures (arm A4's keys)
    noisy = Q.copy()
    noisy[:, 6:] += rng.normal(0, 0.3, (len(Q), 32))   # the same, 17 deg off per joint
    ps_db = posture_similarity(model, cmu_db, Q)[:, 3]
    ps_noisy = posture_similarity(model, cmu_db, model.clip(noisy))[:, 3]
    assert np.median(ps_db) > 2 * np.median(ps_noisy)
    assert (ps_db > ps_noisy).mean() > 0.8
    # each factor of PS in (0, 1]; omega = 1 for the parentless A1
    ps = posture_similarity(model, cmu_db, Q)
    assert np.all((ps >= 0) & (ps <= 1))


@pytest.mark.realdata
def test_ps_parameters_have_their_documented_effect(model, cmu_db, rng):
    Q = cmu_db.clips[cmu_db.clip_index("02_06")].q[::40]
    base = posture_similarity(model, cmu_db, Q, SimilarityConfig())
    wide = posture_similarity(model, cmu_db, Q, SimilarityConfig(sigma2=0.4))
    assert np.all(wide >= base - 1e-12) and wide.mean() > base.mean()   # a larger sigma2 forgives
    loose = posture_similarity(model, cmu_db, Q, SimilarityConfig(eps1=0.8))
    assert loose[:, 1:].mean() > base[:, 1:].mean()                     # a wider eps1 raises omega
    strict = posture_similarity(model, cmu_db, Q, SimilarityConfig(eps=0.02))
    assert strict[:, 1:].mean() < base[:, 1:].mean()                    # a tight parent condition


def test_tv_is_zero_for_torques_linear_in_time(model):
    t = np.linspace(0, 2, 30)
    tau = np.outer(1 - t / 2, np.linspace(-20, 20, 32)) + np.outer(t / 2, np.linspace(5, 40, 32))
    tv = torque_variation(model, tau, t)
    assert np.abs(tv.per_joint).max() < 1e-12 and np.abs(tv.per_component).max() < 1e-12
    # a static posture through inverse dynamics: constant torques, TV 0 too
    Q = np.repeat(model.postures["crouch"][None], 20, axis=0)
    tv2 = torque_variation(model, joint_torques(model, Q, np.linspace(0, 1, 20)), np.linspace(0, 1, 20))
    assert np.abs(tv2.per_component).max() < 1e-9
    # a bump in one joint shows in its component only
    bump = tau.copy()
    bump[15, 25] += 30.0   # lhumerus_rx's torque (joint 28 - 6 = 22 is A4's first; 25 is lradius_rx)
    tv3 = torque_variation(model, bump, t)
    comp = [c for c, idx in model.components.items() if 6 + 25 in idx][0]
    k = list(model.components).index(comp)
    assert tv3.per_component[15, k] > 0.5 and np.delete(tv3.per_component[15], k).max() < 1e-12
