"""Progress bars: drawn on a terminal, silent otherwise and under -q; the summary helper."""
from __future__ import annotations

import io

from humo.cli.summary import Timings, Wrote, format_summary
from humo.progress import Progress, Silent


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_bar_draws_on_a_terminal_only():
    tty = _Tty()
    p = Progress("render", stream=tty)
    for k in range(5):
        p.update(k + 1, 5, f"frame {k + 1}")
    p.close()
    out = tty.getvalue()
    assert out.startswith("\rrender [") and "100.0%" in out and "frame 5" in out and out.endswith("\n")
    pipe = io.StringIO()
    p = Progress("render", stream=pipe)
    p.update(1, 2)
    p.close()
    assert pipe.getvalue() == ""


def test_quiet_silences_the_bar():
    tty = _Tty()
    old = Progress.enabled_default
    try:
        Progress.enabled_default = False
        p = Progress("x", stream=tty)
        p.update(1, 1)
        p.close()
    finally:
        Progress.enabled_default = old
    assert tty.getvalue() == ""
    Silent().update(1, 2, "x")


def test_eta_is_shown_while_running():
    tty = _Tty()
    p = Progress("plan", stream=tty)
    p._t0 -= 10.0  # ten seconds in, a quarter done
    p.update(1, 4, "")
    assert "eta" in tty.getvalue()


def test_summary_lists_files_and_module_seconds(tmp_path):
    f = tmp_path / "a.png"
    f.write_bytes(b"x" * 2500)
    t = Timings()
    with t("load"):
        pass
    with t("render"):
        pass
    with t("render"):
        pass
    text = format_summary([Wrote(f, "PNG contact sheet")], t)
    lines = text.splitlines()
    assert lines[0] == f"wrote {f} (2.5 kB, PNG contact sheet)"
    assert lines[1].startswith("done in ") and "load 0.00 s" in lines[1] and "render 0.00 s" in lines[1]
    assert list(t.seconds) == ["load", "render"]
