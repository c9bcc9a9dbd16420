"""The blend rule and the blender on hand-built criteria and a hand-built database."""
from types import SimpleNamespace

import numpy as np

from humo.blend.blender import BlendConfig, blend
from humo.blend.rule import INFERENCE, PERTURB_CONSTRAINED, PERTURB_OPEN, RuleConfig, classify, perturbation_weight


def test_rule_fires_as_documented():
    clr = np.array([[0.9], [0.9], [0.9], [0.3], [0.3], [0.9]])
    ps = np.array([[0.1], [0.9], [0.9], [0.1], [0.9], [0.5]])
    tv = np.array([[0.0], [0.0], [5.0], [5.0], [0.0], [2.0]])
    r = classify(clr, ps, tv, RuleConfig(t1=0.5, t2=0.3, t3=3.0))[:, 0]
    assert r.tolist() == [INFERENCE, PERTURB_OPEN, INFERENCE, PERTURB_CONSTRAINED, PERTURB_CONSTRAINED, PERTURB_OPEN]
    # T2 and T3 move the line: a stricter PS threshold or a lower TV threshold infers more
    assert classify(clr, ps, tv, RuleConfig(t2=0.6))[5, 0] == INFERENCE
    assert classify(clr, ps, tv, RuleConfig(t3=1.0))[5, 0] == INFERENCE
    assert classify(clr, ps, tv, RuleConfig(t1=0.95))[0, 0] == PERTURB_CONSTRAINED


def test_perturbation_weights_of_open_and_constrained_space():
    d = np.array([0.0, 0.1, 1.0, np.inf])
    mo = perturbation_weight(d, np.ones(4, bool), 0.02)
    mc = perturbation_weight(d, np.zeros(4, bool), 0.02)
    assert np.allclose(mo[:3], np.exp(-d[:3] ** 2 / 0.02)) and np.allclose(mc[:3], 1 - mo[:3])
    assert mo[3] == 1.0 and mc[3] == 1.0         # no posture passes the parent condition: keep q
    # a larger sigma2 keeps more of q in open space, less in constrained space
    assert perturbation_weight(d[1:2], np.ones(1, bool), 0.2)[0] > mo[1]


def _db(model, postures):
    P = np.asarray(postures, float)
    return SimpleNamespace(postures={c: P for c in model.components}, counts={c: np.ones(len(P), int) for c in model.components})


def test_inference_takes_the_database_posture_nearest_the_mocap(model):
    stand, crouch, bend = (model.postures[n] for n in ("stand", "crouch", "bend"))
    db = _db(model, [stand, crouch, bend])
    T = 6
    q = np.repeat(stand[None], T, axis=0)
    qm = np.repeat(bend[None], T, axis=0)
    rule = np.full((T, 5), PERTURB_CONSTRAINED, np.int8)
    rule[:, 1] = INFERENCE                               # the torso, A2
    res = blend(model, db, q, qm, np.linspace(0, 1, T), rule, BlendConfig(smoothing=0.0, eps=10.0))
    a2 = np.asarray(model.components["A2"])
    assert np.allclose(res.q[:, a2], bend[a2])           # the bend's torso, from the database
    assert np.all(res.chosen[:, 1] == 2)
    a1 = np.asarray(model.components["A1"])
    assert np.allclose(res.q[:, a1], stand[a1])          # perturbation at distance 0 keeps q


def test_lambda_trades_the_mocap_for_smoothness(model):
    stand, crouch = model.postures["stand"], model.postures["crouch"]
    mid = 0.5 * (stand + crouch)
    db = _db(model, [stand, crouch])
    T = 4
    q = np.repeat(stand[None], T, axis=0)
    qm = np.repeat(mid[None], T, axis=0)
    qm[1:, 6:] += 0.3 * (crouch - stand)[6:]             # the mocap leans to the crouch after frame 0
    rule = np.full((T, 5), PERTURB_CONSTRAINED, np.int8)
    rule[:, 0] = INFERENCE
    lazy = blend(model, db, q, qm, np.linspace(0, 1, T), rule, BlendConfig(smoothing=0.0, lam=0.0, eps=10.0))
    sticky = blend(model, db, q, qm, np.linspace(0, 1, T), rule, BlendConfig(smoothing=0.0, lam=5.0, eps=10.0))
    assert lazy.chosen[1:, 0].tolist() == [1, 1, 1]      # nearest the mocap: the crouch
    assert sticky.chosen[1:, 0].tolist() == [0, 0, 0]    # held to the previous frame: the stand


def test_the_parent_condition_excludes_postures(model):
    stand, bend = model.postures["stand"], model.postures["bend"]
    odd = stand.copy()
    odd[np.asarray(model.components["A2"])] += 0.3                    # a torso bent 17 deg per DOF
    odd[np.asarray(model.components["A4"])] += 0.05
    db = _db(model, [odd])                    # a left arm near ours, on a bent torso
    T = 3
    q = np.repeat(stand[None], T, axis=0)
    rule = np.full((T, 5), PERTURB_OPEN, np.int8)
    rule[:, 1] = PERTURB_CONSTRAINED          # the torso keeps ours (mu ~ 1 far from q*)
    far = blend(model, db, q, q, np.linspace(0, 1, T), rule, BlendConfig(smoothing=0.0, eps=0.05))
    assert np.all(far.chosen[:, 3] == -1) and np.allclose(far.q[:, 28:33], stand[28:33])   # torso differs
    near = blend(model, db, q, q, np.linspace(0, 1, T), rule, BlendConfig(smoothing=0.0, eps=10.0))
    assert np.all(near.chosen[:, 3] == 0) and not np.allclose(near.q[:, 28:33], stand[28:33])


def test_smoothing_removes_steps(model):
    stand, crouch = model.postures["stand"], model.postures["crouch"]
    db = _db(model, [stand, crouch])
    T = 40
    t = np.linspace(0, 2, T)
    q = np.repeat(stand[None], T, axis=0)
    qm = np.where((t < 1)[:, None], stand, crouch)
    rule = np.full((T, 5), PERTURB_CONSTRAINED, np.int8)
    rule[:, 0] = INFERENCE
    raw = blend(model, db, q, qm, t, rule, BlendConfig(smoothing=0.0, lam=0.0, eps=10.0))
    soft = blend(model, db, q, qm, t, rule, BlendConfig(smoothing=0.1, lam=0.0, eps=10.0))
    step = lambda r: np.abs(np.diff(r.q[:, 9])).max()   # ltibia_rx
    assert step(soft) < 0.4 * step(raw)
