"""Strict YAML reading: one pass from text to checked values, with errors that name the file,
the key path and what was expected.

Every loader (model, scene, configs) goes through :class:`Node`, so that an unknown key gets a
"did you mean", a wrong type names the type wanted, and NaN or inf never slips through.
"""
from __future__ import annotations

import difflib
import math
import re
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from humo.errors import ConfigError


#: A YAML file larger than this is refused unread: humo's scenes and configs are a few KB,
#: and PyYAML takes about 10 s and 170 MB per MB of text.
MAX_YAML_BYTES = 1 * 2**20
#: Deepest nesting of mappings and lists (the scenes need 5; PyYAML recurses per level).
MAX_YAML_DEPTH = 50


def read_yaml(path: str | Path) -> "Node":
    """Parse ``path`` into a :class:`Node` at the document root.  ConfigError for a file
    that is missing, larger than MAX_YAML_BYTES, not UTF-8, not YAML, or nested deeper than
    MAX_YAML_DEPTH."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_YAML_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a folder, not a YAML file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    if len(raw) > MAX_YAML_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_YAML_BYTES // 2**20} MB; not a humo YAML file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ConfigError(f"{path}: line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
                          f"{exc.start}); is this a YAML file?") from None
    if "\0" in text:
        raise ConfigError(f"{path}: holds NUL characters; is this a YAML file?")
    try:
        data = yaml.load(text, Loader=_StrictLoader)
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply (at most {MAX_YAML_DEPTH} levels)") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}:{where} invalid YAML: {problem}") from None
    if data is None:
        data = {}
    return Node(data, path, "")


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice in one mapping (PyYAML keeps the last one
    silently, which would hide a typo-level mistake in a scene), and nesting deeper than
    MAX_YAML_DEPTH (PyYAML recurses once per level: 500 levels are a RecursionError)."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels",
                                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _construct_mapping(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:  # the keys written here; keys merged in by << may be overridden
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first at line {seen[key] + 1})", key_node.start_mark)
        seen[key] = key_node.start_mark.line
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


_NUMBER_TEXT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


class Node:
    """A value inside a YAML document, with its file and key path for error messages."""

    def __init__(self, value: Any, file: Path, keypath: str):
        self.value = value
        self.file = file
        self.keypath = keypath

    # -- errors ---------------------------------------------------------------------------
    def error(self, message: str) -> ConfigError:
        where = self.keypath or "<document>"
        return ConfigError(f"{self.file}: {where}: {message}")

    def child(self, key: str | int) -> "Node":
        sep = "" if not self.keypath else "."
        kp = f"{self.keypath}[{key}]" if isinstance(key, int) else f"{self.keypath}{sep}{key}"
        return Node(self.value[key], self.file, kp)

    # -- mappings -------------------------------------------------------------------------
    def mapping(self, allowed: Iterable[str], required: Iterable[str] = ()) -> dict[str, "Node"]:
        """Check this is a mapping with only ``allowed`` keys and all ``required`` ones."""
        if not isinstance(self.value, dict):
            raise self.error(f"expected a mapping, got {_type_name(self.value)}")
        allowed = list(allowed)
        for key in self.value:
            if not isinstance(key, str):
                raise self.error(f"keys must be strings, got {key!r}")
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else f"; expected one of {', '.join(sorted(allowed))}"
                raise self.error(f"unknown key {key!r}{hint}")
        for key in required:
            if key not in self.value:
                raise self.error(f"missing required key {key!r}")
        return {k: self.child(k) for k in self.value}

    def items(self) -> list[tuple[str, "Node"]]:
        """A mapping with free-form keys (names): (key, child) pairs in file order."""
        if not isinstance(self.value, dict):
            raise self.error(f"expected a mapping, got {_type_name(self.value)}")
        return [(str(k), self.child(k)) for k in self.value]

    def sequence(self) -> list["Node"]:
        if not isinstance(self.value, list):
            raise self.error(f"expected a list, got {_type_name(self.value)}")
        return [self.child(i) for i in range(len(self.value))]

    # -- scalars --------------------------------------------------------------------------
    def number(self, lo: float = -math.inf, hi: float = math.inf) -> float:
        v = self.value
        if isinstance(v, str) and _NUMBER_TEXT.match(v):
            raise self.error(f"expected a number, got the string {v!r}: YAML reads an exponent without a "
                             f"dot and a sign as text; write {float(v):.1e}")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(f"expected a number, got {_type_name(v)}")
        v = float(v)
        if not math.isfinite(v):
            raise self.error(f"expected a finite number, got {v}")
        if not lo <= v <= hi:
            raise self.error(f"expected a number in [{lo}, {hi}], got {v}")
        return v

    def integer(self, lo: int = -(2**63), hi: int = 2**63 - 1) -> int:
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(f"expected an integer, got {_type_name(v)}")
        if not lo <= v <= hi:
            raise self.error(f"expected an integer in [{lo}, {hi}], got {v}")
        return int(v)

    def string(self, choices: Iterable[str] | None = None) -> str:
        v = self.value
        if not isinstance(v, str):
            raise self.error(f"expected a string, got {_type_name(v)}")
        if choices is not None:
            choices = list(choices)
            if v not in choices:
                close = difflib.get_close_matches(v, choices, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise self.error(f"{v!r} is not one of {', '.join(choices)}{hint}")
        return v

    def boolean(self) -> bool:
        if not isinstance(self.value, bool):
            raise self.error(f"expected true or false, got {_type_name(self.value)}")
        return self.value

    def vector(self, n: int | None = None) -> np.ndarray:
        """A list of finite numbers, of length ``n`` when given -> (n,) float64."""
        items = self.sequence()
        if n is not None and len(items) != n:
            raise self.error(f"expected a list of {n} numbers, got {len(items)}")
        return np.array([it.number() for it in items], dtype=float)

    def matrix(self, cols: int) -> np.ndarray:
        """A list of lists of ``cols`` numbers -> (rows, cols) float64."""
        rows = self.sequence()
        if not rows:
            raise self.error("expected a non-empty list")
        return np.stack([r.vector(cols) for r in rows])


def scalar_names(cls, rename: dict[str, str] | None = None) -> list[str]:
    """The YAML names of a frozen dataclass's scalar fields (bool, int, float, tuple of
    floats); ``rename`` maps YAML names to field names where they differ."""
    import dataclasses

    back = {v: k for k, v in (rename or {}).items()}
    default = cls()
    return [back.get(f.name, f.name) for f in dataclasses.fields(cls)
            if isinstance(getattr(default, f.name), (bool, int, float, tuple))]


def scalar_values(kids: dict[str, "Node"], cls, *, rename: dict[str, str] | None = None,
                  positive: Iterable[str] = (), bounds: dict | None = None) -> dict:
    """Checked values {field: value} of the children ``kids`` (YAML name -> Node) that are
    scalar fields of dataclass ``cls``, typed by the field's default: numbers >= 0, > 0 for
    the fields in ``positive`` (integers >= 1), within ``bounds[field] = (lo, hi)`` when
    given; a tuple default takes a list of as many numbers."""
    rename, positive, bounds = rename or {}, set(positive), bounds or {}
    default = cls()
    values = {}
    for key, child in kids.items():
        name = rename.get(key, key)
        if not hasattr(default, name):
            continue
        d = getattr(default, name)
        if isinstance(d, bool):
            values[name] = child.boolean()
        elif isinstance(d, int):
            lo, hi = bounds.get(name, (1 if name in positive else 0, 2 ** 63 - 1))
            values[name] = child.integer(lo, hi)
        elif isinstance(d, float):
            lo, hi = bounds.get(name, (1e-12 if name in positive else 0.0, math.inf))
            values[name] = child.number(lo, hi)
        elif isinstance(d, tuple):
            values[name] = tuple(float(x) for x in child.vector(len(d)))
    return values


def suggest(name: str, choices: Iterable[str]) -> str:
    """'; did you mean X?' for the closest of ``choices``, or a list of them."""
    choices = list(choices)
    close = difflib.get_close_matches(name, choices, n=1)
    if close:
        return f"; did you mean {close[0]!r}?"
    return f"; available: {', '.join(choices)}"


def _type_name(v: Any) -> str:
    if v is None:
        return "nothing (null)"
    return {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
            int: "an integer", float: "a number"}.get(type(v), type(v).__name__)
