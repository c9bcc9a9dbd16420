"""``humo export`` (BVH, glTF) and ``humo render`` (PNG contact sheet, animated GIF).

Each parses its options, loads the artifact with what it refers to (model, scene), calls one
library function in :mod:`humo.export`, writes the file atomically and ends with the
summary of :mod:`humo.cli.summary`.
"""
from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import click

from humo.cli.summary import Timings, Wrote, report
from humo.errors import HumoError
from humo.progress import Progress

_FORMATS = {".bvh": "bvh", ".glb": "glb"}
_PICTURES = (".png", ".gif")


def _scene_options(f):
    f = click.option("--no-scene", is_flag=True, help="Ignore the artifact's scene: the body alone on a floor.")(f)
    f = click.option("--scene", "scene", type=click.Path(dir_okay=False, path_type=Path), default=None,
                     help="Scene file to use instead of the one the artifact records.")(f)
    return f


def _fps_option(f):
    return click.option("--fps", type=click.FloatRange(min=0.1, max=1000.0), default=None,
                        help="Frame rate of a path without timing (default 30). BVH: the file's exact rate (default 30); a timed "
                             "motion is resampled to it.")(f)


def _load(artifact: Path, scene: Path | None, no_scene: bool, timings: Timings):
    from humo.export.source import load_source

    if scene is not None and no_scene:
        raise HumoError("--scene and --no-scene exclude each other")
    with timings("load"):
        return load_source(artifact, scene=scene, no_scene=no_scene)


@contextmanager
def _writing(out: Path):
    """Turn an OS error while writing into a one-line humo error."""
    try:
        yield
    except OSError as exc:
        raise HumoError(f"{out}: cannot write ({exc.strerror or exc})") from None


@click.command("export")
@click.argument("artifact", type=click.Path(path_type=Path))
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="File to write (.bvh or .glb).")
@click.option("--format", "fmt", type=click.Choice(["bvh", "glb"]), default=None,
              help="Output format (default: from the file name).")
@click.option("--unit", type=click.Choice(["m", "cm", "in"]), default="m", show_default=True,
              help="BVH length unit.")
@click.option("--budget", type=click.IntRange(min=12), default=None,
              help="glTF: triangles for all obstacles together (default 100000); larger meshes are decimated.")
@click.option("--color-by", "color_by", type=click.Choice(["component", "plain"]), default="component",
              show_default=True, help="glTF: body colours.")
@_fps_option
@_scene_options
def export(artifact: Path, out: Path, fmt: str | None, unit: str, budget: int | None, color_by: str,
           fps: float | None, scene: Path | None, no_scene: bool) -> None:
    """Export ARTIFACT's motion as BVH (skeleton) or glTF binary (scene + animated body).

    BVH: CMU joint names, y up, metres (--unit), exactly --fps frames a second (default
    30; a timed motion is resampled, its last frame held).  GLB: obstacles
    (decimated above the triangle budget), floor, one capsule mesh per body segment on a
    node animated by translation and rotation.  View a GLB in Blender (File > Import >
    glTF 2.0) or any web glTF viewer.
    """
    fmt = fmt or _FORMATS.get(out.suffix.lower())
    if fmt is None:
        raise HumoError(f"{out}: cannot tell the format from the name; use .bvh or .glb, or --format")
    from humo.cli.outputs import writable

    writable(out, [artifact])
    timings = Timings()
    # a BVH holds the skeleton only: the scene is not needed
    src = _load(artifact, scene, no_scene, timings) if fmt == "glb" else _load(artifact, None, True, timings)
    if fmt == "bvh":
        from humo.export.bvh import write_bvh

        with timings("bvh"), _writing(out):
            info = write_bvh(out, src.model, src.Q, src.t, fps=fps, unit=unit)
        what = (f"BVH, {info.frames} frames at {info.fps:g} fps"
                + (f", resampled from {info.source_frames} timed frames" if info.resampled else "") + f", {unit}")
    else:
        from humo.export.colors import component_colors, plain_colors
        from humo.export.decimate import TRIANGLE_BUDGET
        from humo.export.gltf import write_glb

        colors = component_colors(src.model) if color_by == "component" else plain_colors(src.model)
        with timings("gltf"), _writing(out):
            info = write_glb(out, src.model, src.Q, src.t, obstacles=src.obstacles, floor_z=src.floor_z,
                             fps=fps, colors=colors, budget=budget or TRIANGLE_BUDGET,
                             extras={"artifact": str(artifact), "kind": src.kind})
        dec = (f" (from {info.obstacle_triangles_in:,})" if info.obstacle_triangles < info.obstacle_triangles_in else "")
        what = (f"glTF, {info.frames} frames over {info.duration:.2f} s, {len(src.obstacles)} obstacles with "
                f"{info.obstacle_triangles:,} triangles{dec}")
    report([Wrote(out, what)], timings)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise HumoError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise HumoError(f"--size {text!r}: width and height must be 16..8192 pixels")
    return w, h


def _coloring(color_by: str, src):
    import numpy as np

    from humo.export.colors import VALUE_NAMES, normalise_values
    from humo.export.pictures import Coloring

    if color_by in ("component", "plain"):
        return Coloring(color_by)
    n = len(src.model.components)
    if color_by not in src.arrays:
        have = [k for k, v in src.arrays.items() if np.ndim(v) == 2 and np.shape(v) == (len(src.Q), n)]
        raise HumoError(f"{src.path}: --color-by {color_by!r}: no such array; choose component, plain"
                        + (f" or one of {', '.join(have)}" if have else " (the artifact has no per-component arrays)"))
    raw = np.asarray(src.arrays[color_by])
    if raw.shape != (len(src.Q), n):
        raise HumoError(f"{src.path}: --color-by {color_by!r}: array has shape {raw.shape}, "
                        f"expected ({len(src.Q)}, {n}): one value per frame and component")
    names_key = f"{color_by}_names"
    if np.issubdtype(raw.dtype, np.integer) or np.issubdtype(raw.dtype, np.bool_) or names_key in src.arrays:
        return _categories(color_by, raw, src.arrays.get(names_key), src.path)
    if not np.issubdtype(raw.dtype, np.floating):
        raise HumoError(f"{src.path}: --color-by {color_by!r}: array holds {raw.dtype}, not numbers")
    scaled, lo, hi = normalise_values(raw.astype(float))
    return Coloring("values", scaled, VALUE_NAMES.get(color_by, color_by), lo, hi)


#: The blend rule codes of an HMT-I's ``rule`` array, when it carries no ``rule_names``.
RULE_NAMES = ("inference", "perturbation, open space", "perturbation, constrained space")


def _categories(name: str, codes: np.ndarray, names, path):
    """A categorical colouring from integer ``codes`` (T, 5) named by the artifact's
    ``<name>_names`` array (code k -> names[k])."""
    import numpy as np

    from humo.export.colors import CATEGORY_SRGB
    from humo.export.pictures import Coloring

    if not (np.issubdtype(codes.dtype, np.integer) or np.issubdtype(codes.dtype, np.bool_)):
        raise HumoError(f"{path}: --color-by {name!r}: a categorical array must hold integer codes, "
                        f"not {codes.dtype}")
    if names is None:
        if name != "rule":
            raise HumoError(f"{path}: --color-by {name!r}: integer codes need their names in an array "
                            f"{name + '_names'!r}")
        names = RULE_NAMES
    names = tuple(str(x) for x in np.atleast_1d(np.asarray(names)))
    codes = codes.astype(int)
    if codes.size and (codes.min() < 0 or codes.max() >= len(names)):
        raise HumoError(f"{path}: --color-by {name!r}: codes lie in {codes.min()}..{codes.max()}, "
                        f"but {len(names)} names are given ({', '.join(names)})")
    if len(names) > len(CATEGORY_SRGB):
        raise HumoError(f"{path}: --color-by {name!r}: {len(names)} categories; at most "
                        f"{len(CATEGORY_SRGB)} can be told apart")
    return Coloring("categories", codes, name, categories=names)


@click.command("render")
@click.argument("artifact", type=click.Path(path_type=Path))
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="sheet.png (contact sheet of key frames) or anim.gif (animation).")
@click.option("--frames", type=click.IntRange(min=1, max=2000), default=None,
              help="Key frames on the sheet (default 8); GIF frames (default: the motion's, at most 15 per second).")
@click.option("--size", "size_text", default=None,
              help="Picture size WxH of one frame (default 320x240 per sheet tile, 480x360 for a GIF).")
@click.option("--view", default=None,
              help="Camera: front|back|left|right|top|iso or AZ,EL[,DIST] (degrees from the body's facing, "
                   "degrees up, metres). Default: chosen to see the whole body.")
@click.option("--color-by", "color_by", default="component", show_default=True,
              help="component (A1..A5), plain, or the name of a (T, 5) array in the artifact: a criterion "
                   "(clr, ps, tv: a colour bar) or integer codes such as an HMT-I's rule (a legend).")
@click.option("--aa", type=click.IntRange(min=1, max=4), default=None,
              help="Supersampling per axis (default 2 for a sheet, 1 for a GIF).")
@click.option("--columns", type=click.IntRange(min=1, max=32), default=None, help="Sheet columns (default up to 4).")
@_fps_option
@_scene_options
def render(artifact: Path, out: Path, frames: int | None, size_text: str | None, view: str | None, color_by: str,
           aa: int | None, columns: int | None, fps: float | None, scene: Path | None, no_scene: bool) -> None:
    """Render ARTIFACT headless (no display, no OpenGL): a PNG contact sheet of key frames
    with time stamps, or an animated GIF at the motion's timing."""
    from humo.export.camera import parse_view

    kind = out.suffix.lower()
    if kind not in _PICTURES:
        raise HumoError(f"{out}: write a .png (contact sheet) or a .gif (animation)")
    from humo.cli.outputs import writable

    writable(out, [artifact])
    sheet = kind == ".png"
    size = _size(size_text) if size_text else ((320, 240) if sheet else (480, 360))
    from humo.export import images, pictures
    from humo.export.render import check_size

    check_size(size, aa or (2 if sheet else 1), (frames or pictures.SHEET_FRAMES) if sheet else 1)
    cam_view = parse_view(view) if view else None
    timings = Timings()
    src = _load(artifact, scene, no_scene, timings)
    coloring = _coloring(color_by, src)

    from humo.export.timing import timeline

    times = timeline(len(src.Q), src.t, fps if src.t is None else None)
    if not sheet:
        check_size(size, aa or 1, len(pictures.gif_times(times, frames)))
    kw = dict(obstacles=src.obstacles, floor_z=src.floor_z, size=size, aa=aa or (2 if sheet else 1),
              view=cam_view, coloring=coloring)
    with timings("render"), Progress("render") as bar:
        if sheet:
            img, at = pictures.sheet(src.model, src.Q, times, frames or pictures.SHEET_FRAMES,
                                     title=f"{src.kind} {src.path.stem}", columns=columns, progress=bar, **kw)
        else:
            pics, at = pictures.animation(src.model, src.Q, times, frames, progress=bar, **kw)
    with timings("write"), _writing(out):
        if sheet:
            images.write_png(out, img)
            what = f"PNG contact sheet, {len(at)} frames of {size[0]}x{size[1]}"
        else:
            images.write_gif(out, pics, at)
            what = f"GIF, {len(pics)} frames of {size[0]}x{size[1]} over {at[-1] - at[0]:.2f} s"
    report([Wrote(out, what)], timings)


COMMANDS = [export, render]
