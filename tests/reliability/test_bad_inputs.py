"""The bad-input suite (issue 16): hostile scenes, meshes, YAML, options.

Every case asserts the three things a user relies on: one line ``error: ...`` naming the file
and the problem, exit 2 (bad input), and no output created or changed; and that it is refused
quickly (before the work, not after memory ran out).
"""
from __future__ import annotations

import struct
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import refused
from humo.cli.main import main

REPO = Path(__file__).resolve().parents[2]
BASE = """\
name: bad
obstacles:
{obstacle}
start: {{posture: stand}}
goal: {{posture: stand, root: {{x: 0.1}}}}
"""


def _obstacle(kind: str, params: str = "", extra: str = "") -> str:
    text = f"  - name: thing\n    type: {kind}\n"
    if params:
        text += f"    params: {{{params}}}\n"
    text += "    pose: {translation: [1.5, 0.0, 0.0]}\n" + extra
    return text.rstrip("\n")


def _refused(capsys, tmp_path, argv, *words, code=2, seconds=20.0):
    """``argv`` refused (see ``helpers.refused``), writing to ``out/result.npz`` under tmp_path."""
    out = tmp_path / "out" / "result.npz"
    out.parent.mkdir(exist_ok=True)
    return refused(capsys, tmp_path, argv, out, *words, code=code, seconds=seconds)


def _scene(tmp_path, obstacle: str) -> Path:
    p = tmp_path / "scene.yaml"
    p.write_text(BASE.format(obstacle=obstacle))
    return p


# -- scene bounds ----------------------------------------------------------------------------
LENGTHS = [
    ("rounded_box", "size: [0.4, 0.4, 0.4], radius: -0.02", "params.radius"),
    ("rounded_box", "size: [0.4, 0.4, 0.4], radius: 0.0", "params.radius"),
    ("table", "length: 1.0, width: 1.0, height: 0.7, edge_radius: -0.01", "params.edge_radius"),
    ("grate", "width: 1.0, height: 1.2, bar_radius: -0.012", "params.bar_radius"),
    ("grate", "width: 1.0, height: 1.2, spacing: 0.0", "params.spacing"),
    ("chair", "leg_radius: -0.018", "params.leg_radius"),
    ("shelf", "width: 0.9, depth: 0.3, height: 1.8, board: -0.02", "params.board"),
    ("lamp", "pole_radius: 0.0", "params.pole_radius"),
    ("car", "wall: -0.06", "params.wall"),
    ("cylinder", "radius: -0.1, height: 0.5", "params.radius"),
    ("capsule", "radius: 0.1, height: -0.5", "params.height"),
    ("sphere", "radius: 0.0", "params.radius"),
]


@pytest.mark.parametrize("kind, params, key", LENGTHS, ids=[f"{k}-{p.split(',')[-1].strip()}" for k, p, _ in LENGTHS])
def test_length_parameters_must_be_positive(capsys, tmp_path, kind, params, key):
    p = _scene(tmp_path, _obstacle(kind, params))
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), f"obstacles[0].{key}: expected a number in [0.0001, 100.0]")


def test_negative_sizes_of_a_box(capsys, tmp_path):
    p = _scene(tmp_path, _obstacle("box", "size: [0.4, -0.4, 0.4]"))
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "params.size: expected three sizes in [0.0001, 100]")


def test_a_car_door_position_may_be_negative(tmp_path, model):
    from humo import scene

    # door_front is a coordinate, not a length: the benchmark car has it at -0.15
    sc = scene.load(_scene(tmp_path, _obstacle("car", "detail: 2, flat: 1, door_front: -0.2")), model)
    assert sc.obstacles[0].watertight


@pytest.mark.parametrize("extra, words", [
    ("    scale: [1.0e+9, 1.0e+9, 1.0e+9]\n", ("obstacles[0].scale", "every scale factor must lie in [1e-06, 1e+06]")),
    ("    scale: [1.0, -1.0, 1.0]\n", ("obstacles[0].scale", "every scale factor")),
    ("    scale: 1.0e+5\n", ("obstacles[0]", "reaches 5e+04 m from the origin", "within 10000 m")),
])
def test_vector_and_large_scales(capsys, tmp_path, extra, words):
    p = _scene(tmp_path, _obstacle("box", "size: [1.0, 1.0, 1.0]", extra))
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), *words)


def test_a_number_yaml_reads_as_text_is_named(capsys, tmp_path):
    p = _scene(tmp_path, _obstacle("box", "size: [1.0, 1.0, 1.0]", "    scale: [1e9, 1.0, 1.0]\n"))
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "obstacles[0].scale[0]: expected a number, got the string '1e9'",
             "write 1.0e+09")


def test_huge_translation(capsys, tmp_path):
    p = _scene(tmp_path, "  - name: thing\n    type: box\n    params: {size: [1.0, 1.0, 1.0]}\n"
                         "    pose: {translation: [1.0e+300, 0.0, 0.0]}")
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "obstacles[0].pose.translation: expected coordinates within +-10000 m")


@pytest.mark.parametrize("kind, params, about", [
    ("rounded_box", "size: [0.4, 0.4, 0.4], radius: 0.05, detail: 512", "about 12,607,500 triangles"),
    ("grate", "width: 1.6, height: 1.3, spacing: 0.0001, sections: 512", "about 32,770,072 triangles"),
    ("sphere", "radius: 0.2, subdivisions: 512", "more than 10^15 triangles"),
    ("car", "detail: 512, flat: 512", "triangles"),
])
def test_triangle_counts_are_capped_before_building(capsys, tmp_path, kind, params, about):
    p = _scene(tmp_path, _obstacle(kind, params))
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "obstacles[0].params", about, "at most 2,000,000",
             seconds=15.0)  # refused from the estimate; building would take minutes and GBs


def test_the_triangle_cap_counts_the_whole_scene(capsys, tmp_path):
    one = "size: [0.4, 0.4, 0.4], radius: 0.05, detail: 150, flat: 1"  # 12 * 301^2 = 1,087,212 triangles
    obstacles = _obstacle("rounded_box", one) + "\n" + _obstacle("rounded_box", one).replace("thing", "other")
    p = _scene(tmp_path, obstacles)
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "obstacles[1].params", "about 1,087,212 triangles, more than the 912,788 the scene has left",
             seconds=120.0)  # it builds the first 1.09M triangles (8 s alone); unbounded it would eat GBs


# -- scene files that are not YAML -----------------------------------------------------------
def test_latin1_scene(capsys, tmp_path):
    p = tmp_path / "scene.yaml"
    p.write_bytes(BASE.format(obstacle=_obstacle("box", "size: [0.4, 0.4, 0.4]")).replace("bad", "caf\xe9").encode("latin-1"))
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "line 1: not UTF-8 text (byte 0xe9")


def test_binary_scene(capsys, tmp_path):
    p = tmp_path / "scene.yaml"
    p.write_bytes(np.random.default_rng(1).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "not UTF-8 text")


def test_binary_model_file(capsys, tmp_path):
    p = _scene(tmp_path, _obstacle("box", "size: [0.4, 0.4, 0.4]"))
    m = tmp_path / "model.yaml"
    m.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 8)
    _refused(capsys, tmp_path, ["plan", str(p), "--model", str(m)], str(m), "not UTF-8 text")


@pytest.mark.parametrize("text", ["a: " + "[" * 500 + "]" * 500 + "\n",
                                  "".join("  " * i + f"k{i}:\n" for i in range(500))], ids=["flow", "block"])
def test_deeply_nested_yaml(capsys, tmp_path, text):
    p = tmp_path / "scene.yaml"
    p.write_text(text)
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "nested deeper than 50 levels")


def test_a_5_mb_scene(capsys, tmp_path):
    p = tmp_path / "scene.yaml"
    p.write_text(BASE.format(obstacle=_obstacle("box", "size: [0.4, 0.4, 0.4]")) + "# padding\n" * 500_000)
    assert p.stat().st_size > 5_000_000
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "larger than 1 MB", seconds=5.0)


def test_a_200_mb_scene(capsys, tmp_path):
    p = tmp_path / "scene.yaml"
    with open(p, "wb") as fh:  # sparse: the test writes nothing close to 200 MB
        fh.write(b"name: x\n")
        fh.truncate(200 * 2**20)
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "larger than 1 MB", seconds=5.0)


# -- mesh files ------------------------------------------------------------------------------
def _mesh_scene(tmp_path, name: str, data: bytes) -> Path:
    (tmp_path / "meshes").mkdir(exist_ok=True)
    (tmp_path / "meshes" / name).write_bytes(data)
    return _scene(tmp_path, f"  - name: thing\n    type: mesh\n    file: meshes/{name}\n"
                            "    pose: {translation: [1.5, 0.0, 0.0]}")


GARBAGE = np.random.default_rng(7).integers(0, 256, 3000, dtype=np.uint8).tobytes()
TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


@pytest.mark.parametrize("name, data, words", [
    ("g.stl", GARBAGE, ("a binary STL of 3,000 bytes would hold 58.3 triangles, but its header says",
                        "not ASCII STL")),
    ("g.obj", GARBAGE, ("is not a OBJ file: it is not UTF-8 text",)),
    ("huge.stl", b"\0" * 80 + struct.pack("<I", 2**31) + b"\0" * 500,
     ("its header says 2,147,483,648",)),
    ("exact.stl", b"\0" * 80 + struct.pack("<I", 2**22) + b"\0" * 0, ("its header says 4,194,304",)),
    ("empty.stl", b"", ("0 bytes, shorter than a binary STL header",)),
    ("nan.obj", TETRA.replace("v 0 0 1", "v nan 0 1").encode(),
     ("has 1 non-finite vertices (the first is vertex 4: [nan, 0.0, 1.0])",)),
    ("inf.obj", TETRA.replace("v 1 0 0", "v 1 inf 0").encode(), ("non-finite vertices (the first is vertex 2",)),
])
def test_bad_mesh_files(capsys, tmp_path, name, data, words):
    p = _mesh_scene(tmp_path, name, data)
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), f"obstacles[0].file: mesh 'meshes/{name}'", *words)


def test_a_good_obj_still_loads(tmp_path, model):
    from humo import scene

    sc = scene.load(_mesh_scene(tmp_path, "t.obj", TETRA.encode()), model)
    assert len(sc.obstacles[0].mesh.faces) == 4 and sc.obstacles[0].watertight


def test_a_binary_stl_over_the_triangle_cap(capsys, tmp_path):
    n = 2_000_001  # header and size agree: 100 MB were it real; refused from the header
    p = _mesh_scene(tmp_path, "big.stl", b"")
    with open(tmp_path / "meshes" / "big.stl", "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", n))
        fh.truncate(84 + 50 * n)
    _refused(capsys, tmp_path, ["plan", str(p)], str(p), "holds 2,000,001 triangles, more than the 2,000,000",
             seconds=3.0)


# -- other commands ----------------------------------------------------------------------------
@pytest.fixture
def hmp(tmp_path, model):
    from humo.io import artifacts

    p = tmp_path / "hmp.npz"
    q = np.repeat(model.postures["stand"][None], 3, axis=0)
    artifacts.save(p, artifacts.Artifact("HMP", q, np.arange(3) / 30, {}, {"s": np.linspace(0, 1, 3),
                                                                           "phase": np.ones(3, int)}))
    return p


@pytest.mark.parametrize("args, words", [
    (["--size", "8192x8192"], ("--size 8192x8192 with --aa 2: 268,435,456 rays per frame, more than the 8,388,608",
                               "the largest square is 1448x1448")),
    (["--size", "4096x4096", "--aa", "1"], ("16,777,216 rays per frame", "the largest square is 2896x2896")),
    (["--size", "2048x2048", "--aa", "4"], ("with --aa 4", "67,108,864 rays")),
    (["--size", "2048x2048", "--aa", "1", "--frames", "40"], ("for 40 frames: 167,772,160 pixels in all",)),
])
def test_render_size_is_capped_before_rendering(capsys, tmp_path, hmp, args, words):
    out = tmp_path / "sheet.png"
    t0 = time.perf_counter()
    assert main(["render", str(hmp), "--no-scene", *args, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --size") and err.count("\n") == 1, err
    for w in words:
        assert w in err, err
    assert time.perf_counter() - t0 < 2.0 and not out.exists()


def test_mocap_index_checks_its_output_first(capsys, tmp_path):
    empty = tmp_path / "clips"
    empty.mkdir()
    f = tmp_path / "file"
    f.write_text("x")
    # without the check this would fail later on the empty folder, naming no output
    assert main(["mocap", "index", str(empty), "-o", str(f / "db.npz")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and f"{f} is not a folder" in err, err
    assert main(["mocap", "index", str(empty), "-o", str(empty)]) == 2
    assert "error: " in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["clips", "file"]


@pytest.mark.skipif(__import__("os").geteuid() == 0, reason="root writes into read-only folders")
def test_mocap_index_into_a_read_only_folder(capsys, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    assert main(["mocap", "index", str(tmp_path), "-o", str(ro / "db.npz")]) == 2
    err = capsys.readouterr().err
    assert "not writable" in err and err.count("\n") == 1
