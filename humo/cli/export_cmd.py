"""``humo export`` and ``humo render``: not built yet (issue: export and renders)."""
from __future__ import annotations

import click

from humo.errors import NotBuiltYet


@click.command("export", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def export(**_) -> None:
    """Export an artifact as BVH or glTF. NOT BUILT YET: exits 2."""
    raise NotBuiltYet("'humo export' is not built yet")


@click.command("render", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def render(**_) -> None:
    """Render an artifact to PNG or GIF. NOT BUILT YET: exits 2."""
    raise NotBuiltYet("'humo render' is not built yet")


COMMANDS = [export, render]
