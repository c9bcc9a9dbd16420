"""Regenerate the picture in docs/readme/export.md: a contact sheet of a reach under a table
rendered by humo's own headless renderer.

    .venv/bin/python docs/readme/make_export_images.py      # writes docs/readme/export-sheet.png

The scene is built here with trimesh (a table, a shelf, a box on the floor) and the motion is
a smooth blend of the model's postures (stand, then crouch with the right arm reaching under
the table), so the picture needs neither scene files nor the planner.  Once ``make demo``
plans Picking, ``out/demo/sheet.png`` is the same kind of picture of a planned motion.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from humo import model as model_mod
from humo.export import images
from humo.export.pictures import sheet

HERE = Path(__file__).resolve().parent
T = trimesh.transformations.translation_matrix


def scene() -> list[tuple[str, trimesh.Trimesh]]:
    top = [trimesh.creation.box([0.8, 1.2, 0.04], transform=T([0.85, 0.0, 0.72]))]
    legs = [trimesh.creation.box([0.04, 0.04, 0.70], transform=T([0.85 + dx, dy, 0.35]))
            for dx in (-0.36, 0.36) for dy in (-0.56, 0.56)]
    return [("table", trimesh.util.concatenate(top + legs)),
            ("shelf", trimesh.creation.box([0.35, 0.9, 1.7], transform=T([-0.1, 1.05, 0.85]))),
            ("box", trimesh.creation.box([0.25, 0.25, 0.2], transform=T([0.75, -0.2, 0.1])))]


def motion(model) -> tuple[np.ndarray, np.ndarray]:
    """(T, 38) and (T,) seconds: stand, crouch while the right arm reaches under the table."""
    stand, crouch = model.posture("stand"), model.posture("crouch")
    reach = crouch.copy()
    reach[model.dof_index("rhumerus_rx")] += np.radians(60)
    reach[model.dof_index("rradius_rx")] = np.radians(5)
    reach[model.dof_index("lowerneck_rx")] = np.radians(20)
    reach = model.clip(reach)
    keys = np.array([stand, crouch, reach])
    t_keys = np.array([0.0, 1.2, 2.0])
    t = np.linspace(0.0, 2.0, 61)
    s = np.interp(t, t_keys, np.arange(3.0))
    i = np.minimum(s.astype(int), 1)
    w = s - i
    w = (w * w * (3 - 2 * w))[:, None]  # ease in and out between keys
    return (1 - w) * keys[i] + w * keys[i + 1], t


def main() -> None:
    model = model_mod.load()
    Q, t = motion(model)
    img, _ = sheet(model, Q, t, 8, title="reach under a table", obstacles=scene(), floor_z=0.0,
                   size=(320, 240), aa=2)
    out = images.write_png(HERE / "export-sheet.png", img)
    print(out)


if __name__ == "__main__":
    main()
