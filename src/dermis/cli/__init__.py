"""The ``dermis`` command line: one module per command, what they share in :mod:`.common`, the group in
:mod:`.commands`. Every user mistake ends as one line on stderr and exit 2; a Ctrl-C as one line and exit 130.

This module stays light: the commands (typer, rich) are imported inside :func:`main`, so a Ctrl-C while
they load is answered like one during a command.
"""

from __future__ import annotations

import sys

from .exits import EXIT_INTERRUPTED, INTERRUPTED


def main() -> None:
    try:
        from .commands import app

        app()
    except KeyboardInterrupt:  # a Ctrl-C before or after the command runs (typer answers the ones during it)
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)


def __getattr__(name):
    if name == "app":  # `from dermis.cli import app`: the typer group, for CliRunner
        from .commands import app

        return app
    raise AttributeError(f"module 'dermis.cli' has no attribute '{name}'")
