"""What people look at: BVH and glTF export, headless renders (PNG contact sheets, GIFs).

Modules (all take plain inputs: a model, ``Q`` (T, 38), ``t`` (T,) or None, obstacles as
(name, trimesh.Trimesh) in the world frame, a floor height):

- :mod:`~humo.export.bvh`: ``write_bvh``, ``read_humo_bvh`` (CMU-style BVH; parsed by :mod:`humo.mocap.bvh`).
- :mod:`~humo.export.gltf`: ``write_glb`` (obstacles, floor, body nodes animated by TRS).
- :mod:`~humo.export.decimate`: the triangle budget of exported scenes.
- :mod:`~humo.export.render`: ``StaticScene`` (Embree) and ``Renderer`` (one camera).
- :mod:`~humo.export.raycast`: analytic ray / capsule intersection and soft shadows.
- :mod:`~humo.export.camera`: ``Camera``, ``View``, automatic placement.
- :mod:`~humo.export.pictures`: ``render_at``, ``sheet``, ``animation``, ``Coloring``.
- :mod:`~humo.export.images`: contact sheet, PNG and GIF writing (Pillow).
- :mod:`~humo.export.colors`, :mod:`~humo.export.geometry`, :mod:`~humo.export.timing`,
  :mod:`~humo.export.source` (an artifact with its model and scene). Files are written atomically (:mod:`humo.io.atomic`).
"""
