"""ASF/AMC reader: real CMU files, the conventions proved against the same take's BVH, the
vectorised parser against the line parser, broken frames and errors."""
from __future__ import annotations

import logging

import numpy as np
import pytest
from mocap_helpers import TINY_ASF, tiny_amc

from humo.errors import MocapError
from humo.mocap import amcframes, text
from humo.mocap.asfamc import euler_in_order, read_amc, read_asf
from humo.mocap.bvh import read_bvh
from humo.model.rotations import rot_x, rot_y, rot_z, rotation_angle


def test_asf_units_root_bones_and_hierarchy(cmu):
    a = read_asf(cmu / "02" / "02.asf")
    assert a.length_scale == 0.45 and a.degrees
    assert a.unit == pytest.approx(0.0254 / 0.45)
    assert a.root_order == ("tx", "ty", "tz", "rx", "ry", "rz") and a.root_axis_order == "xyz"
    sk = a.skeleton
    assert sk.n_joints == 31 and sk.names[0] == "root"
    assert sk.names[sk.parent[sk.index("ltibia")]] == "lfemur"
    assert sk.names[sk.parent[sk.index("lhumerus")]] == "lclavicle"
    fem = a.bone("lfemur")
    assert fem.dofs == ("rx", "ry", "rz")
    np.testing.assert_allclose(np.degrees(fem.limits), [[-160, 20], [-70, 70], [-60, 70]])
    assert fem.length == pytest.approx(7.59371)
    # axis 0 0 20 XYZ -> C = Rz(20) Ry(0) Rx(0)
    np.testing.assert_allclose(a.C[sk.index("lfemur")], rot_z(np.radians(20)), atol=1e-12)
    # a child starts where its parent's bone ends
    np.testing.assert_allclose(sk.offset[sk.index("ltibia")], 7.59371 * np.array([0.34202, -0.939693, 0]), rtol=1e-5)
    # one-dof bones are hinges about their C axis
    np.testing.assert_allclose(sk.hinge[sk.index("ltibia")], a.C[sk.index("ltibia")][:, 0])
    assert np.all(sk.hinge[sk.index("lfemur")] == 0)


@pytest.mark.parametrize("clip,frames", [("02/02_01", 343), ("16/16_33", 285), ("03/03_02", 365)])
def test_amc_frame_counts_match_the_index(cmu, clip, frames):
    m = read_amc(cmu / f"{clip}.amc")
    assert m.n_frames == frames and m.fps == 120.0 and len(m.broken) == 0
    assert m.local.shape == (frames, 31, 3, 3)
    R = m.local.reshape(-1, 3, 3)
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)


def test_amc_values_and_rotation_build(cmu):
    m = read_amc(cmu / "02" / "02_01.amc")
    vals = m.extra["amc_values"]
    np.testing.assert_allclose(vals["root"][0], [10.4194, 16.7048, -30.1003, -2.48972, -9.82194, -3.00914])
    np.testing.assert_allclose(vals["lhumerus"][0], [-51.9812, 32.3861, 64.939])
    np.testing.assert_allclose(m.root[0], [10.4194, 16.7048, -30.1003])
    rx, ry, rz = np.radians([-2.48972, -9.82194, -3.00914])
    np.testing.assert_allclose(m.local[0, 0], rot_z(rz) @ rot_y(ry) @ rot_x(rx), atol=1e-12)
    asf = read_asf(cmu / "02" / "02.asf")
    j = asf.skeleton.index("lhumerus")
    C = asf.C[j]
    x, y, z = np.radians([-51.9812, 32.3861, 64.939])
    np.testing.assert_allclose(m.local[0, j], C @ rot_z(z) @ rot_y(y) @ rot_x(x) @ C.T, atol=1e-12)


def test_vectorised_parse_equals_line_parser(cmu):
    asf = read_asf(cmu / "16" / "16.asf")
    lines = text.read_lines(cmu / "16" / "16_33.amc")
    start, _ = amcframes.amc_header("x", lines, True)
    n_dof = {"root": 6, **{b.name: len(b.dofs) for b in asf.bones if b.dofs}}
    fast = amcframes.amc_fast(lines, start, n_dof)
    slow = amcframes.amc_slow("x", lines, start, n_dof)
    assert fast is not None
    for n in n_dof:
        np.testing.assert_array_equal(fast[0][n], slow[0][n])
    np.testing.assert_array_equal(fast[1], slow[1])


def _local_with_order(motion, asf, reverse_dofs=False, reverse_axis=False):
    """Local rotations rebuilt from the raw AMC values under a (possibly wrong) convention."""
    vals = motion.extra["amc_values"]
    out = motion.local.copy()
    for j, b in enumerate(asf.bones, 1):
        if b.name not in vals:
            continue
        order = b.axis_order[::-1] if reverse_axis else b.axis_order
        C = euler_in_order(b.axis, order)
        dofs = [d[1] for d in b.dofs]
        a = np.zeros((motion.n_frames, 3))
        a[:, ["xyz".index(d) for d in dofs]] = np.radians(vals[b.name])
        M = euler_in_order(a, "".join(dofs[::-1] if reverse_dofs else dofs))
        out[:, j] = C @ M @ C.T
    return out


def test_conventions_proved_against_the_bvh_of_the_same_take(cmu, cmu_bvh):
    """The Daz BVH moves each joint frame like the ASF bone it came from, up to a constant
    rest difference; so R_asf^T R_bvh must be constant over the take.  It is (a few degrees of
    conversion noise) with the Acclaim conventions, and far from it with the orders swapped."""
    import dataclasses

    amc = read_amc(cmu / "02" / "02_01.amc")
    asf = read_asf(cmu / "02" / "02.asf")
    b = read_bvh(cmu_bvh / "02_01.bvh")
    assert b.n_frames == amc.n_frames  # the rest frame was dropped
    Rb = b.world_rotations()[3:]  # the conversion blends in from its rest pose over 3 frames
    pairs = {"lfemur": "lThigh", "rfemur": "rThigh", "ltibia": "lShin", "lhumerus": "lShldr",
             "rhumerus": "rShldr", "lradius": "lForeArm", "thorax": "chest"}

    def spread(motion):
        Ra = motion.world_rotations()[3:]
        out = {}
        for a_name, b_name in pairs.items():
            D = np.swapaxes(Ra[:, asf.skeleton.index(a_name)], 1, 2) @ Rb[:, b.skeleton.index(b_name)]
            U, _, Vt = np.linalg.svd(D.sum(0))
            out[a_name] = np.degrees(rotation_angle(D, (U @ Vt)[None])).mean()
        return out

    right = spread(amc)
    assert max(right.values()) < 4.0, right
    for kw in ({"reverse_dofs": True}, {"reverse_axis": True}):
        wrong = spread(dataclasses.replace(amc, local=_local_with_order(amc, asf, **kw)))
        assert max(wrong.values()) > 3 * max(right.values()), (kw, wrong)


def test_broken_frames_are_reported_and_filled(tmp_path, caplog):
    (tmp_path / "t.asf").write_text(TINY_ASF)
    text = tiny_amc(5).splitlines()
    i = text.index("3") + 2           # frame 3's lfemur line
    text[i] = "lfemur -1.#IND 2.5 -1.0"
    j = text.index("5") + 3           # frame 5's ltibia line: dropped
    del text[j]
    (tmp_path / "t_01.amc").write_text("\n".join(text) + "\n")
    with caplog.at_level(logging.WARNING):
        m = read_amc(tmp_path / "t_01.amc")
    np.testing.assert_array_equal(m.broken, [2, 4])
    assert "2 broken frame(s)" in caplog.text and "3, 5" in caplog.text
    np.testing.assert_array_equal(m.local[2], m.local[1])
    np.testing.assert_array_equal(m.local[4], m.local[3])
    assert m.notes and "broken" in m.notes[0]


@pytest.mark.parametrize("mutate,message,line", [
    (lambda t: t.replace("ltibia 22.0", "ltibia 22.0 1.0"), "takes 1 values, got 2", 11),
    (lambda t: t.replace("ltibia 22.0", "lknee 22.0"), "unknown bone 'lknee'", 11),
    (lambda t: t.replace("ltibia 22.0", "ltibia twenty"), "not a number", 11),
    (lambda t: t.replace("\n2\n", "\n4\n"), "frame count mismatch: expected frame 2, found 4", 8),
    (lambda t: t.replace(":DEGREES", "hello"), "expected a frame number", 2),
])
def test_amc_errors_name_file_and_line(tmp_path, mutate, message, line):
    (tmp_path / "t.asf").write_text(TINY_ASF)
    p = tmp_path / "t_01.amc"
    p.write_text(mutate(tiny_amc(3)))
    with pytest.raises(MocapError) as e:
        read_amc(p)
    assert f"{p}:{line}: " in str(e.value) and message in str(e.value)


def test_missing_asf(tmp_path):
    p = tmp_path / "05_01.amc"
    p.write_text(tiny_amc(2))
    with pytest.raises(MocapError, match="missing ASF"):
        read_amc(p)


@pytest.mark.parametrize("mutate,message", [
    (lambda t: t.replace("length 7.2", "length abc"), "not a number"),
    (lambda t: t.replace("    ltibia lfoot\n", "    ltibia lfoot lheel\n"), "unknown bone 'lheel'"),
    (lambda t: t.replace("dof rx\n", "dof rx tx\n"), "not supported"),
    (lambda t: t.replace("axis 0 0 20 XYZ\n    dof rx\n", "axis 0 0 20 XXZ\n    dof rx\n"), "permutation of XYZ"),
    (lambda t: t.replace("    limits (-10.0 170.0)\n", ""), None),  # no limits: open
    (lambda t: t.replace("  end\n:hierarchy", ":hierarchy"), "has no 'end'"),
])
def test_asf_errors(tmp_path, mutate, message):
    p = tmp_path / "t.asf"
    p.write_text(mutate(TINY_ASF))
    if message is None:
        a = read_asf(p)
        assert np.all(np.isinf(a.bone("ltibia").limits))
        return
    with pytest.raises(MocapError) as e:
        read_asf(p)
    assert str(e.value).startswith(f"{p}") and message in str(e.value)


def test_radians_unit(tmp_path):
    (tmp_path / "t.asf").write_text(TINY_ASF.replace("angle deg", "angle rad").replace("axis 0 0 20 XYZ", "axis 0 0 0.2 XYZ"))
    (tmp_path / "t_01.amc").write_text(tiny_amc(2).replace(":DEGREES\n", ""))
    m = read_amc(tmp_path / "t_01.amc")
    j = m.skeleton.index("ltibia")
    C = rot_z(0.2)
    np.testing.assert_allclose(m.local[0, j], C @ rot_x(21.0) @ C.T, atol=1e-12)
