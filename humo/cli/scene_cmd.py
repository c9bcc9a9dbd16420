"""``humo scene check``: not built yet (issue: scenes and collision)."""
from __future__ import annotations

import click

from humo.errors import NotBuiltYet


@click.group("scene")
def scene() -> None:
    """Scene files: validation and summaries."""


@scene.command("check", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
def check(**_) -> None:
    """Validate a scene. NOT BUILT YET: exits 2."""
    raise NotBuiltYet("'humo scene check' is not built yet")


COMMANDS = [scene]
