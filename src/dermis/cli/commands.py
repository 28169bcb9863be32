"""The ``dermis`` command group: every command registered (dermis.cli.main runs it)."""

from __future__ import annotations

import typer

from .bake import bake_app
from .batch import batch
from .bench import bench
from .common import OneLineUsageErrors
from .info import info
from .landmarks import landmarks
from .profile import profile
from .reference import compare, reference
from .render import render
from .view import view

app = typer.Typer(
    cls=OneLineUsageErrors,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="dermis: real-time realistic skin shading (after 'Realistic Shading of Human Skin in Real Time').",
)
app.command()(render)
app.command()(info)
app.add_typer(bake_app, name="bake")
app.command()(reference)
app.command()(compare)
app.command()(bench)
app.command()(batch)
app.command()(profile)
app.command()(view)
app.command()(landmarks)
