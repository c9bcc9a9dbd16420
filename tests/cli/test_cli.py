import subprocess
import sys

import pytest

from humo.cli.main import main


def test_help_lists_the_stages(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cmd in ("plan", "map", "criteria", "blend", "replan", "model"):
        assert cmd in out


def test_model_info(capsys):
    assert main(["model", "info"]) == 0
    out = capsys.readouterr().out
    assert "38 DOF" in out and "5 components" in out
    for c in ("A1", "A2", "A3", "A4", "A5"):
        assert c in out
    assert out.count("deg") == 35  # 35 rotational DOF rows


@pytest.mark.parametrize("stage", ["map", "criteria", "blend", "replan", "check"])
def test_stages_on_a_missing_file_exit_2_without_output(stage, capsys, tmp_path):
    extra = ["--mocap", "deepmimic"] if stage in ("map", "blend") else []
    out = [] if stage == "check" else ["-o", str(tmp_path / "out.npz")]
    rc = main([stage, str(tmp_path / "in.npz"), *extra, *out])
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == ""
    assert cap.err.startswith("error: ") and "no such file" in cap.err and cap.err.count("\n") == 1
    assert not (tmp_path / "out.npz").exists()


def test_usage_error_is_one_line(capsys):
    assert main(["model", "info", "--height", "tall"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1


def test_bad_model_file_is_one_line(capsys, tmp_path):
    p = tmp_path / "m.yaml"
    p.write_text("name: [unclosed\n")
    assert main(["model", "info", "--model", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {p}") and "invalid YAML" in err and err.count("\n") == 1


def test_debug_shows_traceback(tmp_path):
    p = tmp_path / "m.yaml"
    p.write_text("name: [unclosed\n")
    r = subprocess.run([sys.executable, "-m", "humo.cli.main", "--debug", "model", "info", "--model", str(p)],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "Traceback" in r.stderr
    r = subprocess.run([sys.executable, "-m", "humo.cli.main", "model", "info", "--model", str(p)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
