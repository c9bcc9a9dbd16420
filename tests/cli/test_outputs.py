"""Options are checked before any work; outputs are never an input, keep the folder's mode
rules, and a terminated run leaves nothing half-written."""
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from humo.cli.main import main
from humo.io import artifacts
from humo.io.atomic import write_atomic

REPO = Path(__file__).resolve().parents[2]
PICKING = str(REPO / "scenes" / "picking.yaml")


def _one_line(capsys, *words):
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, err


def test_negative_seed_and_bad_time_limits_exit_2(tmp_path, capsys):
    out = tmp_path / "hmp.npz"
    assert main(["plan", PICKING, "--seed", "-1", "-o", str(out)]) == 2
    _one_line(capsys, "--seed")
    for bad in ("nan", "inf", "0", "-3"):
        assert main(["plan", PICKING, "--time-limit", bad, "-o", str(out)]) == 2
        _one_line(capsys, "--time-limit")
    assert not out.exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_an_unwritable_output_fails_before_planning(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    t0 = time.perf_counter()
    assert main(["plan", PICKING, "-o", str(ro / "hmp.npz")]) == 2
    assert time.perf_counter() - t0 < 2.0  # refused before the search, not after it
    _one_line(capsys, "not writable")


def test_an_output_under_a_file_or_on_a_folder_fails_before_planning(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["plan", PICKING, "-o", str(f / "hmp.npz")]) == 2
    _one_line(capsys, "not a folder")
    assert main(["plan", PICKING, "-o", str(tmp_path)]) == 2
    _one_line(capsys, "is a directory")  # click.Path(dir_okay=False) says so first


def test_an_output_that_is_the_input_is_refused(tmp_path, capsys, model):
    p = tmp_path / "hmp.npz"
    q = np.repeat(model.postures["stand"][None], 3, axis=0)
    artifacts.save(p, artifacts.Artifact("HMP", q, np.arange(3) / 30, {}, {"s": np.linspace(0, 1, 3),
                                                                           "phase": np.ones(3, int)}))
    before = p.read_bytes()
    assert main(["export", str(p), "--format", "bvh", "-o", str(p)]) == 2
    _one_line(capsys, "also an input")
    assert main(["criteria", str(p), "-o", str(p)]) == 2
    _one_line(capsys, "also an input")
    assert p.read_bytes() == before


def test_written_files_follow_the_umask_or_keep_the_replaced_mode(tmp_path):
    old = os.umask(0o022)
    try:
        p = write_atomic(tmp_path / "a.bin", b"1")
        assert stat.S_IMODE(p.stat().st_mode) == 0o644
        p.chmod(0o640)
        write_atomic(p, b"2")
        assert stat.S_IMODE(p.stat().st_mode) == 0o640 and p.read_bytes() == b"2"
    finally:
        os.umask(old)


def _wait_for_handler(pid: int, sig: int, timeout: float = 60.0) -> None:
    """Wait until process ``pid`` catches ``sig`` (Linux: SigCgt in /proc/PID/status); a
    signal sent before then kills it with the default action, which is not what is tested."""
    status = Path(f"/proc/{pid}/status")
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < timeout:
        if not status.exists():
            time.sleep(3.0)  # not Linux: the old fixed wait
            return
        caught = [int(line.split()[1], 16) for line in status.read_text().splitlines() if line.startswith("SigCgt:")]
        if caught and caught[0] >> (sig - 1) & 1:
            return
        time.sleep(0.05)
    raise AssertionError(f"process {pid} did not install a handler for signal {sig} in {timeout} s")


def test_sigterm_leaves_nothing_half_written(tmp_path):
    out = tmp_path / "hmp.npz"
    proc = subprocess.Popen([sys.executable, "-m", "humo.cli.main", "-q", "plan", str(REPO / "scenes" / "walk_bend.yaml"),
                             "-o", str(out)], stderr=subprocess.PIPE, text=True, cwd=REPO)
    _wait_for_handler(proc.pid, signal.SIGTERM)  # imports done: under load they can take seconds
    time.sleep(1.5)  # loading and searching (Walk & Bend plans for about 30 s)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    assert err.strip().startswith("error: terminated by signal")
    assert not out.exists() and not list(tmp_path.glob(".*tmp"))
