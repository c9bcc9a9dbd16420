"""benchmarks/table2.py on synthetic summaries: medians over seeds, the paper's figures beside
them, the ratio paper / humo, missing runs, and the Markdown and JSON it writes."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import table2  # noqa: E402


def summary(scale: float, ok: bool = True) -> dict:
    """A summary.json dict whose seconds are the paper's Picking figures divided by scale."""
    sec = {c: table2.PAPER["picking"][c] / scale for c in table2.COLUMNS}
    return {"seconds": sec, "check": {"hmt2": {"ok": ok, "violations": [] if ok else ["collision"]}}}


def test_median_over_seeds_and_ratio_per_column():
    found = {("picking", 0): summary(2.0), ("picking", 1): summary(10.0, ok=False), ("picking", 2): summary(4.0)}
    (row,) = table2.rows(found)
    assert row.seeds == (0, 1, 2) and row.missing == () and row.passed == 2
    for c in table2.COLUMNS:
        assert row.humo[c] == pytest.approx(table2.PAPER["picking"][c] / 4.0)
        assert row.paper[c] == table2.PAPER["picking"][c]
        assert row.ratio[c] == pytest.approx(4.0)


def test_even_count_median_is_the_mean_of_the_middle_two():
    (row,) = table2.rows({("placing", 0): summary(1.0), ("placing", 1): summary(3.0)})
    sec = summary(1.0)["seconds"]["clr"], summary(3.0)["seconds"]["clr"]
    assert row.humo["clr"] == pytest.approx(sum(sec) / 2)


def test_missing_runs_scene_without_paper_and_zero_seconds():
    zero = summary(1.0)
    zero["seconds"]["replanning"] = 0.0
    found = {("more_bending", 0): summary(1.0), ("more_bending", 1): None,
             ("picking", 0): zero, ("walk_bend", 0): None}
    mb, pick, wb = table2.rows(found)
    assert mb.scene == "more_bending" and mb.seeds == (0,) and mb.missing == (1,)
    assert all(mb.paper[c] is None and mb.ratio[c] is None for c in table2.COLUMNS)
    assert pick.ratio["replanning"] is None and pick.ratio["planning"] == pytest.approx(1.0)
    assert wb.seeds == () and all(wb.humo[c] is None and wb.ratio[c] is None for c in table2.COLUMNS)
    assert wb.paper["sum"] == 79.46


def test_ratio_edge_cases():
    assert table2.ratio(1.0, 0.5) == 2.0
    assert table2.ratio(None, 1.0) is None
    assert table2.ratio(1.0, None) is None
    assert table2.ratio(1.0, 0.0) is None
    assert table2.ratio(1.0, math.nan) is None


def test_paper_figures_sum_to_its_sum_column():
    for scene, p in table2.PAPER.items():
        assert sum(p[c] for c in table2.COLUMNS[:-1]) == pytest.approx(p["sum"], abs=0.02), scene


def test_markdown_has_three_lines_per_scene_and_every_column():
    t = table2.rows({("picking", 0): summary(2.0), ("more_bending", 0): None})
    md = table2.markdown(t).splitlines()
    assert len(md) == 2 + 3 * 2
    assert md[0].split("|")[3:11] == [f" {h} " for h in ("planning", "search&mapping", "PS", "TV", "CLR", "blend",
                                                          "replanning", "sum")]
    assert all(line.count("|") == md[0].count("|") for line in md)
    assert "| picking | humo (median) | 0.170 |" in md[2]
    assert "| | paper | 0.339 |" in md[3]
    assert md[4].startswith("| | paper / humo | 2.0x |") and md[4].count("2.0x") == 8
    assert "0/1 done" in md[5] and md[7].count("–") == 8


def test_json_round_trips_with_nulls():
    t = table2.rows({("picking", 0): summary(2.0), ("picking", 1): None, ("more_bending", 0): summary(1.0)})
    d = json.loads(json.dumps(table2.to_json(t, cores=2, command="x")))
    assert d["cores"] == 2 and d["columns"][-1] == "sum"
    assert d["scenes"]["picking"]["missing_seeds"] == [1]
    assert d["scenes"]["picking"]["paper_over_humo"]["clr"] == pytest.approx(2.0)
    assert d["scenes"]["more_bending"]["paper"]["sum"] is None
