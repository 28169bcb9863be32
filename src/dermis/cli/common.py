"""What every ``dermis`` command shares: the consoles, the one-line error, the option types, and the
scene built from the scene flags. Each command module imports from here; nothing here imports a command.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console
from rich.markup import escape

from ..errors import DermisError
from .exits import EXIT_INTERRUPTED, EXIT_USER_ERROR, INTERRUPTED
from ..settings import flag_switches

err = Console(stderr=True, highlight=False)
out = Console(highlight=False)


def fail(message: str) -> typer.Exit:
    """Print ``message`` as one ``error:`` line; the caller raises the returned exit (status 2)."""
    # the message is the user's data (paths, TOML keys such as [[lights]]): never rich markup
    err.print(f"[bold red]error:[/] {escape(one_line(message))}", markup=True, soft_wrap=True)
    return typer.Exit(EXIT_USER_ERROR)


def one_line(message: str, limit: int = 600) -> str:
    """A message folded onto one line and cut at ``limit`` characters (a long path or value stays readable)."""
    text = " ".join(str(message).split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


def notice(message: str) -> None:
    err.print(f"[yellow]notice:[/] {escape(one_line(message))}", markup=True, soft_wrap=True)


def guarded(fn):
    """Run a command so that a user's mistake (any :class:`DermisError`) is one line and exit 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from ..native_output import quiet_native_output

        try:
            with quiet_native_output():
                return fn(*args, **kwargs)
        except DermisError as exc:
            raise fail(str(exc)) from None

    return wrapper


class OneLineUsageErrors(typer.core.TyperGroup):
    """The command group whose usage mistakes (a value that is not a number, an unknown option, a missing
    argument) are one ``error:`` line and exit 2, as every other mistake, instead of typer's boxed panel."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        from typer._click import exceptions as click_errors

        try:
            result = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click_errors.ClickException as exc:
            if not standalone_mode:
                raise
            if type(exc).__name__ == "NoArgsIsHelpError":  # typer has printed the help already
                raise SystemExit(exc.exit_code) from None
            context = getattr(exc, "ctx", None)
            where = context.command_path if context is not None else "dermis"
            fail(f"{exc.format_message()} (see `{where} --help`)")
            raise SystemExit(EXIT_USER_ERROR) from None
        except typer.Abort:
            if not standalone_mode:
                raise
            result = EXIT_INTERRUPTED
        if result == EXIT_INTERRUPTED and standalone_mode:  # typer's answer to Ctrl-C
            err.print(escape(INTERRUPTED), soft_wrap=True)
        if standalone_mode:
            raise SystemExit(result if isinstance(result, int) else 0)
        return result


def parse_size(text: str) -> tuple[int, int]:
    from ..render.renderer import parse_size as parse

    return parse(text)


def check_samples(samples: int) -> int:
    from ..render.renderer import SAMPLE_COUNTS

    if samples not in SAMPLE_COUNTS:
        raise DermisError(f"--samples {samples}: give one of {', '.join(map(str, SAMPLE_COUNTS))} (0 = no MSAA)")
    return samples


SceneArg = Annotated[Optional[Path], typer.Argument(help="mesh (.glb/.gltf/.obj) or scene (.toml); none: the default head")]
MapOpt = Annotated[Optional[list[str]], typer.Option("--map", help="KIND[@srgb|@linear]=PATH, repeatable")]
UvOpt = Annotated[Optional[str], typer.Option("--uv-origin", help="where v=0 lies in the images: top-left (glTF) or bottom-left (OBJ/OpenGL)")]
UnitsOpt = Annotated[Optional[float], typer.Option("--units-per-meter", help="mesh units in one metre; default: from the scene file, else estimated from the head's size (and announced)")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="NAME=VALUE, repeatable; `dermis info` lists the names")]
ViewOpt = Annotated[Optional[str], typer.Option("--view", help="front | left | right | back")]
PresetOpt = Annotated[Optional[str], typer.Option("--preset", help="light situation: three-point | outdoor | front | backlit")]
EnableOpt = Annotated[Optional[list[str]], typer.Option("--enable", help="switch a technique on, repeatable")]
DisableOpt = Annotated[Optional[list[str]], typer.Option("--disable", help="switch a technique off, repeatable")]
EnvironmentOpt = Annotated[Optional[Path], typer.Option(
    "--environment", help="environment light: an equirectangular .hdr/.exr or a baked environment folder")]
ConfineOpt = Annotated[Optional[Path], typer.Option(
    "--confine", help="for scene files you did not write: every file the scene names must lie inside this folder")]
ShadingOpt = Annotated[Optional[str], typer.Option(
    "--shading", help="the look: paper (the paper's techniques, the default) | physical (the skin's own optics)")]
LookOpt = Annotated[Optional[Path], typer.Option(
    "--look", help="a look file (TOML: parameters and switches, as the viewer saves them), applied over the scene's")]
SamplesOpt = Annotated[int, typer.Option("--samples", help="MSAA samples (0 = off)")]
MorphOpt = Annotated[Optional[list[str]], typer.Option(
    "--morph", help="NAME=WEIGHT for a morph target of the mesh, repeatable (the default head: brow_raise, frown, smile, jaw_open, ...)")]
AnimationOpt = Annotated[Optional[str], typer.Option(
    "--animation", help="the animation to play (a name or an index); default: the first, when --time is given")]
TimeOpt = Annotated[Optional[str], typer.Option(
    "--time", help="seconds into the animation: T for one frame, A:B for the frames from A up to B (at --fps)")]
FpsOpt = Annotated[float, typer.Option("--fps", help="frames a second of a --time A:B sequence")]


def parse_morphs(morphs) -> dict:
    """--morph NAME=WEIGHT flags as {name: weight} (the last of a name wins); names are checked with the scene."""
    import math

    found = {}
    for text in morphs or []:
        name, sep, value = str(text).partition("=")
        try:
            weight = float(value)
        except ValueError:
            weight = math.nan
        if not sep or not name.strip() or not math.isfinite(weight):
            raise DermisError(f"--morph '{text[:60]}': write it as NAME=WEIGHT, for example smile=0.8")
        found[name.strip()] = weight
    return found


def scene_from_flags(source, maps=None, uv_origin=None, units_per_meter=None, view=None, sets=None, enable=None,
                     disable=None, preset=None, environment=None, confine=None, shading=None, look=None):
    """The scene the scene flags describe, each flag checked before the (slow) load; notices printed."""
    from ..scene.scene import MapRequest, load_scene

    requests = [MapRequest.parse(m) for m in maps or []]
    scene = load_scene(source, maps=requests, uv_origin=uv_origin, units_per_meter=units_per_meter, view=view,
                       preset=preset, environment=environment, confine=confine, shading=shading, look=look,
                       values=set_values(sets), switches=flag_switches(enable, disable))
    for line in scene.notices:
        notice(line)
    return scene


def set_values(sets) -> dict:
    """--set NAME=VALUE flags as a table of values, each checked (the last of a name wins)."""
    from ..params import parse_assignment

    return dict(parse_assignment(s) for s in sets or [])
