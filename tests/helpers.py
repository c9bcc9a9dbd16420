"""Helpers shared by tests (importable because pytest puts tests/ on sys.path)."""
from __future__ import annotations

import numpy as np
from hypothesis import strategies as st


def random_configurations(model, rng, n: int, spread: float = 1.0) -> np.ndarray:
    """n configurations uniformly inside the joint limits (root within 2 m, |angles| <= 2)."""
    lo = np.maximum(model.lower, -2.0)
    hi = np.minimum(model.upper, 2.0)
    mid = 0.5 * (lo + hi)
    return mid + spread * (rng.uniform(lo, hi, size=(n, model.dof)) - mid)


class FloorOnlyChecker:
    """A collision checker for planner unit tests that need no obstacles: a capsule collides
    only when it dips below the floor (support bodies excepted).  The real checker is
    ``humo.collision.Checker``; tests of real scenes use it."""

    resolution = 0.02

    def __init__(self, model, floor: float = 0.0, tol: float = 0.005):
        self.model, self.floor, self.tol = model, floor, tol

    def in_collision(self, Q, support=None, capsules=None, margin=0.0, pairs="any"):
        from humo import kinematics as kin

        Q = np.atleast_2d(Q)
        p0, p1, r = kin.capsules(self.model, Q)
        low = np.minimum(p0[..., 2], p1[..., 2]) - r - margin  # (N, C)
        exempt = np.isin(self.model.capsule_body, [self.model.contacts[s][0] for s in (support or ())])
        test = ~exempt if capsules is None else (~exempt & capsules)
        return np.any((low < self.floor - self.tol) & test, axis=-1)

    def explain(self, q, support=None, margin: float = 0.0):  # the Checker's signature
        return []


def coal_bvh(mesh):
    """A coal BVH (OBBRSS) of a trimesh: the exact-distance reference of the collision tests."""
    import coal

    b = coal.BVHModelOBBRSS()
    b.beginModel(len(mesh.faces), len(mesh.vertices))
    b.addVertices(np.asarray(mesh.vertices, float))
    b.addTriangles(np.asarray(mesh.faces, dtype=np.int64))
    b.endModel()
    return b


@st.composite
def mutated(draw, seed: str, alphabet: str):
    """A hypothesis strategy: the text ``seed`` with 1-4 random edits (characters from
    ``alphabet`` replaced or inserted, a span deleted, a line repeated or dropped, the rest cut
    off), for fuzzing the readers with near-valid input."""
    text = seed
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["replace", "delete", "insert", "dup_line", "drop_line", "truncate"]))
        n = len(text)
        if n == 0:
            break
        i = draw(st.integers(0, n - 1))
        if op == "replace":
            text = text[:i] + draw(st.text(alphabet, min_size=1, max_size=3)) + text[i + 1:]
        elif op == "delete":
            text = text[:i] + text[i + draw(st.integers(1, 30)):]
        elif op == "insert":
            text = text[:i] + draw(st.text(alphabet, min_size=1, max_size=12)) + text[i:]
        elif op in ("dup_line", "drop_line"):
            lines = text.split("\n")
            k = draw(st.integers(0, len(lines) - 1))
            lines = lines[:k] + ([lines[k]] * 2 if op == "dup_line" else []) + lines[k + 1:]
            text = "\n".join(lines)
        else:
            text = text[:i]
    return text


#: what an existing output holds before a refused command: it must survive byte for byte
SENTINEL = b"an existing output that must survive"


def refused(capsys, root, argv, out, *words, code: int = 2, seconds: float = 20.0) -> str:
    """Run the CLI with ``argv`` (and ``-o out`` when ``out`` is given) to a new output and,
    when there is one, over an existing one: both exit ``code`` within ``seconds`` with one
    line ``error: ...`` holding every one of ``words``, no file appears under ``root`` (no
    output, no temporary), and the existing output keeps its bytes.  Numpy warnings are errors
    here (none may escape).  Returns the last error line."""
    import time
    import warnings
    from pathlib import Path

    from humo.cli.main import main

    def files():
        return sorted(str(p.relative_to(root)) for p in Path(root).rglob("*"))

    err = ""
    for existing in ((False, True) if out is not None else (False,)):
        if existing:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(SENTINEL)
        before = files()
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            rc = main([*map(str, argv), *(["-o", str(out)] if out is not None else [])])
        elapsed = time.perf_counter() - t0
        err = capsys.readouterr().err
        assert rc == code, err
        assert err.startswith("error: ") and err.count("\n") == 1, err
        assert "Traceback" not in err
        for w in words:
            assert str(w) in err, err
        assert elapsed < seconds, f"took {elapsed:.1f} s"
        assert files() == before  # no output, no temporary
        if existing:
            assert out.read_bytes() == SENTINEL
            out.unlink()  # the caller may try another command on the same output
        elif out is not None:
            assert not out.exists()
    return err
