"""BVH export: round trip through humo's reader and the independent `bvh` package."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

from helpers import random_configurations
from humo.errors import MocapError
from humo.export.bvh import dfs_order, read_humo_bvh, write_bvh
from humo.kinematics import fk
from humo.model.skeleton import CMU_TO_HUMO

bvh_pkg = pytest.importorskip("bvh")


def _motion(model, rng, n=12):
    Q = random_configurations(model, rng, n)
    Q[:, 3] = rng.uniform(-2 * np.pi, 2 * np.pi, n)  # yaw beyond +-180 degrees must survive too
    return Q


def _independent_fk(text: str, unit_scale: float):
    """World joint positions (F, J, 3) in humo axes [m] from the `bvh` package's parse, composed
    with scipy rotations (intrinsic, channel order as listed): no humo code involved."""
    b = bvh_pkg.Bvh(text)
    names = b.get_joints_names()
    F = b.nframes
    pos = {}
    rot = {}
    for name in names:
        chans = b.joint_channels(name)
        vals = np.array(b.frames_joint_channels(name, chans))  # (F, k)
        rch = [c for c in chans if c.endswith("rotation")]
        R = Rotation.from_euler("".join(c[0] for c in rch), vals[:, [chans.index(c) for c in rch]], degrees=True)
        off = np.array(b.joint_offset(name))
        parent = b.joint_parent(name)
        if parent is None:
            p = off + vals[:, [chans.index(c) for c in ("Xposition", "Yposition", "Zposition")]]
            rot[name] = R
        else:
            pn = parent.name
            p = pos[pn] + rot[pn].apply(off)
            rot[name] = rot[pn] * R
        pos[name] = p
    out = np.stack([pos[n] for n in names], axis=1) / unit_scale  # (F, J, 3) BVH axes
    return names, out @ CMU_TO_HUMO.T, F, b.frame_time


def test_round_trip_humo_reader(model, rng, tmp_path):
    Q = _motion(model, rng, 40)
    path = tmp_path / "m.bvh"
    info = write_bvh(path, model, Q, fps=24)
    assert info.frames == 40 and not info.resampled and info.frame_time == pytest.approx(1 / 24)
    Q2, t = read_humo_bvh(path, model)
    assert np.max(np.abs(Q2 - Q)) < 1e-6
    np.testing.assert_allclose(t, np.arange(40) / 24, atol=1e-8)


@pytest.mark.parametrize("unit,scale", [("m", 1.0), ("cm", 100.0)])
def test_positions_match_fk_with_independent_parser(model, rng, tmp_path, unit, scale):
    Q = _motion(model, rng, 10)
    path = tmp_path / "m.bvh"
    write_bvh(path, model, Q, unit=unit)
    names, X, F, ft = _independent_fk(path.read_text(), scale)
    assert F == 10 and ft == pytest.approx(1 / 30)
    assert names == [model.body_names[b] for b in dfs_order(model)]
    ref = fk(model, Q)[:, :, :3, 3][:, dfs_order(model)]
    assert np.max(np.abs(X - ref)) < 1e-6
    Q2, _ = read_humo_bvh(path, model, unit=unit)
    assert np.max(np.abs(Q2 - Q)) < 1e-6


def test_cmu_style_layout(model, tmp_path):
    """Rest pose writes zero rotations (a CMU-style T-pose rest), y is up, names are CMU's."""
    q = np.zeros((1, 38))
    q[0, :3] = (0.3, -0.2, 1.0)  # q = 0 is CMU's rest pose
    path = tmp_path / "rest.bvh"
    write_bvh(path, model, q)
    b = bvh_pkg.Bvh(path.read_text())
    assert b.joint_channels("root") == ["Xposition", "Yposition", "Zposition", "Yrotation", "Xrotation", "Zrotation"]
    assert b.joint_channels("lfemur") == ["Zrotation", "Yrotation", "Xrotation"]
    frame = np.array(b.frames[0], dtype=float)
    assert np.allclose(frame[3:], 0.0, atol=1e-7)
    assert frame[1] == pytest.approx(q[0, 2])  # root height on the BVH's y axis
    head_end = b.search("End", "Site")  # five leaves: feet, head, hands
    assert len(head_end) == 5
    assert b.joint_offset("lfemur")[0] > 0  # the left hip lies on +x (CMU: x to the subject's left)


def _timed(model, rng, n=11):
    """(n, 38) stand to crouch on a non-uniform clock (a time warp), about 0.1 s a step."""
    Q = np.linspace(model.posture("stand"), model.posture("crouch"), n)
    return Q, np.cumsum(np.r_[0.0, rng.uniform(0.05, 0.15, n - 1)])


def _frame_time_line(path) -> str:
    return next(s for s in path.read_text().splitlines() if s.startswith("Frame Time:"))


@pytest.mark.parametrize("fps", [None, 24.0, 30.0, 60.0, 29.97])
def test_timed_motion_is_written_at_exactly_fps(model, rng, tmp_path, fps):
    """The `bvh` package reads Frame Time == 1/fps to the last bit, and ceil(T fps) + 1 frames:
    the clock covers the whole motion."""
    Q, t = _timed(model, rng)
    path = tmp_path / "w.bvh"
    info = write_bvh(path, model, Q, t, fps=fps)
    rate = 30.0 if fps is None else fps
    b = bvh_pkg.Bvh(path.read_text())
    assert b.frame_time == 1.0 / rate and info.frame_time == 1.0 / rate and info.fps == rate
    assert b.nframes == info.frames == int(np.ceil(t[-1] * rate)) + 1
    assert info.resampled and info.source_frames == len(Q)


def test_default_frame_time_reads_as_thirty_fps(model, crouch, tmp_path):
    write_bvh(tmp_path / "m.bvh", model, crouch)
    line = _frame_time_line(tmp_path / "m.bvh")
    assert float(line.split(":")[1]) == 1 / 30 and 1 / float(line.split(":")[1]) == 30.0, line


def test_resampled_frames_interpolate_and_hold_the_end(model, rng, tmp_path):
    Q, t = _timed(model, rng)
    info = write_bvh(tmp_path / "w.bvh", model, Q, t)
    Q2, t2 = read_humo_bvh(tmp_path / "w.bvh", model)
    np.testing.assert_allclose(t2, np.arange(info.frames) / 30, atol=1e-12)
    assert t2[-2] < t[-1] <= t2[-1] < t[-1] + 1 / 30  # the last frame is the first at or past the end
    expect = np.stack([np.interp(t2, t, Q[:, j]) for j in range(38)], axis=1)  # clamps: holds Q[-1]
    assert np.max(np.abs(Q2 - expect)) < 1e-6
    assert np.max(np.abs(Q2[-1] - Q[-1])) < 1e-6 and np.max(np.abs(Q2[0] - Q[0])) < 1e-6


def test_a_motion_on_the_clock_is_written_frame_for_frame(model, crouch, tmp_path):
    """t already at k/fps (float noise included): no resampling, no extra frame."""
    t = np.arange(len(crouch)) * (1 / 30) * (1 + 1e-12)
    info = write_bvh(tmp_path / "m.bvh", model, crouch, t)
    assert not info.resampled and info.frames == len(crouch)
    Q2, _ = read_humo_bvh(tmp_path / "m.bvh", model)
    assert np.max(np.abs(Q2 - crouch)) < 1e-6


def test_a_uniform_motion_at_another_rate_is_resampled_to_fps(model, crouch, tmp_path):
    """A 24 fps timing is still written at the requested 30 fps (BVH users set their scene
    from it); --fps 24 keeps its frames."""
    t = np.arange(len(crouch)) / 24
    info = write_bvh(tmp_path / "a.bvh", model, crouch, t)
    assert info.resampled and info.frame_time == 1 / 30 and info.frames == int(np.ceil(t[-1] * 30)) + 1
    info = write_bvh(tmp_path / "b.bvh", model, crouch, t, fps=24)
    assert not info.resampled and info.frames == len(crouch)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_round_trip_property(model, tmp_path_factory, seed):
    rng = np.random.default_rng(seed)
    Q = random_configurations(model, rng, 3)
    path = tmp_path_factory.mktemp("bvh") / "p.bvh"
    write_bvh(path, model, Q)
    Q2, _ = read_humo_bvh(path, model)
    assert np.max(np.abs(Q2 - Q)) < 1e-6


def test_gimbal_lock_keeps_the_pose(model, tmp_path):
    """At a humerus ry of exactly 90 degrees rx and rz are not separable: the angles read back
    may differ, the positions may not."""
    q = model.posture("stand")
    j = model.dof_index("rhumerus_ry")
    q[j] = model.upper[j]
    q[model.dof_index("rhumerus_rx")], q[model.dof_index("rhumerus_rz")] = -0.4, 0.7
    write_bvh(tmp_path / "g.bvh", model, q[None])
    q2, _ = read_humo_bvh(tmp_path / "g.bvh", model)
    assert np.max(np.abs(fk(model, q2)[..., :3, 3] - fk(model, q[None])[..., :3, 3])) < 1e-6
    assert np.all(model.within_limits(q2))


def test_reader_accepts_other_channel_orders(model, rng, tmp_path):
    """A humo-skeleton BVH re-saved with the root in Z Y X order still reads back (via
    matrices, yaw unwrapped over frames)."""
    Q = np.linspace(model.posture("stand"), model.posture("bend"), 8)
    Q[:, 3] = np.linspace(0.2, 0.9, 8)
    path = tmp_path / "a.bvh"
    write_bvh(path, model, Q)
    text = path.read_text().splitlines()
    i = next(k for k, s in enumerate(text) if "Yrotation Xrotation Zrotation" in s)
    text[i] = text[i].replace("Yrotation Xrotation Zrotation", "Zrotation Xrotation Yrotation")
    m = text.index("MOTION")
    for k in range(m + 3, len(text)):
        v = np.array(text[k].split(), dtype=float)
        R = Rotation.from_euler("YXZ", v[3:6], degrees=True)
        v[3:6] = R.as_euler("ZXY", degrees=True)
        text[k] = " ".join(f"{x:.10f}" for x in v)
    path.write_text("\n".join(text) + "\n")
    Q2, _ = read_humo_bvh(path, model)
    assert np.max(np.abs(Q2 - Q)) < 1e-6


@pytest.mark.parametrize("edit,match", [
    (lambda s: s.replace("HIERARCHY", "HIERARCHX", 1), "starts with HIERARCHY"),
    (lambda s: s.replace("JOINT ltibia", "JOINT lshin", 1), "ltibia"),
    (lambda s: s.rsplit("\n", 2)[0] + "\n1 2 3\n", "channel values, got 3"),
    (lambda s: s.replace("Frames: 3", "Frames: 2"), "header says 2 frames"),
    (lambda s: s[:s.rindex(" ")] + " abc\n", "not a number"),
    (lambda s: s.replace("CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation", 1), "unknown channel"),
])
def test_reader_errors_name_the_problem(model, tmp_path, edit, match):
    path = tmp_path / "bad.bvh"
    write_bvh(path, model, np.repeat(model.posture("stand")[None], 3, axis=0))
    path.write_text(edit(path.read_text()))
    with pytest.raises(MocapError, match=match) as e:
        read_humo_bvh(path, model)
    assert str(path) in str(e.value)


def test_a_cut_file_keeps_its_complete_frames(model, tmp_path, caplog):
    """The one parser (humo.mocap.bvh) keeps the complete frames of a cut file, with a
    warning naming the line, where the export's own parser used to refuse it."""
    path = tmp_path / "cut.bvh"
    Q = np.repeat(model.posture("stand")[None], 5, axis=0)
    Q[:, 0] = np.arange(5) * 0.1
    write_bvh(path, model, Q)
    text = path.read_text()
    last = text.rindex("\n", 0, len(text) - 1)
    path.write_text(text[:text.rindex("\n", 0, last) + 40])  # frame 4's line cut after 40 characters
    with caplog.at_level("WARNING"):
        Q2, t = read_humo_bvh(path, model)
    assert len(Q2) == 3 and "truncated at line" in caplog.text
    np.testing.assert_allclose(Q2, Q[:3], atol=1e-9)
    np.testing.assert_allclose(np.diff(t), 1 / 30)


@pytest.mark.realdata
def test_parser_reads_real_cmu_bvh(shared_dir, model, tmp_path):
    """humo's BVH parser against the `bvh` package on the real CMU conversions (Daz names,
    Z X Y joint channels): same joints, offsets, frames; a humo-skeleton read refuses them."""
    from humo.mocap.bvh import parse_bvh

    files = sorted((shared_dir / "cmu-bvh").glob("*.bvh"))[:1]
    assert files
    for path in files:
        # the first 40 frames keep the pure-Python `bvh` package fast
        lines = path.read_text().splitlines()
        m = next(k for k, s in enumerate(lines) if s.strip() == "MOTION")
        text = "\n".join(lines[:m + 1] + ["Frames: 40"] + lines[m + 2:m + 43]) + "\n"
        short = tmp_path / path.name
        short.write_text(text)
        ours = parse_bvh(short)
        names, X, F, ft = _independent_fk(text, 1.0)
        assert list(ours.names) == names and len(ours.values) == F and ours.frame_time == pytest.approx(ft)
        assert not ours.notes and not ours.broken.size
        # our parse + rotations, composed down the tree, give the independent positions
        local = ours.local_rotations()
        pos, rot = {}, {}
        for j, name in enumerate(ours.names):
            R = local[:, j]
            cols = ours.values[:, ours.columns(j)]
            p = np.broadcast_to(ours.offset[j], (F, 3)).copy()
            if ours.parent[j] < 0:
                p += cols[:, [ours.channel_names(j).index(c) for c in ("Xposition", "Yposition", "Zposition")]]
                rot[j] = R
            else:
                pj = ours.parent[j]
                p = pos[pj] + np.einsum("fij,j->fi", rot[pj], ours.offset[j])
                rot[j] = rot[pj] @ R
            pos[j] = p
        mine = np.stack([pos[j] for j in range(len(names))], axis=1) @ CMU_TO_HUMO.T
        assert np.max(np.abs(mine - X)) < 1e-6
        with pytest.raises(MocapError, match="not a humo-skeleton BVH"):
            read_humo_bvh(path, model)
