"""Reproducibility and parallel runs: concurrent ``humo plan`` processes on the fastest
benchmark (Picking), sharing one cold collision cache.

Four runs at once: a5.npz and a6.npz (seeds 5 and 6, the references) and two writers of
b.npz, with seeds 5 and 6, so that they write different bytes.  A run to a distinct output
reproduces its seed's reference: byte-identical ``q``, ``t`` and arrays, and meta equal but
for wall-clock seconds and the command line (README, "Bad inputs, limits and reliability").
The two writers of b.npz leave one complete artifact, every zip member whole, equal to the
output of exactly one of them.  Ten concurrent runs: benchmarks/bench_parallel.py.
"""
from __future__ import annotations

import os
import subprocess
import zipfile
import sys
from pathlib import Path

import numpy as np

from humo.io import artifacts

REPO = Path(__file__).resolve().parents[2]
HUMO = Path(sys.executable).parent / "humo"
#: meta keys that may differ between two runs of the same inputs: wall-clock seconds (under
#: any key named so, at any depth) and the command line (it names the output).
VOLATILE = {"seconds", "command"}


def stable_meta(meta):
    """``meta`` without its VOLATILE keys, at any depth."""
    if isinstance(meta, dict):
        return {k: stable_meta(v) for k, v in meta.items() if k not in VOLATILE}
    if isinstance(meta, list):
        return [stable_meta(v) for v in meta]
    return meta


def differences(a, b, path=""):
    """Key paths where two meta trees differ (for a readable failure)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += differences(a.get(k), b.get(k), f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]")]
    return [] if a == b else [path]


def _plan_concurrently(d: Path, jobs: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """Start a ``humo plan`` of Picking per (seed, output) at once; (exit code, stderr) each."""
    env = dict(os.environ, HUMO_CACHE=str(d / "cache"))  # cold: the lock makes one process build
    procs = [subprocess.Popen([str(HUMO), "-q", "plan", str(REPO / "scenes" / "picking.yaml"), "--seed", str(seed),
                               "-o", str(d / o)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for seed, o in jobs]
    results = [(p.wait(timeout=600), p.stderr.read()) for p in procs]
    for p in procs:
        p.stderr.close()
    return results


def _same_content(a, b) -> bool:
    """q, t and every array byte-identical."""
    return (a.q.tobytes() == b.q.tobytes() and a.t.tobytes() == b.t.tobytes() and sorted(a.arrays) == sorted(b.arrays)
            and all(np.asarray(a.arrays[k]).tobytes() == np.asarray(b.arrays[k]).tobytes() for k in a.arrays))


def test_concurrent_plans_reproduce_and_share_an_output(tmp_path):
    """Four concurrent plans (2 cores; one test, so that one worker runs them)."""
    for rc, err in _plan_concurrently(tmp_path, [(5, "a5.npz"), (6, "a6.npz"), (5, "b.npz"), (6, "b.npz")]):
        assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a5.npz", "a6.npz", "b.npz", "cache"]  # no temporary
    assert not [p.name for p in (tmp_path / "cache").iterdir() if ".tmp" in p.name]

    refs = {5: artifacts.load(tmp_path / "a5.npz"), 6: artifacts.load(tmp_path / "a6.npz")}
    assert refs[5].q.tobytes() != refs[6].q.tobytes()  # the two writers wrote different bytes

    # two writers of b.npz left one complete artifact: every member's CRC holds, it loads, and
    # it is the output of exactly one writer (whichever renamed last), not a mixture
    with zipfile.ZipFile(tmp_path / "b.npz") as z:
        assert z.testzip() is None
    b = artifacts.load(tmp_path / "b.npz", "HMP")
    seed = b.meta["seed"]
    assert seed in refs and [s for s, r in refs.items() if _same_content(b, r)] == [seed]
    assert b.meta["command"].endswith(f"--seed {seed} -o {tmp_path / 'b.npz'}")

    # same seed, same bytes across processes; meta equal but for seconds and the command line
    a = refs[seed]
    assert a.kind == b.kind == "HMP" and a.arrays
    assert differences(stable_meta(a.meta), stable_meta(b.meta)) == []
    assert a.meta["command"] != b.meta["command"]  # the one non-timing field that differs here
    assert "seconds" in a.meta
    assert b.q.shape == (len(b.t), 38) and np.isfinite(b.q).all()
