"""The blend stages' settings, read once from ``configs/blend.yaml`` (or ``--config``) into
frozen dataclasses.  Every key is optional (a missing one keeps the default in the dataclass,
which the shipped YAML repeats); an unknown key, a wrong type or a value out of range is a
:class:`humo.errors.ConfigError` naming the file and the key."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from humo.blend.blender import BlendConfig
from humo.blend.criteria import ClearanceConfig, CriteriaConfig, TorqueConfig
from humo.blend.mapping import MappingConfig
from humo.blend.rule import RuleConfig
from humo.blend.similarity import SimilarityConfig
from humo.io.config import Node, read_yaml, scalar_names, scalar_values


def default_path() -> Path:
    return Path(__file__).resolve().parents[2] / "configs" / "blend.yaml"


@dataclass(frozen=True)
class BlendSettings:
    mapping: MappingConfig = field(default_factory=MappingConfig)
    criteria: CriteriaConfig = field(default_factory=CriteriaConfig)
    rule: RuleConfig = field(default_factory=RuleConfig)
    blend: BlendConfig = field(default_factory=BlendConfig)
    source: str = ""


# YAML key -> dataclass field where they differ ("lambda" is a Python keyword).
_RENAME = {"lambda": "lam"}
_POSITIVE = {"nodes", "search_fps", "min_matches", "ends_per_clip", "max_segments", "samples", "max_frames",
             "sigma2", "travel_ratio", "effort_ratio"}


def _read(node: Node, cls):
    kids = node.mapping(scalar_names(cls, _RENAME))
    return cls(**scalar_values(kids, cls, rename=_RENAME, positive=_POSITIVE))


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
    if "blend" in top:  # one section for the rule's thresholds and the blender's weights
        kids = top["blend"].mapping(scalar_names(RuleConfig) + scalar_names(BlendConfig, _RENAME))
        rule = RuleConfig(**scalar_values(kids, RuleConfig))
        blend = BlendConfig(**scalar_values(kids, BlendConfig, rename=_RENAME, positive=_POSITIVE))
    m = mapping
    if not 0 < m.slope[0] <= 1.0 <= m.slope[1]:
        raise top["mapping"].error(f"slope must be [low, high] with 0 < low <= 1 <= high, got {list(m.slope)}")
    if m.min_seconds > m.max_seconds:
        raise top["mapping"].error("min_seconds is larger than max_seconds")
    return BlendSettings(mapping, crit, rule, blend, str(p))
