"""Retargeting onto the 38-DOF model: exactness where the model keeps CMU's DOFs, accuracy on
the real clips, the cross-format check (ASF/AMC vs the Daz BVH of the same takes), other
namings through synthesized conversions, DeepMimic, root scale, floor and limits."""
from __future__ import annotations

import numpy as np
import pytest
from mocap_helpers import MAX3DS, MOTIONBUILDER, convert_amc_to_bvh

from humo.errors import MocapError
from humo.mocap.asfamc import read_amc
from humo.mocap.bvh import read_bvh
from humo.mocap.calibrate import fit_rest, with_rest
from humo.mocap.deepmimic import read_deepmimic
from humo.mocap.jointmap import load_joint_map
from humo.mocap.retarget import (direction_differences, fit_joint, lowest_points, retarget,
                                 segment_errors)
from humo.mocap.floor import FLOOR_PERCENTILE, floor_stance, supported
from humo.model.kinematics import contact_points, fk, frame_points
from humo.model.rotations import rot_x, rot_y, rot_z

TORSO_AND_LIMBS = ("lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot", "lowerback", "upperback", "thorax",
                   "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist")
LEGS_AND_SPINE = ("lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot", "lowerback", "upperback", "thorax")


def _deg(errs):
    return {k: (float(np.degrees(v.mean())), float(np.degrees(v.max()))) for k, v in errs.items()}


def test_fit_joint_recovers_reachable_rotations(model, rng):
    for b in range(1, model.n_bodies):
        slots = model.body_dof[b]
        ang = np.zeros((200, 3))
        for s in range(3):
            if slots[s] >= 0:
                ang[:, s] = rng.uniform(model.lower[slots[s]], model.upper[slots[s]], 200)
        A = model.body_axes[b]
        L = A @ (rot_z(ang[:, 2]) @ rot_y(ang[:, 1]) @ rot_x(ang[:, 0])) @ A.T
        got, Lfit = fit_joint(model, b, L)
        np.testing.assert_allclose(Lfit, L, atol=1e-7, err_msg=model.body_names[b])
        lo, hi = model.lower[np.maximum(slots, 0)], model.upper[np.maximum(slots, 0)]
        inside = (got >= lo - 1e-9) & (got <= hi + 1e-9)
        assert np.all(inside[:, slots >= 0]), model.body_names[b]


def test_amc_values_apply_directly(cmu, model):
    """humo's rest pose and joint frames are CMU's: q = AMC angles (deg -> rad) gives humo the
    same local joint rotation as CMU's C M C^-1 (in humo axes), and retargeting subject 02
    returns the AMC angles of the joints that keep all three DOFs."""
    m = read_amc(cmu / "02" / "02_01.amc")
    vals = m.extra["amc_values"]
    P = load_joint_map("cmu", model).axes
    full = [n for n in model.body_names[1:] if np.all(model.body_dof[model.body(n)] >= 0)]
    q = np.zeros((m.n_frames, 38))
    for n in full:
        q[:, model.body_dof[model.body(n)]] = np.radians(vals[n])
    T = fk(model, q)
    for n in full:
        b = model.body(n)
        Rl = np.swapaxes(T[:, model.body_parent[b], :3, :3], 1, 2) @ T[:, b, :3, :3]
        np.testing.assert_allclose(Rl, P @ m.local[:, m.skeleton.index(n)] @ P.T, atol=1e-9, err_msg=n)
    r = retarget(m, model, floor=False)
    for n in ("lfemur", "rfemur"):  # the pelvis and thigh rest as in subject 02's ASF
        np.testing.assert_allclose(r.q[:, model.body_dof[model.body(n)]], np.radians(vals[n]), atol=1e-7)
    # humo's torso directions are subject 02's symmetrised (0.04 deg off at the thorax), and
    # the arms hang from the thorax
    for n in ("lhumerus", "rhumerus"):
        np.testing.assert_allclose(r.q[:, model.body_dof[model.body(n)]], np.radians(vals[n]), atol=1e-3)
    np.testing.assert_allclose(r.q[:, model.body_dof[model.body("lowerback")]], np.radians(vals["lowerback"]),
                               atol=np.radians(1.5))
    # (thorax is not CMU's thorax angle: it also takes upperback's dropped twist and side bend)
    np.testing.assert_allclose(r.q[:, model.body_dof[model.body("ltibia")][0]], np.radians(vals["ltibia"][:, 0]), atol=1e-7)


@pytest.mark.parametrize("clip", ["02/02_01", "16/16_33", "14/14_04"])
def test_cmu_segment_accuracy(cmu, model, clip):
    m = read_amc(cmu / f"{clip}.amc")
    r = retarget(m, model)
    e = _deg(segment_errors(m, r.q, model, r.binding, r.level))
    print(f"\n{clip}: " + "  ".join(f"{k} {a:.2f}/{b:.1f}" for k, (a, b) in e.items()))
    for k in TORSO_AND_LIMBS:
        assert e[k][0] < 5.0, (k, e[k])
    # exact wherever humo keeps CMU's DOFs; upperback loses its twist and side bend
    for k in set(TORSO_AND_LIMBS) - {"upperback"}:
        assert e[k][1] < 1e-4, (k, e[k])
    assert e["root"][1] < 1e-4 and e["lowerneck"][1] < 1e-4
    assert e["lhand"][0] > 5.0  # the hand is rigid with the wrist: CMU's hand flexion is lost


def test_root_scale_floor_and_limits(cmu, model):
    m = read_amc(cmu / "02" / "02_01.amc")
    r = retarget(m, model)
    asf = m.skeleton
    leg_cmu = np.mean([np.linalg.norm(asf.tail[asf.index(f"{s}femur")]) + np.linalg.norm(asf.tail[asf.index(f"{s}tibia")])
                       for s in "lr"])
    leg_humo = np.linalg.norm(model.body_bone[model.body("lfemur")]) + np.linalg.norm(model.body_bone[model.body("ltibia")])
    assert r.binding.scale == pytest.approx(leg_humo / leg_cmu)
    flat = retarget(m, model, floor=False)
    path = flat.q[-1, :2] - flat.q[0, :2]
    src = (m.root[-1] - m.root[0]) * r.binding.scale
    np.testing.assert_allclose(path, [src[2], src[0]], atol=1e-9)  # CMU z forward, x left -> humo x, y
    # the file's floor climbs ~1 degree along the walk: levelled by turning the root rigidly
    tilt = np.degrees(np.arccos(r.level[2, 2]))
    assert 0.5 < tilt < 2.0 and any("floor levelled" in n for n in r.notes)
    np.testing.assert_allclose(r.q[:, 6:], flat.q[:, 6:], atol=1e-9)
    np.testing.assert_allclose(np.diff(r.q[:, :3], axis=0), np.diff(flat.q[:, :3], axis=0) @ r.level.T, atol=1e-9)
    # walking: each sole touches the floor within 2 cm at some frame, and never sinks 3 cm into it
    for side in ("lfoot", "rfoot"):
        z = contact_points(model, r.q, side)[..., 2].min(axis=1)
        assert z.min() < 0.02 and z.min() > -0.03
    # the counts of frames outside the joint limits are what the raw angles say
    rot = np.r_[4:38]
    expected = ((r.q[:, rot] < model.lower[rot] - 1e-9) | (r.q[:, rot] > model.upper[rot] + 1e-9)).sum(0)
    np.testing.assert_array_equal(r.outside[rot], expected)
    assert not r.clipped
    c = retarget(m, model, clip=True)
    assert np.all((c.q[:, rot] >= model.lower[rot] - 1e-12) & (c.q[:, rot] <= model.upper[rot] + 1e-12))
    assert c.frames_outside > 0 and c.at_limit.any()
    # a body held at a limit sits on one of its bounds in that frame
    for b in np.flatnonzero(c.at_limit.any(axis=0)):
        d = model.body_dof[b][model.body_dof[b] >= 0]
        on = np.any(np.isclose(c.q[:, d], model.lower[d], atol=1e-9) | np.isclose(c.q[:, d], model.upper[d], atol=1e-9), axis=1)
        assert np.all(on[c.at_limit[:, b]]), model.body_names[b]


def test_cross_format_asf_vs_daz_bvh(cmu, cmu_bvh, model):
    """The same takes, 02_01 and 02_02, from ASF/AMC and from the Daz BVH conversion, both
    retargeted; humo segment directions compared frame by frame from frame 3 on (the
    conversion blends in from its rest pose over its first 3 frames)."""
    shipped = load_joint_map("daz", model)
    auto = with_rest(shipped, "auto")
    for take in ("02_01", "02_02"):
        a = retarget(read_amc(cmu / "02" / f"{take}.amc"), model)
        b = read_bvh(cmu_bvh / f"{take}.bvh")
        assert b.n_frames == a.q.shape[0]
        cal = _deg(direction_differences(model, a.q[3:], retarget(b, model, shipped).q[3:]))
        geo = direction_differences(model, a.q[3:], retarget(b, model, auto).q[3:])
        print(f"\n{take} calibrated: " + "  ".join(f"{k} {x:.1f}/{y:.0f}" for k, (x, y) in cal.items()))
        print(f"{take} auto rest:  " + "  ".join(f"{k} {x:.1f}/{y:.0f}" for k, (x, y) in _deg(geo).items()))
        for k in LEGS_AND_SPINE:
            assert np.degrees(geo[k].mean()) < 10.0, (take, k)
        # without calibration the forearm is tilted by a constant angle: the conversion's
        # hand joint sits forward of the ASF wrist
        fa = np.degrees(geo["lradius"])
        assert 12.0 < fa.mean() < 30.0 and fa.std() < 3.0
        if take == "02_02":  # held out from the calibration (measured on 02_01)
            for k in TORSO_AND_LIMBS + ("lowerneck", "root"):
                assert cal[k][0] < 5.0, (k, cal[k])


def test_daz_rest_calibration_reproduces_the_shipped_map(cmu, cmu_bvh, model):
    shipped = load_joint_map("daz", model)
    a = retarget(read_amc(cmu / "02" / "02_01.amc"), model, floor=False)
    fits = fit_rest(a.q, read_bvh(cmu_bvh / "02_01.bvh"), model, with_rest(shipped, "auto"), frames=slice(3, None))
    for f in fits:
        O = shipped.bodies[f.body].rest
        ang = np.degrees(np.arccos(np.clip((np.trace(O.T @ f.rest) - 1) / 2, -1, 1)))
        assert ang < 0.05, (f.body, ang)


@pytest.mark.parametrize("naming,name,arms_down", [(MOTIONBUILDER, "motionbuilder", False),
                                                    (MAX3DS, "3dsmax", False), (MAX3DS, "3dsmax", True)])
def test_other_namings_through_synthesized_conversions(cmu, model, tmp_path, naming, name, arms_down):
    """02_01 written as a BVH with MotionBuilder or 3dsMax names (random channel order per
    joint; optionally resting with the arms down) retargets like the ASF/AMC take."""
    m = read_amc(cmu / "02" / "02_01.amc")
    ref = retarget(m, model)
    p = convert_amc_to_bvh(m, tmp_path / f"{name}.bvh", naming, arms_down=arms_down,
                           rng=np.random.default_rng(7), rest_frame=True)
    b = read_bvh(p)
    assert b.n_frames == m.n_frames
    r = retarget(b, model)
    assert r.joint_map == name
    d = _deg(direction_differences(model, ref.q, r.q))
    for k, (mean, mx) in d.items():
        assert mean < 0.1 and mx < 0.5, (k, mean, mx)
    np.testing.assert_allclose(r.q[:, :3], ref.q[:, :3], atol=1e-3)


def test_user_joint_map_for_another_naming(cmu, model, tmp_path):
    names = {k: f"j_{k}" for k in MOTIONBUILDER}
    m = read_amc(cmu / "16" / "16_33.amc")
    b = read_bvh(convert_amc_to_bvh(m, tmp_path / "x.bvh", names, rng=np.random.default_rng(1)), drop_rest_frame=False)
    with pytest.raises(MocapError, match="no built-in joint map fits"):
        retarget(b, model)
    text = load_joint_map("cmu", model).source
    import re

    yaml_text = open(text).read()
    yaml_text = re.sub(r"formats: \[asf\]", "formats: [bvh]", yaml_text)
    for k in sorted(MOTIONBUILDER, key=len, reverse=True):
        yaml_text = re.sub(rf"(?<![\w.]){k}(?![\w])", f"j_{k}", yaml_text)
    yaml_text = yaml_text.replace("body: j_", "body: ").replace("name: cmu", "name: mine")
    yaml_text = re.sub(r"^(\s+)j_(\w+):", r"\1\2:", yaml_text, flags=re.M)  # humo body keys
    mp = tmp_path / "mine.yaml"
    mp.write_text(yaml_text)
    jm = load_joint_map(mp, model)
    r = retarget(b, model, jm)
    ref = retarget(m, model)
    d = _deg(direction_differences(model, ref.q, r.q))
    assert max(v[0] for v in d.values()) < 0.5
    bad = mp.read_text().replace("joint: j_lfemur", "joint: j_thigh")
    mp.write_text(bad)
    with pytest.raises(MocapError, match="'j_thigh'"):
        retarget(b, model, load_joint_map(mp, model))


def test_deepmimic_walk(pybullet_motions, model):
    m = read_deepmimic(pybullet_motions / "humanoid3d_walk.txt")
    r = retarget(m, model)
    assert r.joint_map == "deepmimic"
    e = _deg(segment_errors(m, r.q, model, r.binding, r.level))
    for k in ("lfemur", "ltibia", "rfemur", "rtibia", "thorax", "lowerneck", "lhumerus", "lradius", "rhumerus", "rradius"):
        assert e[k][1] < 1e-4, (k, e[k])
    q = r.q
    assert np.all(q[:, model.dof_index("ltibia_rx")] > 0) and np.all(q[:, model.dof_index("lradius_rx")] > 0)
    # arms hang down at the sides, left hand on the left
    T = fk(model, q)
    sh = T[:, model.body("lhumerus"), :3, 3]
    hand = frame_points(model, q, "lhand")
    assert np.all(sh[:, 2] - hand[:, 2] > 0.35)
    local = np.einsum("tji,tj->ti", T[:, 0, :3, :3], hand - T[:, 0, :3, 3])
    assert np.all(local[:, 1] > 0.1)
    # the floor lies midway between the two soles' median heights in floor stance
    H, on, raised = floor_stance(model, q, m.fps)
    assert on[:, 0].sum() > 10 and on[:, 1].sum() > 10 and not raised.any()
    assert np.median(H[on[:, 0], 0]) + np.median(H[on[:, 1], 1]) == pytest.approx(0.0, abs=1e-9)
    pts, still = supported(model, q, m.fps)
    assert abs(np.percentile(pts[still, 2], FLOOR_PERCENTILE)) < 0.01
    assert abs(q[-1, 0] - q[0, 0]) > 0.5  # it walks forward (+x)


def test_a_full_turn_stays_continuous_and_inside_the_yaw_limits(pybullet_motions, model):
    r = retarget(read_deepmimic(pybullet_motions / "humanoid3d_spinkick.txt"), model)
    yaw = r.q[:, 3]
    assert np.ptp(yaw) > 2 * np.pi  # a full turn, without a wrap
    assert np.all(np.abs(np.diff(yaw)) < np.radians(15))
    assert np.all((yaw >= model.lower[3] - 1e-5) & (yaw <= model.upper[3] + 1e-5))


def test_daz_neck_follows_the_neck_and_head_when_the_head_bends(cmu_bvh, model):
    """The Daz map aims humo's lowerneck (neck and head in one body) along the chord from the
    neck's base to the head's tip, as the CMU map does; driven by the head joint alone, it
    turned with the head: 2 degrees off the chord on take 02_01 as captured, 19 degrees off
    with the head bent 42 degrees further on the neck."""
    import dataclasses
    from types import MappingProxyType

    b = read_bvh(cmu_bvh / "02_01.bvh")
    h = b.skeleton.index("head")
    local = b.local.copy()
    local[:, h] = local[:, h] @ rot_x(np.radians(42.0))  # a nod on the neck
    bent = dataclasses.replace(b, local=local)
    daz = load_joint_map("daz", model)
    bm = daz.bodies["lowerneck"]
    assert bm.aim and bm.tip is not None
    unaimed = dataclasses.replace(daz, bodies=MappingProxyType(
        {**daz.bodies, "lowerneck": dataclasses.replace(bm, to=("head",), aim=False, tip=None)}))
    for m in (b, bent):
        r = retarget(m, model, daz, clip=True)
        e = np.degrees(segment_errors(m, r.q, model, r.binding, r.level)["lowerneck"])
        assert e.max() < 0.01
    r0, r1 = retarget(b, model, daz, clip=True), retarget(bent, model, daz, clip=True)
    turned = np.degrees(direction_differences(model, r0.q, r1.q)["lowerneck"])
    # the chord turns by less than the head: the neck's part of it stays
    assert 10.0 < turned.mean() < 35.0
    u = retarget(bent, model, unaimed, clip=True)
    chord = segment_errors(bent, u.q, model, r1.binding, u.level)["lowerneck"]
    assert np.degrees(chord).mean() > 15.0


def test_a_tip_needs_a_joint_end(model, tmp_path):
    from humo.errors import ConfigError
    from humo.mocap.jointmap import BUILTIN_DIR

    text = (BUILTIN_DIR / "daz.yaml").read_text()
    assert "to: head.end, tip:" in text
    path = tmp_path / "mine.yaml"
    path.write_text(text.replace("to: head.end, tip:", "to: head, tip:"))
    with pytest.raises(ConfigError, match="needs 'to: NAME.end'"):
        load_joint_map(str(path), model)


def test_zero_length_segments_have_no_direction(cmu_bvh, model):
    """CMU's MotionBuilder conversion (115_03) puts Neck and LeftFingerBase at offset 0 from
    Spine1 and LeftHand: thorax and wrist segments of zero length, reported as 90 deg off
    before; they are left out, and every other segment is exact."""
    b = read_bvh(cmu_bvh / "115_03.bvh")
    r = retarget(b, model, clip=True)
    assert r.joint_map == "motionbuilder"
    e = _deg(segment_errors(b, r.q, model, r.binding, r.level))
    assert not {"thorax", "lwrist", "rwrist"} & set(e)
    for k in ("root", "lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot", "lowerback", "lowerneck",
              "lhumerus", "lradius", "rhumerus", "rradius"):
        assert e[k][0] < 0.01, (k, e[k])
