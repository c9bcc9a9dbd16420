"""Reproducibility and parallel runs: concurrent ``humo plan`` processes on the fastest
benchmark (Picking), sharing one cold collision cache.

Two runs to distinct outputs give byte-identical ``q``, ``t`` and arrays, and meta equal but
for wall-clock seconds and the command line (README, "Errors, exit codes and reliability");
two runs to the same output leave one complete artifact (equal to the third run's).
"""
from __future__ import annotations

import os
import subprocess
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


def _plan_concurrently(d: Path, outs: list[str]) -> list[tuple[int, str]]:
    env = dict(os.environ, HUMO_CACHE=str(d / "cache"))  # cold: the lock makes one process build
    procs = [subprocess.Popen([str(HUMO), "-q", "plan", str(REPO / "scenes" / "picking.yaml"), "--seed", "5",
                               "-o", str(d / o)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for o in outs]
    results = [(p.wait(timeout=600), p.stderr.read()) for p in procs]
    for p in procs:
        p.stderr.close()
    return results


def test_concurrent_plans_reproduce_and_share_an_output(tmp_path):
    """Three concurrent plans (2 cores; one test, so that one worker runs them): a.npz, and
    b.npz twice."""
    for rc, err in _plan_concurrently(tmp_path, ["a.npz", "b.npz", "b.npz"]):
        assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz", "b.npz", "cache"]  # no temporary left
    assert not [p.name for p in (tmp_path / "cache").iterdir() if ".tmp" in p.name]

    # same seed, same bytes across processes: a.npz against b.npz (whichever writer renamed last)
    a, b = artifacts.load(tmp_path / "a.npz"), artifacts.load(tmp_path / "b.npz")
    assert a.kind == b.kind == "HMP"
    assert a.q.tobytes() == b.q.tobytes() and a.t.tobytes() == b.t.tobytes()
    assert sorted(a.arrays) == sorted(b.arrays) and a.arrays
    for k in a.arrays:
        assert np.asarray(a.arrays[k]).tobytes() == np.asarray(b.arrays[k]).tobytes(), k
    assert differences(stable_meta(a.meta), stable_meta(b.meta)) == []
    assert a.meta["command"] != b.meta["command"]  # the one non-timing field that differs here
    assert "seconds" in a.meta

    # two writers of b.npz left one complete artifact (it loaded above, every member whole)
    assert b.q.shape == (len(b.t), 38) and np.isfinite(b.q).all()
    assert b.meta["command"].endswith(f"-o {tmp_path / 'b.npz'}")
