"""The bad-input suite for the stages after ``plan`` (issue 16): map, criteria, blend, replan,
run, check, export and render given the wrong artifact kind, a MAP or CRITERIA of another
HMP, a mocap folder with no matching clip, a corrupt or foreign ``.npz``, or a missing file.

Every case asserts one line ``error: ...`` naming the file and the problem, exit 2 (1 where
the input is valid but has no answer), no traceback or numpy warning, and that no output
appeared and an existing output kept its bytes.  Most cases use small hand-made artifacts
(the checks run before any scene, model or mocap is loaded); the no-match cases plan
scenes/picking.yaml and read two CMU clips (skipped without ../shared).
"""
from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from helpers import SENTINEL, refused
from humo.cli.main import main
from humo.io import artifacts
from humo.io.artifacts import Artifact

REPO = Path(__file__).resolve().parents[2]


def _files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def _refused(capsys, root: Path, argv, out: Path | None, *words, code=2, seconds=20.0):
    return refused(capsys, root, argv, out, *words, code=code, seconds=seconds)


# -- small hand-made artifacts of every kind, each recording what it was made from -----------
def _make(model, root: Path) -> dict[str, Path]:
    T = 6
    q = np.repeat(model.postures["stand"][None], T, axis=0)
    q[:, 0] += np.linspace(0.0, 0.3, T)
    t = np.arange(T) / 30.0
    s = np.linspace(0.0, 1.0, T)
    one = np.ones(T, int)
    c5 = np.full((T, 5), 0.5)
    paths: dict[str, Path] = {}

    def put(name, art):
        paths[name] = artifacts.save(root / f"{name}.npz", art)
        return art

    scene = {"scene": str(REPO / "scenes" / "picking.yaml")}

    def made(*parents):
        return {**scene, "made_from": {p.kind: artifacts.digest(p) for p in parents}}

    hmp = put("hmp", Artifact("HMP", q, None, {**scene, "seed": 1}, {"s": s, "phase": one}))
    # another HMP with the same frames but another phase split: a frame comparison cannot
    # tell them apart, the recorded digest can
    other = put("hmp_other", Artifact("HMP", q, None, {**scene, "seed": 2}, {"s": s, "phase": np.r_[0, 0, 1, 1, 1, 1]}))

    def a_map(parent, name):
        return put(name, Artifact("MAP", parent.q, t, made(parent), {
            "qm": parent.q, "s": s, "phase": parent.arrays["phase"], "node_phase": np.ones(3), "node_s": np.ones(3),
            "node_frame": np.ones(3), "node_rms": np.ones(3)}))

    def a_crit(parent, name):
        return put(name, Artifact("CRITERIA", parent.q, parent.t, made(parent), {
            "clr": c5, "ps": c5, "tv": c5, "tv_joint": np.zeros((T, 32)), "tau": np.zeros((T, 32))}))

    mp = a_map(hmp, "map")
    a_map(other, "map_other")
    a_crit(mp, "criteria")
    a_crit(artifacts.load(paths["map_other"]), "criteria_other")
    hmt1 = put("hmt1", Artifact("HMT-I", q, t, made(hmp, mp), {
        "rule": np.zeros((T, 5), np.int8), "mu": c5, "chosen": np.zeros((T, 5), int), "qm": q, "hmp": q,
        "s": s, "phase": one}))
    a_crit(hmt1, "criteria_hmt1")
    put("hmt2", Artifact("HMT-II", q, t, made(hmt1), {"phase": one, "com_margin": np.ones(T),
                                                     "zmp_margin": np.ones(T)}))
    put("mocapdb", Artifact("MOCAPDB", q, None, {}, {}))
    # a MAP written before humo recorded made_from: only its frames can be compared
    put("map_legacy", Artifact("MAP", q + 0.01, t, {}, dict(artifacts.load(paths["map"]).arrays)))
    return paths


@pytest.fixture
def arts(model, tmp_path):
    d = tmp_path / "in"
    d.mkdir()
    return _make(model, d)


def test_digest_is_the_same_in_memory_and_from_the_file(arts):
    for name, p in arts.items():
        a = artifacts.load(p)
        b = artifacts.load(artifacts.save(p.with_name("copy.npz"), a))
        assert artifacts.digest(a) == artifacts.digest(b), name
    hmp, other = artifacts.load(arts["hmp"]), artifacts.load(arts["hmp_other"])
    assert np.array_equal(hmp.q, other.q) and artifacts.digest(hmp) != artifacts.digest(other)


def test_made_from_accepts_the_right_parents(arts):
    from humo.pipeline import check_made_from

    hmp, mp, crit = (artifacts.load(arts[k]) for k in ("hmp", "map", "criteria"))
    check_made_from(mp, arts["map"], hmp, arts["hmp"])
    check_made_from(crit, arts["criteria"], mp, arts["map"])


# -- the wrong artifact kind for the stage ---------------------------------------------------
WRONG_KIND = [
    # (argv with {name} for an artifact, output name or None, words after the file)
    (["map", "{hmt1}", "--mocap", "deepmimic"], "o.npz", "{hmt1}", "is a HMT-I artifact, expected HMP"),
    (["map", "{map}", "--mocap", "deepmimic"], "o.npz", "{map}", "is a MAP artifact, expected HMP"),
    (["map", "{hmp}", "--mocap", "{hmt1}"], "o.npz", "{hmt1}", "is a HMT-I artifact, expected MOCAPDB"),
    (["criteria", "{hmp}"], "o.npz", "{hmp}", "is a HMP artifact, expected MAP or HMT-I or HMT-II"),
    (["criteria", "{criteria}"], "o.npz", "{criteria}", "is a CRITERIA artifact, expected MAP"),
    (["blend", "{map}", "--mocap", "deepmimic"], "o.npz", "{map}", "is a MAP artifact, expected HMP"),
    (["blend", "{hmp}", "--mocap", "deepmimic", "--map", "{hmp}"], "o.npz", "{hmp}", "is a HMP artifact, expected MAP"),
    (["blend", "{hmp}", "--mocap", "deepmimic", "--map", "{criteria}"], "o.npz", "{criteria}", "expected MAP"),
    (["blend", "{hmp}", "--mocap", "deepmimic", "--map", "{map}", "--criteria", "{map}"], "o.npz", "{map}",
     "is a MAP artifact, expected CRITERIA"),
    (["replan", "{hmp}"], "o.npz", "{hmp}", "is a HMP artifact, expected HMT-I"),
    (["replan", "{hmt2}"], "o.npz", "{hmt2}", "is a HMT-II artifact, expected HMT-I"),
    (["check", "{map}"], None, "{map}", "is a MAP artifact, expected HMP or HMT-I or HMT-II"),
    (["check", "{criteria}"], None, "{criteria}", "is a CRITERIA artifact"),
    (["check", "{mocapdb}"], None, "{mocapdb}", "is a MOCAPDB artifact"),
    (["export", "{mocapdb}"], "o.bvh", "{mocapdb}", "is a MOCAPDB artifact, expected HMP or MAP"),
    (["render", "{mocapdb}", "--no-scene"], "o.png", "{mocapdb}", "is a MOCAPDB artifact"),
    (["plan", "{hmp}"], "o.npz", "{hmp}", "not UTF-8 text", "is this a YAML file?"),
    (["run", "{hmp}", "--mocap", "deepmimic"], "outdir", "{hmp}", "not UTF-8 text"),
]


def _fill(x, arts):
    return x.format(**{k: str(v) for k, v in arts.items()}) if isinstance(x, str) else x


@pytest.mark.parametrize("case", WRONG_KIND, ids=[" ".join(c[0]).replace("{", "").replace("}", "") for c in WRONG_KIND])
def test_wrong_artifact_kind(capsys, tmp_path, arts, case):
    argv, out, *words = case
    target = None if out is None else tmp_path / "out" / out
    if out == "outdir":  # run writes a folder: an existing one keeps its files
        target = tmp_path / "out" / "outdir" / "hmp.npz"
        argv = [*argv, "-o", str(target.parent)]
        _refused(capsys, tmp_path, [_fill(a, arts) for a in argv], None, *[_fill(w, arts) for w in words])
        target.parent.mkdir(parents=True)
        target.write_bytes(SENTINEL)
        _refused(capsys, tmp_path, [_fill(a, arts) for a in argv], None, *[_fill(w, arts) for w in words])
        assert target.read_bytes() == SENTINEL
        return
    _refused(capsys, tmp_path, [_fill(a, arts) for a in argv], target, *[_fill(w, arts) for w in words])


# -- a MAP or CRITERIA that belongs to another HMP -------------------------------------------
@pytest.mark.parametrize("m, c, words", [
    ("map_other", None, ("{map_other}: this MAP was made from another HMP, not from {hmp}", "make it again")),
    ("map", "criteria_other", ("{criteria_other}: this CRITERIA was made from another MAP, not from {map}",)),
    ("map", "criteria_hmt1", ("{criteria_hmt1}: this CRITERIA was made from an HMT-I, not from the MAP {map}",)),
    ("map_legacy", None, ("{map_legacy}: this MAP was not made from {hmp} (its frames differ)",)),
], ids=["map-of-another-hmp", "criteria-of-another-map", "criteria-of-an-hmt1", "legacy-map-without-record"])
def test_map_or_criteria_of_another_hmp(capsys, tmp_path, arts, m, c, words):
    argv = ["blend", arts["hmp"], "--mocap", "deepmimic", "--map", arts[m]]
    if c:
        argv += ["--criteria", arts[c]]
    # refused before the scene, the model or the mocap is read: in well under a second
    _refused(capsys, tmp_path, argv, tmp_path / "out" / "hmt1.npz", *[_fill(w, arts) for w in words], seconds=10.0)


# -- a corrupt or foreign .npz ---------------------------------------------------------------
#: command -> (argv with X for the bad file, the kind it expects there, output name)
COMMANDS = {
    "map": (["map", "X", "--mocap", "deepmimic"], "HMP", "o.npz"),
    "criteria": (["criteria", "X"], "MAP", "o.npz"),
    "blend": (["blend", "X", "--mocap", "deepmimic"], "HMP", "o.npz"),
    "blend --map": (["blend", "{hmp}", "--mocap", "deepmimic", "--map", "X"], "MAP", "o.npz"),
    "blend --criteria": (["blend", "{hmp}", "--mocap", "deepmimic", "--map", "{map}", "--criteria", "X"], "CRITERIA",
                         "o.npz"),
    "replan": (["replan", "X"], "HMT-I", "o.npz"),
    "check": (["check", "X"], "HMT-II", None),
    "export": (["export", "X"], "HMT-I", "o.bvh"),
}
KIND_FILE = {"HMP": "hmp", "MAP": "map", "CRITERIA": "criteria", "HMT-I": "hmt1", "HMT-II": "hmt2"}


def _npz(path: Path, **arrays) -> None:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _corrupt(how: str, good: Path, bad: Path) -> tuple[str, ...]:
    """Write a bad file ``bad`` (from the valid artifact ``good`` where it needs one); returns
    the words its error must hold."""
    data = good.read_bytes()
    art = artifacts.load(good)
    head = dict(kind=np.array(art.kind), schema_version=np.array(1), meta=np.array("{}"))
    if how == "foreign-npz":
        _npz(bad, a=np.zeros(3), b=np.ones((2, 2)))
        return ("missing key 'kind'", "is this a humo artifact?")
    if how == "zip-not-npz":
        with zipfile.ZipFile(bad, "w") as z:
            z.writestr("readme.txt", "hello")
        return ("a zip archive, not a numpy .npz artifact", "readme.txt")
    if how == "truncated":
        bad.write_bytes(data[: len(data) * 3 // 5])
        return ("not a zip archive",)
    if how == "empty":
        bad.write_bytes(b"")
        return ("not a zip archive",)
    if how == "flipped-bytes":
        with zipfile.ZipFile(good) as z:
            info = z.getinfo("q.npy")
        start = info.header_offset + 30 + len(info.filename) + len(info.extra) + 128  # past the .npy header
        bad.write_bytes(data[:start] + b"\xff" * 16 + data[start + 16:])
        return ("Bad CRC-32 for file 'q.npy'",)
    if how == "garbage-member":
        with zipfile.ZipFile(bad, "w") as z:
            z.writestr("kind.npy", b"\x93NUMPY garbage")
            z.writestr("q.npy", np.random.default_rng(3).bytes(500))
        return ("not a readable .npz artifact",)
    if how == "pickled-q":
        _npz(bad, **head, q=np.array([None] * 3, dtype=object))
        return ("Object arrays cannot be loaded",)
    if how == "wrong-q-shape":
        _npz(bad, **head, q=np.zeros((3, 7)))
        return ("q must be a float array of shape (T, 38), got float64 (3, 7)",)
    if how == "nan-q":
        q = art.q.copy()
        q[1, 4] = np.nan
        _npz(bad, **head, q=q)
        return ("q holds NaN or inf",)
    if how == "no-frames":
        _npz(bad, **head, q=np.zeros((0, 38)), t=np.zeros(0))
        return ("holds no",)
    if how == "bad-meta":
        _npz(bad, **{**head, "meta": np.array("{not json")}, q=art.q)
        return ("meta is not valid JSON",)
    if how == "newer-schema":
        _npz(bad, **{**head, "schema_version": np.array(99)}, q=art.q)
        return ("schema version 99 is newer than this humo reads",)
    raise AssertionError(how)


HOW = ["foreign-npz", "zip-not-npz", "truncated", "empty", "flipped-bytes", "garbage-member", "pickled-q",
       "wrong-q-shape", "nan-q", "no-frames", "bad-meta", "newer-schema"]


@pytest.mark.parametrize("how", HOW)
@pytest.mark.parametrize("command", list(COMMANDS))
def test_corrupt_or_foreign_npz(capsys, tmp_path, arts, command, how):
    argv, kind, out = COMMANDS[command]
    bad = tmp_path / "in" / "bad.npz"
    words = _corrupt(how, arts[KIND_FILE[kind]], bad)
    argv = [str(bad) if a == "X" else _fill(a, arts) for a in argv]
    _refused(capsys, tmp_path, argv, None if out is None else tmp_path / "out" / out, f"error: {bad}: ", *words,
             seconds=10.0)


def test_an_artifact_missing_an_array_of_its_kind(capsys, tmp_path, arts):
    mp = artifacts.load(arts["map"])
    p = artifacts.save(tmp_path / "in" / "noqm.npz",
                       Artifact("MAP", mp.q, mp.t, mp.meta, {k: v for k, v in mp.arrays.items() if k != "qm"}))
    for argv in (["criteria", p], ["blend", arts["hmp"], "--mocap", "deepmimic", "--map", p]):
        _refused(capsys, tmp_path, argv, tmp_path / "out" / "o.npz", f"{p}: MAP artifact lacks the array 'qm'")


# -- a missing input file, for every stage ---------------------------------------------------
MISSING = [
    (["plan", "M.yaml"], "o.npz", "no such file"),
    (["plan", "{scene}", "--model", "M.yaml"], "o.npz", "no such file"),
    (["map", "M.npz", "--mocap", "deepmimic"], "o.npz", "no such file"),
    (["map", "{hmp}", "--mocap", "M"], "o.npz", "no such folder or database"),
    (["map", "{hmp}", "--mocap", "deepmimic", "--config", "M.yaml"], "o.npz", "no such file"),
    (["criteria", "M.npz"], "o.npz", "no such file"),
    (["blend", "M.npz", "--mocap", "deepmimic"], "o.npz", "no such file"),
    (["blend", "{hmp}", "--mocap", "deepmimic", "--map", "M.npz"], "o.npz", "no such file"),
    (["blend", "{hmp}", "--mocap", "deepmimic", "--map", "{map}", "--criteria", "M.npz"], "o.npz", "no such file"),
    (["blend", "{hmp}", "--mocap", "M"], "o.npz", "no such folder or database"),
    (["replan", "M.npz"], "o.npz", "no such file"),
    (["replan", "{hmt1}", "--replan-config", "M.yaml"], "o.npz", "no such file"),
    (["run", "M.yaml", "--mocap", "deepmimic"], "outdir", "no such file"),
    (["run", "{scene}", "--mocap", "M"], "outdir", "no such folder or database"),
    (["check", "M.npz"], None, "no such file"),
    (["check", "{hmt2}", "--scene", "M.yaml"], None, "no such file"),
    (["export", "M.npz"], "o.bvh", "no such file"),
    (["export", "{hmt2}", "--scene", "M.yaml"], "o.glb", "no such file"),
    (["render", "M.npz"], "o.png", "no such file"),
    (["mocap", "index", "M"], "db.npz", "no such file or folder"),
]


@pytest.mark.parametrize("case", MISSING, ids=[" ".join(c[0]).replace("{", "").replace("}", "") for c in MISSING])
def test_a_missing_input_file(capsys, tmp_path, arts, case):
    argv, out, *words = case
    names = {**{k: str(v) for k, v in arts.items()}, "scene": str(REPO / "scenes" / "picking.yaml")}
    missing = tmp_path / "in" / "missing"
    argv = [a.format(**names).replace("M", str(missing), 1) if a.startswith("M") else a.format(**names) for a in argv]
    target = None if out is None else tmp_path / "out" / out
    if out == "outdir":
        argv += ["-o", str(tmp_path / "out" / "outdir")]
        target = None
    _refused(capsys, tmp_path, argv, target, str(missing), *words, seconds=10.0)


def test_a_missing_recorded_scene(capsys, tmp_path, arts):
    def moved(name):
        a = artifacts.load(arts[name])
        return artifacts.save(tmp_path / "in" / f"moved_{name}.npz",
                              Artifact(a.kind, a.q, a.t, {**a.meta, "scene": "/nonexistent/s.yaml"}, a.arrays))

    for argv, out in ((["check", moved("hmt2")], None), (["export", moved("hmt2")], "o.glb"),
                      (["replan", moved("hmt1")], "o.npz"), (["map", moved("hmp"), "--mocap", "deepmimic"], "o.npz"),
                      (["blend", moved("hmp"), "--mocap", "deepmimic"], "o.npz")):
        _refused(capsys, tmp_path, argv, None if out is None else tmp_path / "out" / out,
                 f"{argv[1]}: its scene /nonexistent/s.yaml is not found; pass --scene PATH")


# -- a mocap folder with no clip that matches (exit 1: valid input, no answer) ----------------
@pytest.mark.realdata
def test_no_matching_clip(capsys, tmp_path, shared_dir):
    """One test (one planner run on one worker): the picking HMP and a folder holding one CMU
    walk, 02_01, for map, blend and run; no clip segment matches the act."""
    walk = tmp_path / "walk"
    (walk / "02").mkdir(parents=True)
    for f in ("02.asf", "02_01.amc"):  # links: the clips stay in ../shared
        os.symlink(shared_dir / "cmu" / "02" / f, walk / "02" / f)
    scene = REPO / "scenes" / "picking.yaml"
    hmp = tmp_path / "hmp.npz"
    assert main(["-q", "plan", str(scene), "-o", str(hmp)]) == 0
    for stage in ("map", "blend"):
        _refused(capsys, tmp_path, ["-q", stage, hmp, "--mocap", walk], tmp_path / "out" / "o.npz",
                 f"error: {hmp} with --mocap {walk}: no clip segment matches phase 1 (the act)",
                 "closest clips by RMS distance: 02_01", code=1, seconds=60.0)

    # run: the plan it made stays (documented), nothing after it is written
    out = tmp_path / "run"
    out.mkdir()
    (out / "map.npz").write_bytes(SENTINEL)  # an older run's MAP: kept
    rc = main(["-q", "run", str(scene), "--mocap", str(walk), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"error: {scene} with --mocap {walk}: no clip segment matches") and "02_01" in err, err
    assert f"({out / 'hmp.npz'} is kept)" in err
    assert sorted(p.name for p in out.iterdir()) == ["hmp.npz", "map.npz"]
    assert (out / "map.npz").read_bytes() == SENTINEL
    # the plan that stays is whole: the scene and seed of the HMP above, the same bytes
    assert artifacts.load(out / "hmp.npz", "HMP").q.tobytes() == artifacts.load(hmp).q.tobytes()


def test_digest_of_an_artifact_in_memory_matches_its_file(tmp_path, model):
    """What ``humo run`` records (digests of artifacts in memory) is what ``humo blend``
    recomputes from the files: int8, int32, list and string arrays included."""
    q = np.repeat(model.postures["stand"][None], 3, axis=0).astype(np.float32)
    art = Artifact("HMP", q, [0.0, 0.1, 0.2], {}, {"phase": np.array([0, 1, 1], np.int8), "n": np.arange(3, dtype=np.int32),
                                                   "s": [0.0, 0.5, 1.0], "names": np.array(["a", "bc"]),
                                                   "strided": np.arange(12.0).reshape(3, 4)[:, ::2]})
    loaded = artifacts.load(artifacts.save(tmp_path / "a.npz", art))
    assert artifacts.digest(art) == artifacts.digest(loaded)


@pytest.mark.realdata
def test_a_real_map_of_another_plan_is_refused(capsys, tmp_path, shared_dir):
    """Two plans of Picking (seeds 1 and 2), a MAP of the first with the CMU clips: it records
    the first HMP's digest, and blending the second with it is refused before any work."""
    scene = REPO / "scenes" / "picking.yaml"
    h1, h2, m1 = tmp_path / "in" / "hmp1.npz", tmp_path / "in" / "hmp2.npz", tmp_path / "in" / "map1.npz"
    for seed, h in ((1, h1), (2, h2)):
        assert main(["-q", "plan", str(scene), "--seed", str(seed), "-o", str(h)]) == 0
    assert main(["-q", "map", str(h1), "--mocap", str(shared_dir / "cmu"), "-o", str(m1)]) == 0
    assert artifacts.load(m1).meta["made_from"] == {"HMP": artifacts.digest(artifacts.load(h1))}
    _refused(capsys, tmp_path, ["blend", h2, "--mocap", shared_dir / "cmu", "--map", m1], tmp_path / "out" / "hmt1.npz",
             f"error: {m1}: this MAP was made from another HMP, not from {h2}", seconds=2.0)
