"""Hypothesis fuzzing of every reader: mutated files either read or raise MocapError, never
anything else."""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from helpers import mutated
from mocap_helpers import TINY_ASF, TINY_BVH, tiny_amc, tiny_deepmimic

from humo.errors import MocapError
from humo.mocap import read_amc, read_asf, read_bvh, read_deepmimic
from humo.mocap.source import Motion

ALPHABET = "0123456789.-+eE \t\n{}:#()[],\"abcxyzXYZ_"
#: HUMO_FUZZ_EXAMPLES=5000 for a deeper run than the suite's.
EXAMPLES = int(os.environ.get("HUMO_FUZZ_EXAMPLES", "120"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])




def _try(fn):
    try:
        out = fn()
    except MocapError:
        return None
    assert isinstance(out, Motion) or out is not None
    return out


@SETTINGS
@given(text=mutated(TINY_ASF, ALPHABET))
def test_fuzz_asf(text):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "f.asf"
        p.write_text(text)
        _try(lambda: read_asf(p))


@SETTINGS
@given(text=mutated(tiny_amc(4), ALPHABET))
def test_fuzz_amc(text):
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "f.asf").write_text(TINY_ASF)
        p = Path(d) / "f_01.amc"
        p.write_text(text)
        m = _try(lambda: read_amc(p))
        if m is not None:
            assert m.local.shape[1:] == (4, 3, 3) and m.n_frames >= 1


@SETTINGS
@given(text=mutated(TINY_BVH, ALPHABET))
def test_fuzz_bvh(text):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "f.bvh"
        p.write_text(text)
        m = _try(lambda: read_bvh(p))
        if m is not None:
            assert m.n_frames >= 1 and m.local.shape[2:] == (3, 3)


@SETTINGS
@given(text=mutated(tiny_deepmimic(3), ALPHABET))
def test_fuzz_deepmimic_text(text):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "f.txt"
        p.write_text(text)
        _try(lambda: read_deepmimic(p))


json_values = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=5),
                           lambda kids: st.lists(kids, max_size=6) | st.dictionaries(st.text(max_size=6), kids, max_size=4),
                           max_leaves=30)


@SETTINGS
@given(frames=st.one_of(json_values, st.lists(st.lists(st.floats(allow_nan=True, allow_infinity=True) | st.integers(),
                                                       min_size=44, max_size=44), min_size=1, max_size=4)))
def test_fuzz_deepmimic_structure(frames):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "f.txt"
        p.write_text(json.dumps({"Loop": "wrap", "Frames": frames}))
        _try(lambda: read_deepmimic(p))


@settings(max_examples=EXAMPLES // 2, deadline=None)
@given(data=st.binary(max_size=400))
def test_fuzz_binary_garbage(data):
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "g.asf").write_bytes(data)
        (Path(d) / "g_01.amc").write_bytes(data)
        (Path(d) / "g.bvh").write_bytes(data)
        (Path(d) / "g.txt").write_bytes(data)
        _try(lambda: read_asf(Path(d) / "g.asf"))
        _try(lambda: read_amc(Path(d) / "g_01.amc"))
        _try(lambda: read_bvh(Path(d) / "g.bvh"))
        _try(lambda: read_deepmimic(Path(d) / "g.txt"))
