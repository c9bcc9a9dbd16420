"""Joint maps: which source joint drives which humo body, and how the two rest poses differ.

A joint map is a YAML file (built-in ones live in ``humo/mocap/jointmaps/``)::

    name: daz
    description: CMU BVH conversion with Daz/Poser names
    formats: [bvh]            # readers it applies to: asf, bvh, deepmimic
    axes: cmu                 # source axes: cmu (x left, y up, z forward), deepmimic
                              # (x forward, y up, z right) or a 3x3 source->humo matrix
    detect: [hip, abdomen, lThigh, lShin]   # all present => this map fits a file
    bodies:                   # humo body -> source joint
      root:    {joint: hip}
      lfemur:  {joint: lThigh, to: lShin}
      lfoot:   {joint: lFoot, to: end, rest: auto}
      lwrist:  {joint: lHand, rest: inherit}
    report:                   # extra source segments to compare with a humo body
      lhand: {body: lwrist, from: lhand, to: end}

Per body: ``joint`` (required) gives the body's world orientation; the *segment* ``from``
(default: the joint) -> ``to`` gives its bone direction, for the rest compensation and the
accuracy report.  ``to`` is a joint name (its position), ``NAME.end`` (that joint's segment
end) or ``end`` (the ``from`` joint's segment end).  ``rest`` is the rest-pose compensation
O (the humo body's orientation when the source stands in its rest pose), one of

- ``auto`` (default with ``to``): the rotation that turns humo's rest bone direction onto the
  source's rest segment; where the body's humo child is a hinge and the source knows the
  matching hinge axis, the hinges are aligned too (TRIAD), so the hinge keeps its meaning;
- ``inherit`` (default without ``to``): the parent body's compensation (a rigid continuation,
  e.g. a foot that is flat in both rest poses);
- ``none``: identity;
- ``[z, y, x]``: explicit Z-Y-X Euler angles in degrees, humo axes.

``aim: true`` turns the body's target by the smallest rotation that lays its bone along the
segment in every frame (twist still from ``joint``): for a humo body that stands for a chain
of source bones, e.g. lowerneck for CMU's lowerneck + upperneck + head.

``tip: [x, y, z]`` (with ``to: NAME.end``): the segment ends at this point of NAME's frame
[source units] instead of NAME's own end, for a joint whose file gives no end along its bone
(a BVH head whose first child is an eye).

Bodies left out keep their joint angles at zero (rigid with their parent).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import numpy as np

from humo.errors import ConfigError, MocapError
from humo.io.config import read_yaml, suggest
from humo.mocap.deepmimic import DEEPMIMIC_AXES
from humo.mocap.source import CMU_AXES, Skeleton
from humo.model.rotations import euler_zyx_to_matrix

BUILTIN_DIR = Path(__file__).resolve().parent / "jointmaps"
FORMATS = ("asf", "bvh", "deepmimic")
_AXES_BY_NAME = {"cmu": CMU_AXES, "deepmimic": DEEPMIMIC_AXES}
LEG_BODIES = ("lfemur", "ltibia", "rfemur", "rtibia")


@dataclass(frozen=True)
class BodyMap:
    """Names are tuples of alternatives: the first one the file has is used."""

    joint: tuple[str, ...]
    frm: tuple[str, ...]
    to: tuple[str, ...] | None   # None: no segment
    rest: str | np.ndarray       # "auto" | "inherit" | "none" | (3, 3) rotation (humo axes)
    aim: bool = False            # turn the body so its bone follows the segment exactly
    tip: np.ndarray | None = None  # (3,) the segment's end in the ``to`` joint's frame [source units]


@dataclass(frozen=True)
class JointMap:
    name: str
    description: str
    formats: tuple[str, ...]
    axes: np.ndarray                      # (3, 3) source -> humo
    detect: tuple[str, ...]
    bodies: Mapping[str, BodyMap]
    report: Mapping[str, tuple[str, tuple[str, ...], tuple[str, ...]]]  # name -> (body, from, to)
    source: str = ""

    def fits(self, skeleton: Skeleton) -> bool:
        names = set(skeleton.names)
        return all(n in names for n in self.detect)


def load_joint_map(spec: str | Path, model=None) -> JointMap:
    """A joint map from a built-in name (``cmu``, ``daz``, ``motionbuilder``, ``3dsmax``,
    ``deepmimic``) or a YAML path.  ``model`` checks the body names (default model if None).

    A built-in name always means the built-in map, whatever the working directory holds (a
    folder called ``cmu`` next to the user must not hide it); a user's map is a path with a
    suffix (``mymap.yaml``).  Raises :class:`ConfigError` listing the built-in names.
    """
    spec_s = str(spec)
    names = builtin_names()
    if isinstance(spec, str) and spec_s in names:
        path = BUILTIN_DIR / f"{spec_s}.yaml"
    else:
        path = Path(spec)
        if not path.suffix:
            raise ConfigError(f"no built-in joint map {spec_s!r}{suggest(spec_s, names)}; built-in maps: "
                              f"{', '.join(names)}; a map file is a path ending in .yaml")
        if not path.is_file():
            raise ConfigError(f"{path}: no such joint map file (built-in maps: {', '.join(names)})")
    if model is None:
        from humo import model as model_mod

        model = model_mod.load()
    root = read_yaml(path)
    top = root.mapping(["name", "description", "formats", "axes", "detect", "bodies", "report"],
                       required=["name", "axes", "detect", "bodies"])
    name = top["name"].string()
    formats = tuple(n.string(FORMATS) for n in top["formats"].sequence()) if "formats" in top else FORMATS
    ax_node = top["axes"]
    if isinstance(ax_node.value, str):
        axes = _AXES_BY_NAME[ax_node.string(list(_AXES_BY_NAME))].copy()
    else:
        axes = ax_node.matrix(3)
        if axes.shape != (3, 3) or not np.allclose(axes @ axes.T, np.eye(3), atol=1e-6) or np.linalg.det(axes) < 0:
            raise ax_node.error("axes must be a 3x3 rotation matrix (source -> humo)")
    detect = tuple(n.string() for n in top["detect"].sequence())
    bodies = {}
    for bname, bnode in top["bodies"].items():
        if bname not in model.body_names:
            raise bnode.error(f"no humo body {bname!r}{suggest(bname, model.body_names)}")
        if bnode.value is None:
            continue
        b = bnode.mapping(["joint", "from", "to", "rest", "aim", "tip"], required=["joint"])
        joint = _names(b["joint"])
        frm = _names(b["from"]) if "from" in b else joint
        to = _names(b["to"]) if "to" in b else None
        if "rest" in b:
            rn = b["rest"]
            if isinstance(rn.value, str):
                rest = rn.string(["auto", "inherit", "none"])
                if rest == "auto" and to is None:
                    raise rn.error("rest: auto needs a segment ('to')")
            else:
                rest = euler_zyx_to_matrix(np.radians(rn.vector(3)))
        else:
            rest = "auto" if to is not None else "inherit"
        aim = b["aim"].boolean() if "aim" in b else False
        if aim and to is None:
            raise b["aim"].error("aim needs a segment ('to')")
        tip = None
        if "tip" in b:
            if to is None or not all(t.endswith(".end") for t in to):
                raise b["tip"].error("tip replaces a joint's segment end: it needs 'to: NAME.end'")
            tip = b["tip"].vector(3)
        bodies[bname] = BodyMap(joint, frm, to, rest, aim, tip)
    if "root" not in bodies:
        raise top["bodies"].error("the map must drive the humo body 'root'")
    missing = [b for b in LEG_BODIES if b not in bodies or bodies[b].to is None]
    if missing:
        raise top["bodies"].error(f"bodies {', '.join(missing)} need a segment ('to'): the leg length scales "
                                  "the root path")
    report = {}
    if "report" in top:
        for rname, rnode in top["report"].items():
            r = rnode.mapping(["body", "from", "to"], required=["body", "from", "to"])
            report[rname] = (r["body"].string(model.body_names), _names(r["from"]), _names(r["to"]))
    return JointMap(name, top["description"].string() if "description" in top else "", formats, axes, detect,
                    MappingProxyType(bodies), MappingProxyType(report), str(path))


def builtin_names() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.yaml"))


_CACHE: dict = {}


def builtin_maps(model=None) -> list[JointMap]:
    """The built-in maps, read once per model."""
    key = (getattr(model, "sha256", None), tuple(getattr(model, "body_names", ())))
    if key not in _CACHE:
        _CACHE[key] = [load_joint_map(n, model) for n in builtin_names()]
    return _CACHE[key]


def detect_map(skeleton: Skeleton, path: str | Path, model=None) -> JointMap:
    """The built-in map whose ``detect`` names the skeleton holds (the most specific wins).
    Raises :class:`MocapError` naming the file when none fits."""
    fits = [m for m in builtin_maps(model) if skeleton.kind in m.formats and m.fits(skeleton)]
    if not fits:
        some = ", ".join(skeleton.names[:8])
        raise MocapError(f"{path}: no built-in joint map fits its joint names ({some}, ...); known namings: "
                         f"{', '.join(builtin_names())}; give one with --joint-map FILE.yaml")
    return max(fits, key=lambda m: len(m.detect))


# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Segment:
    """A source segment: from joint ``a`` to joint ``b`` (+ b's tail when ``b_tail``; the
    point ``tip`` (3,) of b's frame instead of its tail when given)."""

    a: int
    b: int
    b_tail: bool
    tip: tuple[float, float, float] | None = None

    def _end(self, tail: np.ndarray) -> np.ndarray:
        return tail[self.b] if self.tip is None else np.asarray(self.tip)

    def rest_vector(self, rest_pos: np.ndarray, tail: np.ndarray) -> np.ndarray:
        v = rest_pos[self.b] - rest_pos[self.a]
        return v + self._end(tail) if self.b_tail else v

    def world_vector(self, R: np.ndarray, p: np.ndarray, tail: np.ndarray) -> np.ndarray:
        """R (T, J, 3, 3), p (T, J, 3) -> (T, 3) (source axes)."""
        v = p[:, self.b] - p[:, self.a]
        if self.b_tail:
            v = v + R[:, self.b] @ self._end(tail)
        return v


def segment(skeleton: Skeleton, frm: tuple[str, ...], to: tuple[str, ...], where: str, map_name: str = "",
            tip: np.ndarray | None = None) -> Segment:
    """Resolve ``from``/``to`` names against a skeleton (``tip``: see :class:`Segment`).
    Raises :class:`MocapError`."""
    a = joint_index(skeleton, frm, where, map_name)
    names = set(skeleton.names)
    for t in to:
        if t == "end":
            return Segment(a, a, True)
        if t.endswith(".end") and t[:-4] in names:
            return Segment(a, skeleton.index(t[:-4]), True, None if tip is None else tuple(map(float, tip)))
        if t in names:
            return Segment(a, skeleton.index(t), False)
    raise MocapError(f"{where}: {_label(map_name)}'s segment end {' or '.join(to)!r} is not a joint of the file"
                     f"{_suggest(to[0].removesuffix('.end'), skeleton.names)}")


def joint_index(skeleton: Skeleton, names: tuple[str, ...], where: str, map_name: str = "") -> int:
    """Index of the first of ``names`` the skeleton has.  Raises :class:`MocapError`."""
    for n in names:
        if n in skeleton.names:
            return skeleton.index(n)
    raise MocapError(f"{where}: {_label(map_name)} names joint {' or '.join(names)!r}, which the file does not have"
                     f"{_suggest(names[0], skeleton.names)}")


def _label(map_name: str) -> str:
    return f"the joint map {map_name!r}" if map_name else "the joint map"


def _suggest(name: str, names) -> str:
    """A "did you mean", or the first few of the file's joints."""
    hint = suggest(name, names)
    if "did you mean" in hint or len(names) <= 10:
        return hint
    return f"; the file's joints: {', '.join(names[:10])}, ... ({len(names)} in all)"


def _names(node) -> tuple[str, ...]:
    """A name or a list of alternative names."""
    if isinstance(node.value, list):
        out = tuple(n.string() for n in node.sequence())
        if not out:
            raise node.error("expected a name or a non-empty list of names")
        return out
    return (node.string(),)
