"""The whole chain through the CLI on scenes/picking.yaml with the real clips, and bad input."""
import numpy as np
import pytest

from humo.blend import settings as settings_mod
from humo.cli.main import main
from humo.errors import ConfigError
from humo.io import artifacts


@pytest.mark.realdata
def test_map_criteria_blend_plot_on_picking(picking_hmp, shared_dir, tmp_path, capsys):
    cmu = str(shared_dir / "cmu")
    m, c, h, c1 = (tmp_path / f"{n}.npz" for n in ("map", "criteria", "hmt1", "criteria1"))
    assert main(["-q", "map", str(picking_hmp), "--mocap", cmu, "-o", str(m)]) == 0
    assert main(["-q", "criteria", str(m), "-o", str(c)]) == 0           # mocap from the MAP's meta
    assert main(["-q", "blend", str(picking_hmp), "--mocap", cmu, "--map", str(m), "--criteria", str(c),
                 "-o", str(h)]) == 0
    hmp, mp, cr, ht = (artifacts.load(p) for p in (picking_hmp, m, c, h))
    T = len(hmp.q)
    assert mp.kind == "MAP" and np.array_equal(mp.q, hmp.q) and np.all(np.diff(mp.t) > 0)
    assert mp.arrays["qm"].shape == (T, 38) and mp.meta["mapping"][0]["clip"]
    assert mp.meta["seconds"]["search_mapping"] > 0
    assert cr.kind == "CRITERIA" and cr.meta["scored"] == "HMP"
    for k in ("clr", "ps", "tv"):
        assert cr.arrays[k].shape == (T, 5) and np.all(np.isfinite(cr.arrays[k])) and k in cr.meta["seconds"]
    assert np.all((cr.arrays["clr"] >= 0) & (cr.arrays["clr"] <= 1))
    assert cr.arrays["tv_joint"].shape == (T, 32)
    assert ht.kind == "HMT-I" and ht.q.shape == (T, 38) and np.array_equal(ht.t, mp.t)
    assert set(np.unique(ht.arrays["rule"])) <= {0, 1, 2}
    rep = ht.meta["hmt1"]
    assert rep["frames"] == T and 0 <= rep["collision_frames"] <= T
    assert set(ht.meta["seconds"]) >= {"search_mapping", "clr", "ps", "tv", "blend"}
    # HMT-I is closer to the database than the HMP: mean PS over the components is higher
    assert main(["-q", "criteria", str(h), "-o", str(c1)]) == 0
    cr1 = artifacts.load(c1)
    assert cr1.meta["scored"] == "HMT-I"
    assert cr1.arrays["ps"].mean() > cr.arrays["ps"].mean()
    # the same seed gives the same bytes; blend running map and criteria itself gives the same HMT-I
    h2 = tmp_path / "hmt1b.npz"
    assert main(["-q", "blend", str(picking_hmp), "--mocap", cmu, "-o", str(h2)]) == 0
    assert np.array_equal(artifacts.load(h2).q, ht.q)
    fig = tmp_path / "fig7.png"
    assert main(["-q", "plot", str(c), "--compare", str(c1), "-o", str(fig)]) == 0 and fig.stat().st_size > 10_000


def test_bad_input_exits_2_with_one_line(picking_hmp, tmp_path, capsys):
    out = tmp_path / "x.npz"
    assert main(["criteria", str(picking_hmp), "-o", str(out)]) == 2    # an HMP has no timing to score
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "HMP" in err
    assert main(["blend", str(picking_hmp), "--mocap", "deepmimic", "--criteria", str(picking_hmp),
                 "-o", str(out)]) == 2
    assert main(["map", str(tmp_path / "missing.npz"), "--mocap", "deepmimic", "-o", str(out)]) == 2
    assert "no such file" in capsys.readouterr().err
    bad = tmp_path / "blend.yaml"
    bad.write_text("blend:\n  t2: 0.3\n  lamda: 1.0\n")
    assert main(["map", str(picking_hmp), "--mocap", "deepmimic", "--config", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "lamda" in err and "lambda" in err and str(bad) in err
    assert not out.exists()


def test_shipped_settings_are_the_defaults():
    s = settings_mod.load()
    assert s.source.endswith("configs/blend.yaml")
    import dataclasses
    assert dataclasses.replace(s, source="") == settings_mod.BlendSettings()


def test_settings_errors_name_the_key(tmp_path):
    p = tmp_path / "b.yaml"
    p.write_text("mapping:\n  slope: [1.3, 1.2]\n")
    with pytest.raises(ConfigError, match="slope"):
        settings_mod.load(p)
    p.write_text("criteria:\n  clr: {samples: 0}\n")
    with pytest.raises(ConfigError, match="samples"):
        settings_mod.load(p)
