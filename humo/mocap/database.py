"""The posture database: retargeted clips at full rate, and per body component a compressed
set of postures q_d with their counts #q_d (paper, "Implementation").

Compression is greedy (leader) clustering on joint angles, one clustering per component
A1..A5: frames are visited in order; an unassigned frame becomes a new posture and takes
every unassigned frame within the threshold of it, both in the component's own DOFs and in
its parent component's (so a posture's recorded parent configuration stands for all the
frames it counts, and the conditional distance ``||q_i - q_d,i||_C`` of the blend criteria
can be evaluated on it).  Distances are Euclidean over joint angles [rad].  For A1 (the
lower body with the root) the root's horizontal translation and yaw are left out (the
paper's metric is invariant to them): A1 clusters on root height [m], pitch, roll and the
leg joints.  Each kept posture is the full 38-vector of its leader frame (its yaw wrapped
into (-pi, pi]), with the clip and frame it came from.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.spatial import cKDTree

from humo.errors import ArtifactError
from humo.io import artifacts
from humo.model.skeleton import DOF, HumanModel

#: Default clustering threshold [rad]: about 4 degrees per DOF over a component's joints.
DEFAULT_THRESHOLD = 0.25
SCHEMA = "humo-mocapdb-1"


@dataclass(frozen=True, eq=False)
class Clip:
    """A retargeted clip: ``q`` (T, 38) at the source frame rate ``fps`` [Hz], root in humo's
    world frame (z up, metres, feet on the floor)."""

    name: str
    source: str
    fps: float
    q: np.ndarray
    #: (T, C) bool per component (model.components order), or None: frames whose source data
    #: is broken for that component; they stay in the clip (timing, mapping) but are left out
    #: of that component's postures
    bad: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        return self.q.shape[0]

    @property
    def seconds(self) -> float:
        return self.n_frames / self.fps


@dataclass(frozen=True, eq=False)
class PostureDB:
    """Clips plus, per component c, ``postures[c]`` (K_c, 38), ``counts[c]`` (K_c,) and
    ``source[c]`` (K_c, 2) = (clip index, frame); ``threshold`` [rad]; ``meta`` provenance."""

    clips: tuple[Clip, ...]
    postures: Mapping[str, np.ndarray]
    counts: Mapping[str, np.ndarray]
    source: Mapping[str, np.ndarray]
    threshold: float
    meta: Mapping[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return sum(c.n_frames for c in self.clips)

    def frames(self) -> np.ndarray:
        """(N, 38) every clip frame, clips one after another."""
        if not self.clips:
            return np.zeros((0, DOF))
        return np.concatenate([c.q for c in self.clips])

    def compression(self) -> dict[str, float]:
        """Frames per kept posture, per component."""
        n = self.n_frames
        return {c: n / max(len(p), 1) for c, p in self.postures.items()}

    def fps_of(self, component: str) -> np.ndarray:
        """(K_c,) frame rate [Hz] of the clip each posture of ``component`` came from."""
        fps = np.array([c.fps for c in self.clips])
        return fps[self.source[component][:, 0]]

    def clip_index(self, name: str) -> int:
        for i, c in enumerate(self.clips):
            if c.name == name:
                return i
        raise KeyError(name)

    # -- persistence ------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write a MOCAPDB artifact (atomic)."""
        starts = np.cumsum([0] + [c.n_frames for c in self.clips])
        arrays = {
            "clip_name": np.array([c.name for c in self.clips], dtype=str),
            "clip_source": np.array([c.source for c in self.clips], dtype=str),
            "clip_fps": np.array([c.fps for c in self.clips], dtype=float),
            "clip_start": starts.astype(np.int64),
            "components": np.array(list(self.postures), dtype=str),
        }
        if any(c.bad is not None for c in self.clips):
            C = len(self.postures)
            arrays["clip_bad"] = np.concatenate([c.bad if c.bad is not None else np.zeros((c.n_frames, C), bool)
                                                 for c in self.clips])
        for c in self.postures:
            arrays[f"postures_{c}"] = self.postures[c]
            arrays[f"counts_{c}"] = self.counts[c]
            arrays[f"source_{c}"] = self.source[c]
        meta = dict(self.meta)
        meta["schema"] = SCHEMA
        meta["threshold"] = self.threshold
        return artifacts.save(path, artifacts.Artifact("MOCAPDB", self.frames(), None, meta, arrays))

    @classmethod
    def load(cls, path: str | Path) -> "PostureDB":
        """Read a MOCAPDB artifact; raises :class:`ArtifactError` naming the file."""
        a = artifacts.load(path, "MOCAPDB")
        ar = a.arrays
        try:
            names = [str(x) for x in ar["clip_name"]]
            sources = [str(x) for x in ar["clip_source"]]
            fps = np.asarray(ar["clip_fps"], float)
            start = np.asarray(ar["clip_start"], np.int64)
            comps = [str(x) for x in ar["components"]]
            postures = {c: np.asarray(ar[f"postures_{c}"], float) for c in comps}
            counts = {c: np.asarray(ar[f"counts_{c}"], np.int64) for c in comps}
            source = {c: np.asarray(ar[f"source_{c}"], np.int64) for c in comps}
        except KeyError as exc:
            raise ArtifactError(f"{path}: not a posture database (missing {exc.args[0]!r})") from None
        C = len(names)
        if not (len(sources) == C and fps.shape == (C,) and start.shape == (C + 1,) and start[0] == 0
                and start[-1] == a.q.shape[0] and np.all(np.diff(start) > 0) and np.all(fps > 0)):
            raise ArtifactError(f"{path}: clip tables are inconsistent with the {a.q.shape[0]} frames")
        for c in comps:
            K = postures[c].shape[0]
            if postures[c].shape != (K, DOF) or counts[c].shape != (K,) or source[c].shape != (K, 2) \
                    or np.any(counts[c] < 1) or np.any(source[c][:, 0] >= C) or np.any(source[c] < 0):
                raise ArtifactError(f"{path}: component {c} tables are inconsistent")
        bad = np.asarray(ar["clip_bad"], bool) if "clip_bad" in ar else None
        if bad is not None and bad.shape != (a.q.shape[0], len(comps)):
            raise ArtifactError(f"{path}: clip_bad has shape {bad.shape}, expected ({a.q.shape[0]}, {len(comps)})")
        clips = tuple(Clip(n, s, float(f), a.q[start[i]:start[i + 1]],
                           None if bad is None else bad[start[i]:start[i + 1]])
                      for i, (n, s, f) in enumerate(zip(names, sources, fps)))
        meta = dict(a.meta)
        return cls(clips, MappingProxyType(postures), MappingProxyType(counts), MappingProxyType(source),
                   float(meta.get("threshold", np.nan)), MappingProxyType(meta))


# ------------------------------------------------------------------------------------------
def component_key(model: HumanModel, component: str) -> np.ndarray:
    """DOF indices a component clusters on: its own, minus the root's x, y and yaw."""
    idx = np.asarray(model.components[component])
    return idx[~np.isin(idx, (0, 1, 3))]


def greedy_cluster(own: np.ndarray, parent: np.ndarray | None, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """Leader clustering of N frames.

    own (N, d1), parent (N, d2) or None: the component's and its parent's key values.  A frame
    joins a leader when both ``||own - own_leader||`` and ``||parent - parent_leader||`` are at
    most ``threshold``.  Returns leaders (K,) frame indices in visiting order and labels (N,)
    the leader index (0..K-1) of every frame.

    Neighbours come from a k-d tree over one part (the one whose threshold balls hold fewer
    frames, estimated on a sample), the other part's condition is checked on those.
    """
    N = own.shape[0]
    parts = [own] if parent is None else [own, parent]
    trees = [cKDTree(x) for x in parts]
    pick = 0
    if parent is not None:
        sample = np.linspace(0, N - 1, min(N, 48)).astype(int)
        sizes = [sum(len(r) for r in t.query_ball_point(x[sample], threshold)) for t, x in zip(trees, parts)]
        pick = int(np.argmin(sizes))
    X = parts[pick]
    other = None if parent is None else parts[1 - pick]
    labels = np.full(N, -1, dtype=np.int64)
    leaders = []
    nxt = 0
    # The tree holds the frames still unassigned when it was built; rebuilt when half of
    # those are taken, so dense regions do not keep answering with assigned frames.
    alive = np.arange(N)
    tree = trees[pick]
    while True:
        free = np.flatnonzero(labels[nxt:] < 0)  # the next unassigned frame, found in C
        if free.size == 0:
            break
        nxt += int(free[0])
        if len(leaders) % 64 == 0 and (labels[nxt:] < 0).sum() < 0.5 * len(alive):
            alive = np.flatnonzero(labels < 0)
            tree = cKDTree(X[alive])
        cand = alive[np.asarray(tree.query_ball_point(X[nxt], threshold), dtype=np.int64)]
        cand = cand[labels[cand] < 0]
        if other is not None:
            cand = cand[np.linalg.norm(other[cand] - other[nxt], axis=1) <= threshold]
        labels[cand] = len(leaders)
        labels[nxt] = len(leaders)
        leaders.append(nxt)
    return np.array(leaders, dtype=np.int64), labels


def build(clips: Sequence[Clip], model: HumanModel, threshold: float = DEFAULT_THRESHOLD,
          meta: Mapping[str, Any] | None = None, progress=None) -> PostureDB:
    """Cluster every frame of ``clips`` per component into a :class:`PostureDB`."""
    if not clips:
        raise ValueError("no clips to build a posture database from")
    if not threshold > 0:
        raise ValueError("the clustering threshold must be positive")
    t0 = time.perf_counter()
    Q = np.concatenate([c.q for c in clips])
    comps = list(model.components)
    bad = np.concatenate([c.bad if c.bad is not None else np.zeros((c.n_frames, len(comps)), bool) for c in clips])
    clip_of = np.repeat(np.arange(len(clips)), [c.n_frames for c in clips])
    frame_of = np.concatenate([np.arange(c.n_frames) for c in clips])
    postures, counts, source = {}, {}, {}
    for k, c in enumerate(comps):
        par = model.parent_component[c]
        use = np.flatnonzero(~bad[:, k])  # a component's broken frames are left out of its postures
        if use.size == 0:
            raise ValueError(f"every frame is broken for component {c}")
        own = Q[use][:, component_key(model, c)]
        pv = Q[use][:, component_key(model, par)] if par is not None else None
        leaders, labels = greedy_cluster(own, pv, threshold)
        leaders = use[leaders]
        postures[c] = Q[leaders].copy()
        postures[c][:, 3] = np.angle(np.exp(1j * postures[c][:, 3]))  # a posture's yaw in (-pi, pi]
        counts[c] = np.bincount(labels, minlength=len(leaders)).astype(np.int64)
        source[c] = np.stack([clip_of[leaders], frame_of[leaders]], axis=1)
        if progress is not None:
            progress.update(k + 1, len(comps), f"clustered {c}: {len(leaders)} postures")
    m = dict(meta or {})
    m["seconds"] = {**dict(m.get("seconds", {})), "mocap_cluster": round(time.perf_counter() - t0, 3)}
    m["threshold"] = float(threshold)
    m["left_out"] = {c: int(bad[:, k].sum()) for k, c in enumerate(comps) if bad[:, k].any()}
    m.setdefault("model", model.source)
    m.setdefault("model_sha256", model.sha256)
    m.setdefault("model_height", model.height)
    m["dof_names"] = list(model.dof_names)
    m["components"] = {c: {"parent": model.parent_component[c], "key": component_key(model, c).tolist()}
                       for c in comps}
    return PostureDB(tuple(clips), MappingProxyType(postures), MappingProxyType(counts),
                     MappingProxyType(source), float(threshold), MappingProxyType(m))


def for_model(db: PostureDB, model: HumanModel, where: str = "") -> PostureDB:
    """The database for ``model``: joint names must match; root translations are rescaled
    when the database was built for another body height."""
    names = db.meta.get("dof_names")
    if names is not None and list(names) != list(model.dof_names):
        raise ArtifactError(f"{where}: the posture database was built for a model with other DOFs "
                            f"({', '.join(names[:3])}, ...); rebuild it with 'humo mocap index'")
    h = float(db.meta.get("model_height", model.height))
    if abs(h - model.height) < 1e-9:
        return db
    s = model.height / h

    def scaled(q):
        q = q.copy()
        q[..., :3] *= s
        return q

    clips = tuple(Clip(c.name, c.source, c.fps, scaled(c.q), c.bad) for c in db.clips)
    meta = dict(db.meta)
    meta["rescaled_from_height"] = h
    meta["model_height"] = model.height
    return PostureDB(clips, MappingProxyType({c: scaled(p) for c, p in db.postures.items()}), db.counts,
                     db.source, db.threshold, MappingProxyType(meta))


def describe(db: PostureDB, per_clip: bool = False) -> str:
    """A human summary: clips, frames, postures per component, compression ratio."""
    n = db.n_frames
    secs = sum(c.seconds for c in db.clips)
    lines = [f"posture database: {len(db.clips)} clips, {n} frames ({secs:.1f} s of motion), "
             f"threshold {db.threshold:.3f} rad"]
    files = db.meta.get("files", [])
    if files:
        lines.append(f"built from {len(files)} files under {db.meta.get('root', '?')}"
                     + (f"; {len(db.meta.get('skipped', []))} skipped" if db.meta.get("skipped") else ""))
    lines.append("")
    lines.append(f"{'component':<10} {'parent':<7} {'postures':>9} {'compression':>12}  largest count")
    for c, p in db.postures.items():
        par = db.meta.get("components", {}).get(c, {}).get("parent") or "-"
        lines.append(f"{c:<10} {par:<7} {len(p):>9} {n / max(len(p), 1):>11.1f}x  {int(db.counts[c].max())}")
    lim = db.meta.get("limits")
    if lim:
        lines.append("")
        lines.append(f"joint limits: {lim['frames_outside']} of {n} frames had a DOF outside the model's limits"
                     + (" (clipped)" if lim.get("clipped") else " (kept)"))
        worst = sorted(lim["per_dof"].items(), key=lambda kv: -kv[1])[:6]
        exc = lim.get("max_excess_deg", {})
        if worst:
            lines.append("  most often: " + ", ".join(
                f"{k} {100 * v / n:.1f}%" + (f" (up to {exc[k]:.0f} deg beyond)" if k in exc else "") for k, v in worst))
    for f in files:
        for bb in f.get("broken_bones", [])[:8]:
            lines.append(f"broken source data: {f['path']}: {bb}")
    if db.meta.get("left_out"):
        lines.append("frames left out of the postures (broken source data): "
                     + ", ".join(f"{c} {v}" for c, v in db.meta["left_out"].items()))
    broken = [f for f in files if f.get("broken")]
    if broken:
        lines.append("broken frames (filled): " + ", ".join(f"{f['path']} {f['broken']}" for f in broken[:8]))
    for s in db.meta.get("skipped", [])[:8]:
        lines.append(f"skipped {s['path']}: {s['error']}")
    if per_clip:
        lines.append("")
        lines.append(f"{'clip':<28} {'frames':>7} {'fps':>6} {'seconds':>8}  source")
        for c in db.clips:
            lines.append(f"{c.name:<28} {c.n_frames:>7} {c.fps:>6.1f} {c.seconds:>8.2f}  {c.source}")
    return "\n".join(lines)

