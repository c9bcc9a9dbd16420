"""Postures: the one reader of a posture written as ``posture``, ``support``, ``root`` and
``joints`` in a YAML file, and the one check of a start or goal configuration.

The model's named postures (``configs/human38.yaml``), a scene's ``start`` and ``goal``,
``humo scene check``, ``humo scene goal`` and ``humo plan`` all go through this module, so
that a posture reads to the same configuration and passes or fails the same test everywhere.

Written form (degrees and metres)::

    posture: crouch              # a named posture of the model (scenes only; default stand)
    support: [lfoot, rfoot]      # contact groups on the floor (default: the named posture's)
    root: {x: 0.1, y: 0, z: auto, yaw: 30, pitch: 0, roll: 0}
    joints: {lfemur: {rx: -30, rz: -20}, rradius_rx: 40}   # by bone, or by DOF name

``z: auto`` (and a root without ``z``) puts the lowest support point on the floor.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from humo.io.config import Node, suggest
from humo.model.kinematics import contact_points
from humo.model.skeleton import _SLOTS, DOF, HumanModel, place_on_floor
from humo.motion.balance import com_margin

#: [m] The static CoM margin a start or goal must keep inside its support polygon.  The
#: planner's (PlannerConfig.margin): every configuration of the planned path keeps this
#: margin and the goal IK solves to it, so an endpoint asked for more would reject goals the
#: planner reaches and that ``humo scene goal`` gives; ``scene check`` used to ask 2 cm and so
#: failed goals that ``plan`` then planned.
COM_MARGIN = 0.01
#: [m] How far the lowest support point may lie from the floor: the IK's contact tolerance,
#: so that a goal the IK solves with the feet held on the floor counts as standing on it.
FLOOR_TOLERANCE = 1e-3
#: [m | deg] Root values a posture may give (the scene's world limit).
ROOT_LIMIT = 1e4
_ROOT_KEYS = ("x", "y", "z", "yaw", "pitch", "roll")
_LIMIT_TOL = 1e-9  # [rad | m] as HumanModel.within_limits


@dataclass(frozen=True, eq=False)
class Posture:
    """A configuration read from YAML: ``q`` (38,) [m | rad], read-only; ``support``: the
    contact groups on the floor; ``name``: the named posture it starts from ("" for none)."""

    q: np.ndarray
    support: tuple[str, ...]
    name: str = ""


def read(node: Node, model: HumanModel, *, floor_z: float = 0.0, named: bool = True,
         length_scale: float = 1.0, extra: tuple[str, ...] = ()) -> tuple[Posture, dict[str, Node]]:
    """Read one posture mapping into a :class:`Posture` within the joint limits.

    ``named``: the mapping may name a ``posture`` of ``model`` to start from (default
    ``stand``; a scene's start and goal); otherwise it starts from all zeros and must give its
    ``support`` (the model file's own postures).  ``floor_z`` [m]: the floor ``z: auto``
    stands on.  ``length_scale``: root x, y, z are multiplied by it (the model file writes them
    for its reference height).  ``extra``: further keys the caller reads itself (a goal's
    ``targets``); returns them as ``{key: Node}`` beside the posture.  Raises ConfigError
    naming the file and key: an unknown key, posture, contact or joint (with a "did you
    mean"), or a value outside the joint limits (naming the DOF and its limits).
    """
    keys = (["posture"] if named else []) + ["support", "root", "joints", *extra]
    c = node.mapping(keys, required=() if named else ["support"])
    q, support, name = np.zeros(DOF), (), ""
    if named:
        name = c["posture"].string(list(model.postures)) if "posture" in c else "stand"
        q, support = model.posture(name), model.posture_support[name]
    if "support" in c:
        support = tuple(s.string(list(model.contacts)) for s in c["support"].sequence())
    if not support:
        raise (c["support"] if "support" in c else node).error("at least one contact group must support the body")
    given: dict[int, Node] = {}  # DOF index -> the node that set it, for the limits error
    auto_z = True
    if "root" in c:
        r = c["root"].mapping(_ROOT_KEYS)
        for i, key in enumerate(_ROOT_KEYS):
            if key not in r or (key == "z" and r[key].value == "auto"):
                continue
            v = r[key].number(-ROOT_LIMIT, ROOT_LIMIT)
            q[i] = np.radians(v) if i >= 3 else v * length_scale
            given[i] = r[key]
            auto_z &= key != "z"
    if "joints" in c:
        given.update(joint_angles(model, c["joints"], q))
    if auto_z:
        q = place_on_floor(model, q, support, floor_z)
    bad = np.flatnonzero((q < model.lower - _LIMIT_TOL) | (q > model.upper + _LIMIT_TOL))
    if len(bad):
        raise _limits_error(model, node, given, q, bad)
    q.setflags(write=False)
    return Posture(q, support, name), {k: c[k] for k in extra if k in c}


def read_named(node: Node, model: HumanModel, length_scale: float) -> tuple[dict[str, np.ndarray], dict[str, tuple[str, ...]]]:
    """The model file's ``postures: {name: posture}`` -> ({name: q (38,)}, {name: support})."""
    postures, support = {}, {}
    for pname, pnode in node.items():
        p, _ = read(pnode, model, named=False, length_scale=length_scale)
        postures[pname], support[pname] = p.q, p.support
    return postures, support


def joint_angles(model: HumanModel, spec: Node, q: np.ndarray) -> dict[int, Node]:
    """Write ``{bone: {rx: deg, ...}}`` or ``{bone_rx: deg}`` from a YAML node into ``q``
    (38,) [rad], in place.  Returns {DOF index: the node that gave it}."""
    given = {}
    for key, node in spec.items():
        if key in model.dof_names:
            i = model.dof_names.index(key)
            q[i] = np.radians(node.number())
            given[i] = node
            continue
        if key not in model.body_names or key == "root":
            raise node.error(f"no joint {key!r}{suggest(key, list(model.body_names[1:]) + list(model.joint_names))}")
        bi = model.body_names.index(key)
        present = [sl for sl, d in zip(_SLOTS, model.body_dof[bi]) if d >= 0]
        for sl, vnode in node.mapping(present).items():
            i = int(model.body_dof[bi, _SLOTS.index(sl)])
            q[i] = np.radians(vnode.number())
            given[i] = vnode
    return given


def outside_limits(model: HumanModel, q: np.ndarray) -> tuple[str, ...]:
    """Names of the DOFs where q (38,) lies outside the joint limits."""
    q = np.asarray(q, float)
    bad = (q < model.lower - _LIMIT_TOL) | (q > model.upper + _LIMIT_TOL)
    return tuple(n for n, b in zip(model.dof_names, bad) if b)


def _limits_error(model, node: Node, given: Mapping[int, Node], q: np.ndarray, bad: np.ndarray):
    """One line: the first DOF outside its limits at the key that set it (the posture's
    mapping when it came from the named posture or from placing on the floor)."""
    i = int(bad[0])
    angle = i >= 3
    unit, f = ("deg", np.degrees) if angle else ("m", float)
    more = f" (also outside: {', '.join(model.dof_names[j] for j in bad[1:5])})" if len(bad) > 1 else ""
    where = given.get(i, node)
    return where.error(f"{model.dof_names[i]} = {float(f(q[i])):.6g} {unit} is outside its joint limits "
                       f"[{float(f(model.lower[i])):.6g}, {float(f(model.upper[i])):.6g}] {unit}{more}")


# -- the start / goal check ----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class EndpointCheck:
    """What :func:`check` found for one configuration standing on ``support``.

    ``outside``: DOFs outside the joint limits; ``com_margin`` [m] (nan without support) and
    the ``need``-ed margin [m]; ``floor_gap`` [m]: lowest support point minus the floor (nan
    when no floor was given); ``hits``: (capsule, obstacle | "floor" | capsule, depth [m])
    when in collision; ``clearance`` [m]: the collision margin asked (0: only touching
    counts), ``close``: the contacts at that margin when the configuration is free but
    within it."""

    label: str
    support: tuple[str, ...]
    outside: tuple[str, ...]
    com_margin: float
    need: float
    floor_gap: float
    collides: bool
    hits: tuple[tuple[str, str, float], ...] = ()
    clearance: float = 0.0
    too_close: bool = False
    close: tuple[tuple[str, str, float], ...] = ()

    @property
    def within_limits(self) -> bool:
        return not self.outside

    @property
    def on_floor(self) -> bool:
        return bool(np.isnan(self.floor_gap) or abs(self.floor_gap) <= FLOOR_TOLERANCE)

    @property
    def balanced(self) -> bool:
        """Statically balanced: the CoM margin kept, and the support on the floor."""
        return bool((np.isnan(self.com_margin) or self.com_margin >= self.need - 1e-6) and self.on_floor)

    @property
    def ok(self) -> bool:
        return self.within_limits and self.balanced and not self.collides and not self.too_close

    def problem(self) -> str:
        """The first failure as one sentence ("" when ok), in the order limits, balance,
        collision, margin (what ``humo plan`` stops with)."""
        who = f"the {self.label} configuration"
        if self.outside:
            return f"{who} is outside the joint limits at {', '.join(self.outside[:4])}"
        if not np.isnan(self.com_margin) and self.com_margin < self.need - 1e-6:
            return (f"{who} is not statically balanced (CoM margin {1000 * self.com_margin:.0f} mm, "
                    f"need {1000 * self.need:.0f} mm)")
        if not self.on_floor:
            return (f"{who} does not stand on the floor: its lowest support point is "
                    f"{1000 * self.floor_gap:.1f} mm from it (at most {1000 * FLOOR_TOLERANCE:.0f} mm)")
        if self.collides:
            what = "; ".join(f"{a} meets {b}" + (f" ({1000 * d:.0f} mm deep)" if d else "") for a, b, d in self.hits[:3])
            return f"{who} is in collision" + (f": {what}" if what else "")
        if self.too_close:
            return (f"{who} is within the planner's {1000 * self.clearance:.0f} mm margin of a collision, so no "
                    f"search can reach it: " + ("; ".join(f"{a} meets {b}" for a, b, _ in self.close[:3])
                                                or "contact at the margin"))
        return ""


def check(model: HumanModel, checker, label: str, q: np.ndarray, support, *, margin: float = COM_MARGIN,
          floor_z: float | None = None, clearance: float = 0.0) -> EndpointCheck:
    """Check a start or goal configuration q (38,) standing on ``support``: joint limits,
    static balance (CoM margin >= ``margin`` [m]; the lowest support point within
    FLOOR_TOLERANCE of ``floor_z`` [m] when given), collision (``checker``: any object with
    ``in_collision`` and ``explain``, a :class:`humo.collision.Checker`), and, when
    ``clearance`` [m] > 0, no collision with every capsule inflated by it (the planner's
    search margin, which a goal must keep)."""
    q = np.asarray(q, float)
    support = tuple(support)
    m = float(com_margin(model, q, support)) if support else float("nan")
    gap = float("nan")
    if floor_z is not None and support:
        gap = min(float(contact_points(model, q, s)[:, 2].min()) for s in support) - floor_z
    collides = bool(np.asarray(checker.in_collision(q[None], support=support))[0])
    hits = tuple(checker.explain(q, support=support)) if collides else ()
    too_close, close = False, ()
    if clearance > 0 and not collides:
        too_close = bool(np.asarray(checker.in_collision(q[None], support=support, margin=clearance))[0])
        close = tuple(checker.explain(q, support=support, margin=clearance)) if too_close else ()
    return EndpointCheck(label, support, outside_limits(model, q), m, float(margin), gap, collides, hits,
                         float(clearance), too_close, close)
