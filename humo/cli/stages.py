"""Pipeline stages that are not built yet.  Each says so and exits 2; none prints fake output.

A stage's real command replaces its entry here when it lands (see the open issues).
"""
from __future__ import annotations

import click

from humo.errors import NotBuiltYet

_PENDING = {
    "replan": "replanning to a collision-free trajectory (HMT-II)",
}


def _pending(name: str, what: str) -> click.Command:
    @click.command(name, help=f"{what[0].upper()}{what[1:]}. NOT BUILT YET: exits 2.",
                   context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
    def cmd(**_):
        raise NotBuiltYet(f"'humo {name}' ({what}) is not built yet")

    return cmd


COMMANDS = [_pending(n, w) for n, w in _PENDING.items()]
