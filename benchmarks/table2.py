"""The paper's Table 2 beside humo's: per scene the median over seeds of each module's seconds
(planning, search&mapping, PS, TV, CLR, blend, replanning, sum), the paper's figure and the
ratio paper / humo per column (above 1: humo is faster).

Pure functions over ``summary.json`` dicts (what ``humo run`` and ``humo summary`` write), so
that ``bench_run.py`` prints the table and ``tests/benchmarks`` checks it on synthetic
summaries.
"""
from __future__ import annotations

import math
import statistics
from dataclasses import dataclass
from typing import Iterable, Mapping

from humo.pipeline_report import TABLE2

#: Table 2 columns in the paper's order, then their sum.
COLUMNS = (*TABLE2, "sum")
#: Column headings as the paper writes them.
HEADINGS = {"planning": "planning", "search_mapping": "search&mapping", "ps": "PS", "tv": "TV",
            "clr": "CLR", "blend": "blend", "replanning": "replanning", "sum": "sum"}
#: The paper's Table 2 [s]; More Bending is not in it.
PAPER = {
    "picking": dict(zip(COLUMNS, (0.339, 0.188, 0.516, 4.235, 26.79, 2.844, 0.412, 35.32))),
    "placing": dict(zip(COLUMNS, (2.402, 0.188, 0.625, 3.157, 28.95, 3.578, 4.930, 43.83))),
    "walk_bend": dict(zip(COLUMNS, (9.765, 6.419, 0.779, 6.784, 30.67, 10.52, 14.53, 79.46))),
}


@dataclass(frozen=True)
class Row:
    """One scene.  ``humo``, ``paper``, ``ratio``: column -> seconds, seconds, paper / humo
    (None where there is no figure: no finished run, a scene the paper does not have, or a
    humo median of 0 s).  ``seeds``: the seeds with a summary; ``missing``: those without;
    ``passed``: runs whose HMT-II passes ``humo check``."""

    scene: str
    seeds: tuple
    missing: tuple
    passed: int
    humo: dict
    paper: dict
    ratio: dict


def ratio(paper: float | None, humo: float | None) -> float | None:
    """paper / humo, or None when either is missing or humo is not a positive finite number."""
    if paper is None or humo is None or not math.isfinite(humo) or humo <= 0:
        return None
    return paper / humo


def rows(summaries: Mapping[tuple[str, int], dict | None], paper: Mapping[str, Mapping] = PAPER) -> list[Row]:
    """One :class:`Row` per scene, in the order scenes first appear in ``summaries``.

    ``summaries``: (scene, seed) -> a ``summary.json`` dict (its ``seconds`` has every
    :data:`COLUMNS` key) or None for a run that left none."""
    out = []
    for scene in dict.fromkeys(s for s, _ in summaries):
        runs = {seed: v for (s, seed), v in summaries.items() if s == scene}
        done = [v for v in runs.values() if v is not None]
        humo = {c: statistics.median(float(v["seconds"][c]) for v in done) if done else None for c in COLUMNS}
        p = {c: paper[scene][c] if scene in paper else None for c in COLUMNS}
        out.append(Row(scene, tuple(k for k, v in runs.items() if v is not None),
                       tuple(k for k, v in runs.items() if v is None),
                       sum(bool(v["check"]["hmt2"]["ok"]) for v in done), humo, p,
                       {c: ratio(p[c], humo[c]) for c in COLUMNS}))
    return out


def _s(x: float | None) -> str:
    return "–" if x is None else f"{x:.3f}"


def _r(x: float | None) -> str:
    if x is None:
        return "–"
    return f"{x:.2f}x" if x < 1 else f"{x:.1f}x"


def markdown(table: Iterable[Row]) -> str:
    """Three lines per scene: humo's medians, the paper's figures, paper / humo."""
    head = "| scene | | " + " | ".join(HEADINGS[c] for c in COLUMNS) + " | runs |"
    lines = [head, "|---" * (len(COLUMNS) + 3) + "|"]
    for r in table:
        n = len(r.seeds) + len(r.missing)
        runs = f"{len(r.seeds)}/{n} done, HMT-II ok {r.passed}/{n}"
        lines.append(f"| {r.scene} | humo (median) | " + " | ".join(_s(r.humo[c]) for c in COLUMNS) + f" | {runs} |")
        lines.append("| | paper | " + " | ".join(_s(r.paper[c]) for c in COLUMNS) + " | |")
        lines.append("| | paper / humo | " + " | ".join(_r(r.ratio[c]) for c in COLUMNS) + " | |")
    return "\n".join(lines)


def to_json(table: Iterable[Row], **about) -> dict:
    """A JSON-ready dict: ``about`` (machine, cores, seeds, command, ...) and one entry per
    scene with humo's medians, the paper's figures and the ratios (None as null)."""
    return {**about, "columns": list(COLUMNS), "unit": "s",
            "scenes": {r.scene: {"seeds": list(r.seeds), "missing_seeds": list(r.missing), "hmt2_ok": r.passed,
                                 "humo_median": r.humo, "paper": r.paper, "paper_over_humo": r.ratio}
                       for r in table}}
