"""The blend stages' settings, read once from ``configs/blend.yaml`` (or ``--config``) into
frozen dataclasses.  Every key is optional (a missing one keeps the default in the dataclass,
which the shipped YAML repeats); an unknown key, a wrong type or a value out of range is a
:class:`humo.errors.ConfigError` naming the file and the key."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from humo.blend.blender import BlendConfig
from humo.blend.criteria import ClearanceConfig, CriteriaConfig, TorqueConfig
from humo.blend.mapping import MappingConfig
from humo.blend.rule import RuleConfig
from humo.blend.similarity import SimilarityConfig
from humo.io.config import Node, read_yaml


def default_path() -> Path:
    return Path(__file__).resolve().parents[2] / "configs" / "blend.yaml"


@dataclass(frozen=True)
class BlendSettings:
    mapping: MappingConfig = field(default_factory=MappingConfig)
    criteria: CriteriaConfig = field(default_factory=CriteriaConfig)
    rule: RuleConfig = field(default_factory=RuleConfig)
    blend: BlendConfig = field(default_factory=BlendConfig)
    source: str = ""

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        return d


# YAML key -> dataclass field where they differ ("lambda" is a Python keyword).
_RENAME = {"lambda": "lam"}
_POSITIVE = {"nodes", "search_fps", "min_matches", "ends_per_clip", "max_segments", "samples", "max_frames",
             "sigma2", "travel_ratio", "effort_ratio"}


def _read(node: Node, cls, *, extra=None):
    fields = {f.name: f for f in dataclasses.fields(cls)}
    yaml_names = {next((k for k, v in _RENAME.items() if v == n), n) for n in fields}
    kids = node.mapping(yaml_names)
    values = {}
    for key, child in kids.items():
        name = _RENAME.get(key, key)
        default = getattr(cls(), name)
        if extra and name in extra:
            values[name] = extra[name](child)
        elif isinstance(default, bool):
            values[name] = child.boolean()
        elif isinstance(default, int):
            values[name] = child.integer(1 if name in _POSITIVE else 0)
        elif isinstance(default, float):
            lo = 1e-12 if name in _POSITIVE else 0.0
            values[name] = child.number(lo)
        elif isinstance(default, tuple):
            v = child.vector(len(default))
            values[name] = tuple(float(x) for x in v)
        else:  # pragma: no cover - every field is one of the above
            raise child.error("unsupported setting")
    return cls(**values)


def load(path: str | Path | None = None) -> BlendSettings:
    """Read the settings (default ``configs/blend.yaml``)."""
    p = Path(path) if path is not None else default_path()
    if path is None and not p.exists():
        return BlendSettings(source="(built-in defaults)")
    root = read_yaml(p)
    top = root.mapping(("mapping", "criteria", "blend"))
    mapping = _read(top["mapping"], MappingConfig) if "mapping" in top else MappingConfig()
    crit = CriteriaConfig()
    if "criteria" in top:
        c = top["criteria"].mapping(("clr", "ps", "tv"))
        crit = CriteriaConfig(
            clr=_read(c["clr"], ClearanceConfig) if "clr" in c else ClearanceConfig(),
            ps=_read(c["ps"], SimilarityConfig) if "ps" in c else SimilarityConfig(),
            tv=_read(c["tv"], TorqueConfig) if "tv" in c else TorqueConfig())
    rule, blend = RuleConfig(), BlendConfig()
    if "blend" in top:
        b = top["blend"]
        kids = b.mapping(("t1", "t2", "t3", "sigma2", "lambda", "eps", "smoothing"))
        r = {k: kids[k].number(0.0) for k in ("t1", "t2", "t3") if k in kids}
        rule = RuleConfig(**r)
        bl = {}
        if "sigma2" in kids:
            bl["sigma2"] = kids["sigma2"].number(1e-12)
        if "lambda" in kids:
            bl["lam"] = kids["lambda"].number(0.0)
        if "eps" in kids:
            bl["eps"] = kids["eps"].number(0.0)
        if "smoothing" in kids:
            bl["smoothing"] = kids["smoothing"].number(0.0)
        blend = BlendConfig(**bl)
    m = mapping
    if not 0 < m.slope[0] <= 1.0 <= m.slope[1]:
        raise top["mapping"].error(f"slope must be [low, high] with 0 < low <= 1 <= high, got {list(m.slope)}")
    if m.min_seconds > m.max_seconds:
        raise top["mapping"].error("min_seconds is larger than max_seconds")
    return BlendSettings(mapping, crit, rule, blend, str(p))
