"""benchmarks/bench_scale.py's parsing: the stage of a logged humo step, and /usr/bin/time -v."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_scale  # noqa: E402

HUMO = "/x/.venv/bin/humo"


@pytest.mark.parametrize("cmd, stage", [
    (f"{HUMO} -q plan scenes/picking.yaml --seed 1 -o out/picking/seed1/hmp.npz", "plan -> hmp.npz"),
    (f"{HUMO} -q criteria out/p/seed0/hmt1.npz --mocap db.npz --config c.yaml -o out/p/seed0/criteria-hmt1.npz",
     "criteria -> criteria-hmt1.npz"),
    (f"{HUMO} -q check out/p/seed0/hmt2.npz --json", "check hmt2.npz"),
    (f"{HUMO} -q summary out/p/seed0 -o out/p/seed0/summary.json", "summary -> summary.json"),
])
def test_stage_name(cmd, stage):
    assert bench_scale.stage_name(cmd) == stage


def test_parse_time_v_reads_wall_cpu_and_peak_memory():
    text = ("\tCommand being timed: \"true\"\n\tUser time (seconds): 1.25\n\tSystem time (seconds): 0.50\n"
            "\tElapsed (wall clock) time (h:mm:ss or m:ss): 1:02.50\n\tMaximum resident set size (kbytes): 123456\n"
            "\tExit status: 1\n")
    assert bench_scale.parse_time_v(text) == {"wall": 62.5, "user": 1.25, "sys": 0.5, "rss_kb": 123456, "exit": 1}
    assert bench_scale.parse_time_v("")["rss_kb"] == 0


@pytest.mark.skipif(not Path("/usr/bin/time").exists(), reason="needs /usr/bin/time")
def test_wrapper_logs_each_call_and_keeps_exit_code_and_stdout(tmp_path):
    logs = tmp_path / "time"
    logs.mkdir()
    wrap = tmp_path / "run.sh"
    wrap.write_text(bench_scale.WRAPPER.format(logs=logs))
    wrap.chmod(0o755)
    fake = tmp_path / "bin" / "humo"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\necho '{\"ok\": false}'\nexit 1\n")
    fake.chmod(0o755)
    r = subprocess.run([str(wrap), str(fake), "-q", "check", "a/hmt2.npz", "--json"], capture_output=True, text=True)
    assert r.returncode == 1 and r.stdout.strip() == '{"ok": false}'
    (step,) = bench_scale.read_steps(logs)
    assert step["stage"] == "check hmt2.npz" and step["exit"] == 1 and step["rss_kb"] > 0
