"""Collision caches: two cold runs at once pay for one build (a lock on the cache entry), and
a reader never sees half a file."""
from __future__ import annotations

import multiprocessing as mp
import os
import time
from pathlib import Path

import numpy as np
import trimesh

from humo.collision import field


def _slow_builder(log: str):
    def build():
        with open(log, "a") as fh:
            fh.write(f"{os.getpid()}\n")
        time.sleep(0.6)  # long enough for the other process to arrive while this one builds
        return {"x": np.arange(1000, dtype=np.int64) * 3}
    return build


def _cached_worker(cache: str, log: str, start: float, queue) -> None:
    time.sleep(max(0.0, start - time.time()))
    arrays, was_cached = field._cached("entry-abc", _slow_builder(log), Path(cache))
    queue.put((was_cached, int(arrays["x"].sum())))


def test_two_cold_runs_build_a_cache_entry_once(tmp_path):
    log = tmp_path / "builds.log"
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    start = time.time() + 0.3
    procs = [ctx.Process(target=_cached_worker, args=(str(tmp_path / "cache"), str(log), start, queue))
             for _ in range(3)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=60) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert len(log.read_text().split()) == 1  # one build ...
    assert sorted(r[0] for r in results) == [False, True, True]  # ... the others read its file
    assert {r[1] for r in results} == {3 * 999 * 1000 // 2}
    names = sorted(p.name for p in (tmp_path / "cache").iterdir())
    assert names == ["entry-abc.lock", "entry-abc.npz"]  # no temporary left


def _field_worker(cache: str, start: float, queue) -> None:
    box = trimesh.creation.box(extents=[0.4, 0.4, 0.4])
    time.sleep(max(0.0, start - time.time()))
    f = field.build(box.triangles, None, np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0]), h_min=0.01,
                    cache_dir=Path(cache))
    queue.put((f.cached, f.counts.tobytes()))


def test_two_cold_distance_fields_build_once_and_agree(tmp_path):
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    start = time.time() + 0.3
    procs = [ctx.Process(target=_field_worker, args=(str(tmp_path), start, queue)) for _ in range(2)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert sorted(r[0] for r in results) == [False, True]
    assert results[0][1] == results[1][1]


def test_an_unwritable_cache_folder_still_builds(tmp_path, caplog):
    f = tmp_path / "file"
    f.write_text("x")
    arrays, cached = field._cached("e", lambda: {"x": np.ones(3)}, f / "sub")
    assert not cached and arrays["x"].tolist() == [1.0, 1.0, 1.0]
    assert "cannot write" in caplog.text


def test_a_foreign_file_of_the_same_name_is_rebuilt(tmp_path, caplog):
    np.savez(tmp_path / "e.npz", y=np.zeros(2))
    arrays, cached = field._cached("e", lambda: {"x": np.ones(3)}, tmp_path, check=lambda z: "x" in z.files)
    assert not cached and "does not fit" in caplog.text
    arrays, cached = field._cached("e", lambda: {"x": np.zeros(3)}, tmp_path, check=lambda z: "x" in z.files)
    assert cached and arrays["x"].tolist() == [1.0, 1.0, 1.0]
