"""``humo mocap``: not built yet (issue: mocap library)."""
from __future__ import annotations

import click

from humo.errors import NotBuiltYet


@click.group("mocap")
def mocap() -> None:
    """Motion capture: readers, retargeting, the posture database."""


for _name in ("index", "info", "fetch"):
    def _make(n):
        @mocap.command(n, context_settings={"ignore_unknown_options": True, "allow_extra_args": True},
                       help=f"NOT BUILT YET: exits 2.")
        def _cmd(**_):
            raise NotBuiltYet(f"'humo mocap {n}' is not built yet")
        return _cmd
    _make(_name)

COMMANDS = [mocap]
