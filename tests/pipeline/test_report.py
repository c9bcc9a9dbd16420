"""humo.pipeline_report: the study table from summary.json files (no pipeline run)."""
import json

import pytest

from humo.cli.main import main
from humo.pipeline_report import TABLE2, csv_text, find_summaries, markdown, study_rows


def _summary(ok, sum_seconds, ps=0.5, tv=1.0, violations=()):
    sec = {k: sum_seconds / len(TABLE2) for k in TABLE2}
    sec["sum"] = sum_seconds
    comps = {c: ps for c in ("A1", "A2", "A3", "A4", "A5")}
    tvs = {c: tv for c in comps}
    return {"scene": "x.yaml", "mocap": "deepmimic", "seed": 0, "seconds": sec,
            "check": {"hmt2": {"ok": ok, "violations": list(violations)}},
            "ps": {"HMP": comps, "HMT-I": comps, "HMT-II": comps}, "tv": {"HMP": tvs, "HMT-I": tvs, "HMT-II": tvs}}


def _write(study, scene, seed, s):
    d = study / scene / f"seed{seed}"
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps(s))


def test_success_rate_counts_missing_runs_as_failed_and_seconds_are_medians(tmp_path):
    _write(tmp_path, "a", 0, _summary(True, 1.0))
    _write(tmp_path, "a", 1, _summary(False, 3.0, violations=["collision"]))
    _write(tmp_path, "a", 2, _summary(True, 10.0))
    _write(tmp_path, "b", 0, _summary(True, 2.0, ps=0.2))
    rows = study_rows(find_summaries(tmp_path, ["a", "b"], [0, 1, 2]))
    a, b = rows
    assert (a.scene, a.runs, a.done, a.passed) == ("a", 3, 3, 2) and a.success_rate == pytest.approx(2 / 3)
    assert a.seconds["sum"] == 3.0 and a.violations == {"collision": 1}
    assert (b.runs, b.done, b.passed, b.missing) == (3, 1, 1, (1, 2)) and b.ps["HMT-II"] == pytest.approx(0.2)
    # without the expected lists: whatever is there
    assert [r.runs for r in study_rows(find_summaries(tmp_path))] == [3, 1]
    csv = csv_text(rows).splitlines()
    assert csv[0].split(",")[:5] == ["scene", "runs", "done", "hmt2_ok", "success_rate"]
    assert csv[2].split(",")[-1] == "1 2"
    md = markdown(rows)
    assert "| a | 2/3 (67 %) |" in md and "collision:1" in md


def test_report_command_writes_markdown_and_csv_and_fails_on_an_empty_study(tmp_path, capsys):
    _write(tmp_path, "a", 0, _summary(True, 1.0))
    assert main(["report", str(tmp_path), "-o", str(tmp_path / "r.md"), "--csv", str(tmp_path / "r.csv")]) == 0
    assert (tmp_path / "r.md").read_text().startswith("| scene |")
    assert (tmp_path / "r.csv").read_text().count("\n") == 2
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty")]) == 1
    assert capsys.readouterr().err.startswith("error: ")


def test_summary_names_the_missing_artifact(tmp_path, capsys):
    assert main(["summary", str(tmp_path)]) == 2
    assert "hmp.npz" in capsys.readouterr().err
