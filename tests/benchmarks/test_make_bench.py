"""The Makefile's bench targets, from ``make -n`` (what make would run, nothing timed): the
seeds and jobs bench-table2 passes, what `make bench` calls and in which order, and that
`make test` runs no benchmark."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")


def dry(*args: str) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "SEEDS", "JOBS")}
    r = subprocess.run(["make", "-n", "--no-print-directory", "-C", str(REPO), *args], capture_output=True,
                       text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_table2_default_is_five_seeds_and_two_jobs():
    out = dry("bench-table2")
    line = next(ln for ln in out.splitlines() if "benchmarks/bench_run.py" in ln)
    assert re.findall(r"--seed (\d+)", line) == ["0", "1", "2", "3", "4"]
    assert "--jobs 2" in line
    assert "--json out/bench/table2.json" in out and "--md out/bench/table2.md" in out


def test_table2_takes_seeds_and_jobs_from_the_command_line():
    out = dry("bench-table2", "SEEDS=7 8", "JOBS=1", "BENCH_OUT=/tmp/b")
    assert re.findall(r"--seed (\d+)", out) == ["7", "8"] and "--jobs 1" in out
    assert "--out /tmp/b/table2" in out


def test_bench_calls_every_target_in_turn_and_test_runs_none():
    out = dry("bench")
    order = re.findall(r"^== make (bench-[a-z0-9]+)$", out, re.M)
    assert order == ["bench-kernels", "bench-table2", "bench-fig7", "bench-scale", "bench-scaling",
                     "bench-stages", "bench-ompl"]
    for script in ("bench_run.py", "bench_scale.py", "bench_scaling.py", "bench_ompl.py",
                   "run_all.py kinematics collision"):
        assert script in out
    assert "docs/img/fig7-picking.png" in out and "--png docs/img/scaling.png" in out
    assert "benchmarks/" not in dry("test")


def test_scale_runs_make_j_up_to_jobs():
    assert "--jobs 1,2 " in dry("bench-scale")
    assert "--jobs 1 " in dry("bench-scale", "JOBS=1")
