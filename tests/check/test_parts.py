"""The pieces of a check: the sampling bound, supports and foot skate, and the timing
derivatives, each against a direct computation."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from humo.check.sampling import subdivide
from humo.check.support import foot_skate, frame_supports
from humo.check.timing import derivatives, peak
from humo.check.validate import check_motion
from humo.model import kinematics as kin


def test_no_body_point_moves_more_than_a_step(model, rng):
    Q = np.repeat(model.postures["stand"][None], 6, axis=0)
    Q = Q + rng.normal(0.0, 0.3, Q.shape) * (np.arange(38) >= 3)
    Q[:, :3] += rng.normal(0.0, 0.2, (6, 3))
    t = np.cumsum(rng.uniform(0.1, 0.5, 6))
    for step in (0.01, 0.03):
        S = subdivide(model, Q, t, step)
        assert np.array_equal(S.q[S.on_frame], Q)         # every frame is checked as it is
        A, B, r = kin.capsules(model, S.q)
        pts = np.concatenate([A, B, kin.com(model, S.q)[:, None]], axis=1)
        moved = np.linalg.norm(np.diff(pts, axis=0), axis=-1).max(1)
        assert moved.max() <= step + 1e-12
        assert np.all(np.diff(S.arc) <= step + 1e-12) and np.all(moved <= np.diff(S.arc) + 1e-12)
        assert np.all(np.diff(S.time) > 0) and S.time[0] == t[0] and S.time[-1] == t[-1]
        assert np.array_equal(np.unique(S.piece), np.arange(6))


def test_contact_supports_and_an_hmt(planted, picking, capsys):
    """The same motion as an HMT-II (no phases): feet found on the floor, same verdict."""
    from humo.cli.main import main

    sc, m, ch = picking
    art = planted.art
    sup = frame_supports(m, sc, "HMT-II", {}, art.q)
    assert sup.source == "contact" and all(sup.groups[i] == ("lfoot", "rfoot") for i in sup.balance)
    rc = main(["check", str(planted(kind="HMT-II", drop=("phase", "s"), name="hmt2.npz")), "--json"])
    assert rc == 0 and '"support": "contact"' in capsys.readouterr().out
    # lifted 5 cm: no foot on the floor, so nothing holds the body up (a piece takes the
    # support of the frame it starts from: 39 -> 40 still stands)
    q = art.q.copy()
    q[40:42, 2] += 0.05
    r = check_motion(m, sc, ch, q, art.t, "HMT-II", {})
    assert "com" in r.violations and set(r.com.frames) == {40, 41} and r.com.worst.value == -np.inf


def test_foot_skate_of_a_planted_slide(planted, picking):
    sc, m, ch = picking
    q = planted.art.q.copy()
    base = {s.foot: s.slide for s in foot_skate(m, q, ("lfoot", "rfoot"), sc.floor_z)}
    q[:, 0] += np.linspace(0.0, 0.05, len(q))  # the whole body slides 5 cm forward
    st = foot_skate(m, q, ("lfoot", "rfoot"), sc.floor_z)
    assert [(s.foot, s.start, s.end) for s in st] == [("lfoot", 0, len(q) - 1), ("rfoot", 0, len(q) - 1)]
    for s in st:
        assert abs(s.slide - 0.05) <= base[s.foot] + 1e-9
    # a foot lifted in the middle: two stances, each measured from its own start
    q = planted.art.q.copy()
    j = m.dof_names.index("lfemur_rx")
    q[30:40, j] -= 0.3
    q[40:, 0] += 0.02
    st = [s for s in foot_skate(m, q, ("lfoot", "rfoot"), sc.floor_z) if s.foot == "lfoot"]
    assert len(st) == 2 and st[0].end < 35 < st[1].start
    assert st[1].slide <= base["lfoot"] + 0.005


def test_foot_skate_ignores_a_heel_that_lifts_but_counts_a_toe_that_slides(model):
    from humo.model import kinematics as kin

    q0 = model.postures["stand"]
    P = kin.contact_points(model, q0, "lfoot")
    toe = int(np.argmax(P[:, 0]))                  # the foremost contact point
    n = 20
    # the whole body pitched forward about the left toe: the heel rises, the toe stays
    Q = np.repeat(q0[None], n, axis=0)
    ang = np.linspace(0.0, 0.6, n)
    j = model.dof_names.index("lfoot_rx")
    for sign in (1.0, -1.0):                       # the sign of lfoot_rx that raises the heel
        Q[:, j] = q0[j] + sign * ang
        Pt = kin.contact_points(model, Q, "lfoot")
        Q[:, :3] = q0[:3] - (Pt[:, toe] - P[toe])  # keep the toe where it was
        if kin.contact_points(model, Q[-1], "lfoot")[:, 2].min() > -1e-6:
            break
    st = [s for s in foot_skate(model, Q, ("lfoot",), 0.0) if s.foot == "lfoot"]
    heel_move = np.linalg.norm(kin.contact_points(model, Q, "lfoot")[:, :, :2] - P[None, :, :2], axis=-1).max()
    assert heel_move > 0.02                         # the lifted heel moved horizontally ...
    assert len(st) == 1 and st[0].slide < 0.002     # ... but nothing slid (the balls roll 1 mm before they lift)
    Q[:, 0] += np.linspace(0.0, 0.03, n)            # now the toe slides 3 cm too
    st = [s for s in foot_skate(model, Q, ("lfoot",), 0.0) if s.foot == "lfoot"]
    assert st[0].slide == pytest.approx(0.03, abs=0.002)


def test_derivative_peaks_of_a_known_motion(model):
    t = np.sort(np.r_[0.0, np.random.default_rng(1).uniform(0, 2, 60), 2.0])
    Q = np.repeat(model.postures["stand"][None], len(t), axis=0)
    j = model.dof_names.index("rhumerus_rx")
    Q[:, j] += 0.25 * t ** 2           # speed 0.5 t, acceleration 0.5, jerk 0
    d = derivatives(Q, t)
    v, f, dof = peak(d.qd)
    assert dof == j and f == len(t) - 1 and v == pytest.approx(1.0, rel=1e-9)
    assert peak(d.qdd)[0] == pytest.approx(0.5, rel=1e-6)
    assert peak(d.qddd)[0] == pytest.approx(0.0, abs=1e-6)


def test_check_does_not_use_the_planner(picking_hmp):
    """The validator is independent: checking an artifact never imports humo.plan."""
    code = ("import sys; from humo.check.validate import check_artifact; "
            f"r = check_artifact({str(picking_hmp)!r}); "
            "assert r.ok; assert not [m for m in sys.modules if m.startswith('humo.plan')], 'humo.plan imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
