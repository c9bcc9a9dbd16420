"""CMU's original format: Acclaim ASF skeletons and AMC motions.

ASF (skeleton): ``:units`` (mass, length scale, angle unit), ``:root`` (channel order, axis
order, preset position and orientation), ``:bonedata`` (per bone: direction, length, ``axis
ax ay az ORDER``, dof list, limits), ``:hierarchy``.  AMC (motion): a frame number, then one
line per bone that has dofs, ``name v1 v2 ...`` in the bone's dof order.

Conventions (Acclaim spec and the CMU/VICON documentation; proved by a test against the
same take's BVH conversion):

- A stored length divided by ``:units length`` is inches; metres = stored x 0.0254 / length.
- A bone's frame C comes from its ``axis`` line, the rotations applied in the order the
  letters give (``XYZ``: x first, so C = Rz Ry Rx).  An AMC rotation M is built the same way
  from the dof order (``rx ry rz``: M = Rz Ry Rx) and acts as C M C^-1 in the parent's frame.
- The root's rotation channels turn about fixed global axes in the order of ``:root order``.

Parsing is vectorised: a well-formed AMC is read as one token array; only a file that breaks
the regular layout goes through the line-by-line parser, which names the line at fault.
Frames with missing bones or non-finite values (``nan``, ``1.#IND``) are *broken*: they are
reported (``Motion.broken`` and a warning naming them) and filled from the previous good frame.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from humo.errors import MocapError
from humo.mocap import source as src
from humo.mocap.amcframes import amc_fast, amc_header, amc_slow, amc_truncation
from humo.mocap.source import Motion, Skeleton, fill_broken, where
from humo.mocap.text import implausible, number, read_lines

log = logging.getLogger(__name__)

_AXES = {"x": 0, "y": 1, "z": 2}
_ROT_DOFS = ("rx", "ry", "rz")
CMU_FPS = 120.0


@dataclass(frozen=True, eq=False)
class Bone:
    name: str
    direction: np.ndarray       # (3,) unit, source axes
    length: float               # stored units
    axis: np.ndarray            # (3,) axis angles [rad], x y z
    axis_order: str             # e.g. "xyz": x applied first
    dofs: tuple[str, ...]       # e.g. ("rx", "ry", "rz")
    limits: np.ndarray          # (len(dofs), 2) [rad]; +-inf where open
    line: int                   # line of the bone's ``begin`` in the ASF


@dataclass(frozen=True, eq=False)
class AsfSkeleton:
    """A parsed ASF.  ``skeleton`` is the generic form (joint 0 = root, then the bones in
    hierarchy order); ``C`` (J, 3, 3) the joint frames; ``bones`` indexed like ``skeleton``
    from joint 1 on."""

    path: str
    name: str
    length_scale: float
    degrees: bool
    root_order: tuple[str, ...]          # e.g. ("tx", "ty", "tz", "rx", "ry", "rz")
    root_axis_order: str
    root_position: np.ndarray            # (3,) stored units
    root_orientation: np.ndarray         # (3,) [rad]
    bones: tuple[Bone, ...]              # (J - 1,) in skeleton order
    skeleton: Skeleton
    C: np.ndarray                        # (J, 3, 3)

    @property
    def unit(self) -> float:
        """Metres per stored length unit."""
        return 0.0254 / self.length_scale

    def bone(self, name: str) -> Bone:
        return self.bones[self.skeleton.index(name) - 1]


def euler_in_order(angles: np.ndarray, order: str) -> np.ndarray:
    """Rotation from per-axis angles (..., 3) [x, y, z], applied in ``order`` (first letter
    first), so "xyz" gives Rz Ry Rx.  -> (..., 3, 3)."""
    from humo.mocap.rotfit import elementary

    R = None
    for ch in order:
        E = elementary(_AXES[ch], angles[..., _AXES[ch]])
        R = E if R is None else E @ R
    return R


# ------------------------------------------------------------------------------------------
# ASF
# ------------------------------------------------------------------------------------------
def read_asf(path: str | Path) -> AsfSkeleton:
    """Parse an ASF skeleton file.  Raises :class:`MocapError` naming the file and line."""
    path = Path(path)
    lines = read_lines(path)
    section = None
    name = ""
    length_scale, degrees = 1.0, True
    root = {"order": None, "axis": "xyz", "position": np.zeros(3), "orientation": np.zeros(3)}
    bones: list[dict] = []
    cur: dict | None = None
    last_key = None
    hierarchy: list[tuple[int, list[str]]] = []
    in_hier = False
    for ln, raw in enumerate(lines, 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.split()
        if tok[0].startswith(":"):
            key = tok[0][1:].lower()
            section = key
            if cur is not None:
                raise MocapError(where(path, ln) + f"bone {cur.get('name', '?')!r} has no 'end'")
            if key == "name" and len(tok) > 1:
                name = tok[1]
            elif key in ("units", "root", "bonedata", "hierarchy", "documentation", "version", "name"):
                pass
            else:
                log.debug("%s:%d: ignoring section %s", path, ln, tok[0])
            continue
        if section == "units":
            _need(len(tok) >= 2, path, ln, f"expected 'key value' in :units, got {line!r}")
            if tok[0].lower() == "length":
                length_scale = number(tok[1], path, ln)
                _need(length_scale > 0, path, ln, "length scale must be positive")
            elif tok[0].lower() == "angle":
                unit = tok[1].lower()
                _need(unit in ("deg", "rad", "degree", "degrees", "radian", "radians"), path, ln,
                      f"angle unit must be deg or rad, got {tok[1]!r}")
                degrees = unit.startswith("deg")
        elif section == "root":
            k = tok[0].lower()
            if k == "order":
                order = tuple(t.lower() for t in tok[1:])
                _need(len(order) > 0 and all(o in ("tx", "ty", "tz", "rx", "ry", "rz") for o in order)
                      and len(set(order)) == len(order), path, ln,
                      f"root order must list distinct TX TY TZ RX RY RZ channels, got {' '.join(tok[1:])!r}")
                root["order"] = order
            elif k == "axis":
                _need(len(tok) == 2, path, ln, "root axis must be one order such as XYZ")
                root["axis"] = _axis_order(tok[1], path, ln)
            elif k in ("position", "orientation"):
                _need(len(tok) == 4, path, ln, f"root {k} needs 3 numbers")
                root[k] = np.array([number(t, path, ln) for t in tok[1:]])
            else:
                raise MocapError(where(path, ln) + f"unknown root field {tok[0]!r}")
        elif section == "bonedata":
            k = tok[0].lower()
            if k == "begin":
                _need(cur is None, path, ln, "'begin' inside a bone")
                cur = {"line": ln, "dofs": (), "limits": []}
                last_key = None
                continue
            _need(cur is not None, path, ln, f"{tok[0]!r} outside a bone's begin/end")
            if k == "end":
                for req in ("name", "direction", "length"):
                    _need(req in cur, path, cur["line"], f"bone is missing {req!r}")
                if not cur["limits"]:
                    cur["limits"] = [(-np.inf, np.inf)] * len(cur["dofs"])
                _need(len(cur["limits"]) == len(cur["dofs"]), path, cur["line"],
                      f"bone {cur['name']!r} has {len(cur['dofs'])} dofs but {len(cur['limits'])} limits")
                bones.append(cur)
                cur = None
            elif k == "id":
                pass
            elif k == "name":
                _need(len(tok) == 2, path, ln, "bone name must be one word")
                _need(tok[1] != "root", path, ln, "a bone may not be called 'root'")
                cur["name"] = tok[1]
            elif k == "direction":
                _need(len(tok) == 4, path, ln, "direction needs 3 numbers")
                cur["direction"] = np.array([number(t, path, ln) for t in tok[1:]])
            elif k == "length":
                _need(len(tok) == 2, path, ln, "length needs 1 number")
                cur["length"] = number(tok[1], path, ln)
                _need(cur["length"] >= 0, path, ln, "length must not be negative")
            elif k == "axis":
                _need(len(tok) == 5, path, ln, "axis needs 3 angles and an order, e.g. '0 0 20 XYZ'")
                cur["axis"] = np.array([number(t, path, ln) for t in tok[1:4]])
                cur["axis_order"] = _axis_order(tok[4], path, ln)
            elif k == "dof":
                dofs = tuple(t.lower() for t in tok[1:])
                _need(len(dofs) > 0 and len(set(dofs)) == len(dofs), path, ln, "dof needs distinct channels")
                for d in dofs:
                    _need(d in _ROT_DOFS or d in ("tx", "ty", "tz", "l"), path, ln, f"unknown dof {d!r}")
                    _need(d in _ROT_DOFS, path, ln,
                          f"dof {d!r} is not supported on bones (only rotations rx ry rz)")
                cur["dofs"] = dofs
            elif k == "limits" or (line.startswith("(") and last_key == "limits"):
                body = line[len(tok[0]):] if k == "limits" else line
                nums = body.replace("(", " ").replace(")", " ").split()
                _need(len(nums) % 2 == 0 and nums, path, ln, "limits are pairs '(lo hi)'")
                for a, b in zip(nums[::2], nums[1::2]):
                    cur["limits"].append((number(a, path, ln, allow_inf=True), number(b, path, ln, allow_inf=True)))
                k = "limits"
            elif k in ("bodymass", "cofmass"):
                pass
            else:
                raise MocapError(where(path, ln) + f"unknown bone field {tok[0]!r}")
            last_key = k
        elif section == "hierarchy":
            k = tok[0].lower()
            if k == "begin":
                in_hier = True
            elif k == "end":
                in_hier = False
            else:
                _need(in_hier, path, ln, "hierarchy lines must be inside begin/end")
                _need(len(tok) >= 2, path, ln, "a hierarchy line is 'parent child ...'")
                hierarchy.append((ln, tok))
        elif section in ("documentation", "version", "name") or section is None:
            if section is None:
                raise MocapError(where(path, ln) + f"expected a ':section' line, got {line!r}")
        # other sections: ignored
    if cur is not None:
        raise MocapError(where(path, cur["line"]) + f"bone {cur.get('name', '?')!r} has no 'end'")
    _need(bones, path, None, "no bones (:bonedata is empty or missing)")
    _need(hierarchy, path, None, "no :hierarchy")
    return _assemble(path, name, length_scale, degrees, root, bones, hierarchy)


def _assemble(path, name, length_scale, degrees, root, bones, hierarchy) -> AsfSkeleton:
    by_name = {}
    for b in bones:
        _need(b["name"] not in by_name, path, b["line"], f"duplicate bone {b['name']!r}")
        by_name[b["name"]] = b
    children: dict[str, list[str]] = {}
    parent_of: dict[str, str] = {}
    for ln, tok in hierarchy:
        par = tok[0]
        _need(par == "root" or par in by_name, path, ln, f"unknown bone {par!r} in the hierarchy")
        for c in tok[1:]:
            _need(c in by_name, path, ln, f"unknown bone {c!r} in the hierarchy")
            _need(c not in parent_of, path, ln, f"bone {c!r} has two parents")
            parent_of[c] = par
            children.setdefault(par, []).append(c)
    order = ["root"]
    k = 0
    while k < len(order):  # breadth-first from the root: parents before children
        order.extend(children.get(order[k], []))
        k += 1
    missing = [b["name"] for b in bones if b["name"] not in order]
    _need(not missing, path, None, f"bones not reachable from the root in :hierarchy: {', '.join(missing[:5])}")
    idx = {n: i for i, n in enumerate(order)}
    ang = np.radians if degrees else (lambda a: np.asarray(a, float))
    J = len(order)
    parent = np.full(J, -1)
    offset = np.zeros((J, 3))
    tail = np.zeros((J, 3))
    hinge = np.zeros((J, 3))
    C = np.empty((J, 3, 3))
    C[0] = euler_in_order(ang(root["orientation"]), root["axis"])
    out_bones = []
    for j, n in enumerate(order[1:], 1):
        b = by_name[n]
        d = b["direction"]
        nd = np.linalg.norm(d)
        _need(nd > 1e-12 or b["length"] == 0, path, b["line"], f"bone {n!r} has a zero direction")
        d = d / nd if nd > 1e-12 else np.zeros(3)
        parent[j] = idx[parent_of[n]]
        offset[j] = tail[parent[j]]
        tail[j] = d * b["length"]
        axis = ang(b.get("axis", np.zeros(3)))
        order_s = b.get("axis_order", "xyz")
        C[j] = euler_in_order(axis, order_s)
        rots = [x for x in b["dofs"] if x in _ROT_DOFS]
        if len(rots) == 1:
            hinge[j] = C[j][:, _AXES[rots[0][1]]]
        lim = np.array(b["limits"], dtype=float).reshape(-1, 2)
        out_bones.append(Bone(n, d, float(b["length"]), axis, order_s, tuple(b["dofs"]), ang(lim), b["line"]))
    order_root = root["order"] or ("tx", "ty", "tz", "rx", "ry", "rz")
    sk = Skeleton(tuple(order), parent, offset, tail, hinge, 0.0254 / length_scale, "asf")
    return AsfSkeleton(str(path), name, float(length_scale), bool(degrees), tuple(order_root), root["axis"],
                       root["position"], ang(root["orientation"]), tuple(out_bones), sk, C)


# ------------------------------------------------------------------------------------------
# AMC
# ------------------------------------------------------------------------------------------
def find_asf(amc_path: str | Path) -> Path:
    """The ASF that goes with an AMC: ``SS.asf`` for ``SS_TT.amc`` in the same folder, else
    the folder's only ASF.  Raises :class:`MocapError` when there is none."""
    amc_path = Path(amc_path)
    folder = amc_path.parent
    stem = amc_path.stem
    cands = [folder / f"{stem.split('_')[0]}.asf", folder / f"{stem}.asf"]
    for c in cands:
        if c.is_file():
            return c
    asfs = sorted(folder.glob("*.asf"))
    if len(asfs) == 1:
        return asfs[0]
    if not asfs:
        raise MocapError(f"{amc_path}: missing ASF (no .asf skeleton file in {folder})")
    raise MocapError(f"{amc_path}: missing ASF ({cands[0].name} not found and {len(asfs)} other .asf files "
                     f"in {folder}; pass the skeleton explicitly)")


def read_amc(path: str | Path, asf: AsfSkeleton | str | Path | None = None, fps: float = CMU_FPS) -> Motion:
    """Read an AMC motion against its ASF (found next to it when not given).

    Returns a :class:`Motion` with the CMU skeleton's local rotations (T, J, 3, 3) and the
    root path (T, 3) in stored units.  Raises :class:`MocapError` (file and line) on malformed
    lines, unknown bones, values that do not match a bone's dofs, or non-consecutive frame
    numbers; frames with missing bones or non-finite values are reported and filled.
    """
    path = Path(path)
    if asf is None:
        asf = find_asf(path)
    if not isinstance(asf, AsfSkeleton):
        asf = _read_asf_cached(Path(asf))
    lines = read_lines(path)
    start, degrees = amc_header(path, lines, asf.degrees)
    n_dof = {"root": len(asf.root_order)}
    n_dof.update({b.name: len(b.dofs) for b in asf.bones if b.dofs})
    lines, cut_note = amc_truncation(path, lines, start, n_dof)
    parsed = amc_fast(lines, start, n_dof)
    if parsed is None:
        parsed = amc_slow(path, lines, start, n_dof)
    values, present, bad_value = parsed  # dict name -> (T, n); present (T, nb) bool; bad (T,)
    names = list(n_dof)
    T = bad_value.shape[0]
    _need(T > 0, path, None, "no frames")
    notes = []
    if cut_note:
        notes.append(cut_note)
        log.warning("%s: %s", path, cut_note)
    dofs_of = {"root": asf.root_order, **{b.name: b.dofs for b in asf.bones if b.dofs}}
    rot = [(n, k, d) for n in names for k, d in enumerate(dofs_of[n]) if d[0] == "r"]
    if degrees and rot:
        note = implausible(np.stack([values[n][:, k] for n, k, _ in rot], axis=1), bad_value,
                           [f"{n} {d}" for n, _, d in rot])
        if note:
            notes.append(note)
            log.warning("%s: %s", path, note)
    never = [n for k, n in enumerate(names) if not present[:, k].any()]
    if "root" in never:
        raise MocapError(where(path) + "the root never appears in any frame")
    for k, n in enumerate(names):
        if n in never:
            present[:, k] = True  # held at rest for the whole clip, said once below
    broken = ~present.all(axis=1) | bad_value
    if never:
        notes.append(f"bones never given a value (held at rest): {', '.join(never)}")
        log.warning("%s: %s", path, notes[-1])
    if broken.all():
        raise MocapError(where(path) + "every frame is broken (missing bones, non-finite or absurd values)")
    if broken.any():
        bad_idx = np.flatnonzero(broken)
        shown = ", ".join(str(i + 1) for i in bad_idx[:10]) + (" ..." if len(bad_idx) > 10 else "")
        notes.append(f"{len(bad_idx)} broken frame(s) (missing bones, non-finite or absurd values), filled from the previous good frame: {shown}")
        log.warning("%s: %s", path, notes[-1])
    ang = np.radians if degrees else (lambda a: a)
    sk = asf.skeleton
    local = np.broadcast_to(np.eye(3), (T, sk.n_joints, 3, 3)).copy()
    # root
    rv = fill_broken(values["root"], broken)
    rootpos = np.broadcast_to(asf.root_position, (T, 3)).copy()
    rot_angles = np.zeros((T, 3))
    rot_order = ""
    for k, ch in enumerate(asf.root_order):
        if ch[0] == "t":
            rootpos[:, _AXES[ch[1]]] += rv[:, k]
        else:
            rot_angles[:, _AXES[ch[1]]] = ang(rv[:, k])
            rot_order += ch[1]
    if rot_order:
        local[:, 0] = euler_in_order(rot_angles, rot_order) @ asf.C[0]
    else:
        local[:, 0] = asf.C[0]
    for j, b in enumerate(asf.bones, 1):
        if not b.dofs or b.name not in values:
            continue
        v = fill_broken(values[b.name], broken)
        a = np.zeros((T, 3))
        a[:, [_AXES[d[1]] for d in b.dofs]] = ang(v)
        M = euler_in_order(a, "".join(d[1] for d in b.dofs))
        local[:, j] = asf.C[j] @ M @ asf.C[j].T
    return Motion(name=path.stem, source=str(path), fps=float(fps), skeleton=sk, local=local, root=rootpos,
                  broken=np.flatnonzero(broken), notes=tuple(notes),
                  extra={"asf": asf.path, "amc_values": {n: values[n] for n in names if n in values}})


_ASF_CACHE: dict = {}


def _read_asf_cached(path: Path) -> AsfSkeleton:
    """read_asf, remembered per (path, size, mtime): a subject's AMCs share one ASF."""
    try:
        st = path.stat()
    except OSError:
        return read_asf(path)
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    if key not in _ASF_CACHE:
        if len(_ASF_CACHE) > 64:
            _ASF_CACHE.clear()
        _ASF_CACHE[key] = read_asf(path)
    return _ASF_CACHE[key]


# ------------------------------------------------------------------------------------------
def _need(cond, path, line, message):
    src.require(bool(cond), path, line, message)


def _axis_order(tok: str, path, line) -> str:
    o = tok.lower()
    _need(sorted(o) == ["x", "y", "z"], path, line, f"axis order must be a permutation of XYZ, got {tok!r}")
    return o
