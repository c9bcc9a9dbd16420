"""Start-up cost of the CLI (issue 14): ``import humo.cli.main`` (what ``humo --help`` and
every ``humo STAGE`` pay before parsing) loads no heavy module; each stage imports its own
inside its command.  Checked in a fresh interpreter, since the test process has loaded
everything already."""
import subprocess
import sys

import pytest

#: Modules whose import costs tenths of a second (trimesh pulls in scipy; the checker trimesh
#: and embreex) and that no command's --help needs.
HEAVY = ("trimesh", "embreex", "scipy", "scipy.optimize", "humo.collision", "humo.plan", "humo.blend",
         "humo.mocap", "humo.export", "numpy")


def _loaded_after(code: str) -> set[str]:
    probe = f"import sys\n{code}\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True).stdout
    return set(out.split())


def test_import_of_the_cli_loads_no_heavy_module():
    loaded = _loaded_after("import humo.cli.main")
    assert not loaded & set(HEAVY), f"import humo.cli.main loads {sorted(loaded & set(HEAVY))}"


@pytest.mark.parametrize("args", [["--help"], ["plan", "--help"], ["scene", "check", "--help"]])
def test_help_loads_no_heavy_module(args):
    loaded = _loaded_after(f"from humo.cli.main import main\nimport contextlib, io\n"
                           f"with contextlib.redirect_stdout(io.StringIO()):\n    assert main({args!r}) == 0")
    assert not loaded & set(HEAVY), f"humo {' '.join(args)} loads {sorted(loaded & set(HEAVY))}"


def test_run_keeps_its_old_module_attributes():
    # run_cmd used to import these at start-up; importers still find them (loaded on use).
    from humo.cli import run_cmd
    from humo.pipeline_report import TABLE2, summary

    assert run_cmd.TABLE2 is TABLE2 and run_cmd._summary is summary
    with pytest.raises(AttributeError):
        run_cmd.no_such_name


def test_a_signal_during_a_stage_import_still_terminates(tmp_path):
    # A stage imports its modules after the SIGTERM handler is in place; trimesh swallows
    # BaseException around its optional imports.  The signal is held until the import ends.
    (tmp_path / "swallower.py").write_text(
        "import os, signal, time\n"
        "try:\n    os.kill(os.getpid(), signal.SIGTERM)\n    time.sleep(0.3)\nexcept BaseException:\n    pass\n")
    code = (f"import sys, time\nsys.path.insert(0, {str(tmp_path)!r})\nimport click\nfrom humo.cli import main as m\n"
            "@click.command('swallow')\ndef swallow():\n    import swallower  # noqa: F401\n    time.sleep(5)\n"
            "m.cli.add_command(swallow)\nsys.exit(m.main(['swallow']))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 128 + 15, proc.stderr
    assert proc.stderr.strip().startswith("error: terminated by signal 15")


def test_sigalrm_is_left_alone_when_no_signal_is_held(capsys):
    import signal

    from humo.cli.main import main

    before = signal.getsignal(signal.SIGALRM)
    assert main(["--help"]) == 0
    assert signal.getsignal(signal.SIGALRM) is before
