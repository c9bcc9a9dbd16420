"""benchmarks/bench_scaling.py's pure helpers: the scene refinement that multiplies the
triangle count (and keeps the geometry), and the fitted growth exponent."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "benchmarks"))
import bench_scaling  # noqa: E402

WALK_BEND = yaml.safe_load((REPO / "scenes" / "walk_bend.yaml").read_text())


@pytest.mark.parametrize("factor", [4, 16])
def test_refine_multiplies_walk_bend_estimate(factor):
    ratio = bench_scaling.estimate_triangles(bench_scaling.refine(WALK_BEND, factor)) / \
        bench_scaling.estimate_triangles(WALK_BEND)
    assert ratio == pytest.approx(factor, rel=0.05)


def test_refine_keeps_geometry_and_leaves_the_input_alone():
    before = yaml.safe_dump(WALK_BEND)
    out = bench_scaling.refine(WALK_BEND, 4)
    assert yaml.safe_dump(WALK_BEND) == before
    assert out["name"] == "walk_bend_x4"
    for a, b in zip(WALK_BEND["obstacles"], out["obstacles"]):
        assert a["pose"] == b["pose"] and a["type"] == b["type"]
        changed = {k for k in b["params"] if b["params"][k] != a["params"].get(k)}
        assert changed <= {"detail", "flat", "sections", "count", "subdivisions"}
    assert bench_scaling.refine(WALK_BEND, 1)["obstacles"] == WALK_BEND["obstacles"]


def test_refine_params_takes_the_generator_defaults():
    # rounded_box's defaults are detail 4, flat 1; cylinder's sections 24
    assert bench_scaling.refine_params("rounded_box", {"size": [1, 1, 1], "radius": 0.1}, 4) == \
        {"size": [1, 1, 1], "radius": 0.1, "detail": 8, "flat": 2}
    assert bench_scaling.refine_params("cylinder", {"radius": 0.1, "height": 1}, 16)["sections"] == 384
    assert bench_scaling.refine_params("sphere", {"radius": 0.1}, 16)["subdivisions"] == 5


def test_refine_stays_within_the_loaders_integer_bound(tmp_path):
    from humo import scene as scene_mod
    from humo.errors import ConfigError

    assert bench_scaling.refine_params("cylinder", {"radius": 0.1, "height": 1, "sections": 96}, 16)["sections"] == 512
    # the bound is the loader's: one more is refused
    doc = {**WALK_BEND, "obstacles": [o for o in WALK_BEND["obstacles"] if o["name"] == "pipe"]}
    p = tmp_path / "pipe.yaml"
    for sections, ok in ((bench_scaling.MAX_INT_PARAM, True), (bench_scaling.MAX_INT_PARAM + 1, False)):
        ob = {**doc["obstacles"][0], "params": {**doc["obstacles"][0]["params"], "sections": sections}}
        p.write_text(yaml.safe_dump({**doc, "obstacles": [ob]}))
        if ok:
            scene_mod.load(p)
        else:
            with pytest.raises(ConfigError, match="sections"):
                scene_mod.load(p)


def test_refined_scene_loads_with_about_four_times_the_triangles(tmp_path):
    from humo import scene as scene_mod

    small = {**WALK_BEND, "obstacles": [o for o in WALK_BEND["obstacles"] if o["name"] in ("pipe", "sign")]}
    counts = []
    for k in (1, 4):
        p = tmp_path / f"s{k}.yaml"
        p.write_text(yaml.safe_dump(bench_scaling.refine(small, k), sort_keys=False))
        sc = scene_mod.load(p)
        counts.append(sum(len(o.mesh.faces) for o in sc.obstacles))
        bounds = np.array([o.mesh.bounds for o in sc.obstacles])
        if k == 1:
            b1 = bounds
    assert counts[1] / counts[0] == pytest.approx(4, rel=0.1)
    assert np.allclose(bounds, b1, atol=2e-3)  # the same shapes, finer


def test_fit_exponent_recovers_a_power_law():
    n = np.array([1e5, 4e5, 1.6e6])
    assert bench_scaling.fit_exponent(n, 3e-6 * n ** 0.7) == pytest.approx(0.7)
    assert bench_scaling.fit_exponent(n, [2.0, 2.0, 2.0]) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("sizes, secs", [([1, 4], [1.0, float("nan")]), ([1, 4], [1.0, 0.0]), ([4, 4], [1.0, 2.0]),
                                         ([1], [1.0])])
def test_fit_exponent_is_nan_without_two_usable_points(sizes, secs):
    assert math.isnan(bench_scaling.fit_exponent(sizes, secs))


def test_growth_sentence_names_the_exponent_and_skips_missing_cases():
    s = bench_scaling.growth_sentence("PS", "frames", [100, 400, 1600], [0.1, 0.4, None])
    assert "about linear" in s and "size^1.00" in s and "4.0x the size" in s
    assert "no fit" in bench_scaling.growth_sentence("PS", "frames", [100, 400], [0.1, None])


def test_merge_runs_fills_only_the_stopped_cases():
    tri = [{"factor": 1, "status": "ok", "planning_s": 1.0}, {"factor": 16, "status": "memory limit (8 GB)"}]
    other = {"mem_limit_gb": 16, "triangles": [{"factor": 1, "status": "ok", "planning_s": 9.0},
                                               {"factor": 16, "status": "ok", "planning_s": 3.0}]}
    out, mocap = bench_scaling.merge_runs(tri, [], other)
    assert out[0]["planning_s"] == 1.0 and mocap == []
    assert out[1]["planning_s"] == 3.0
    assert "16 GB" in out[1]["status"] and "memory limit (8 GB)" in out[1]["status"]
    # a case the other run did not finish either stays as it was
    other["triangles"][1]["status"] = "timeout"
    assert bench_scaling.merge_runs(tri, [], other)[0][1] == tri[1]
