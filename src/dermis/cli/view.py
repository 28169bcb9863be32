"""``dermis view``: the interactive viewer, on the same renderer and scene flags as ``dermis render``."""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import (ConfineOpt, DisableOpt, EnableOpt, EnvironmentOpt, MapOpt, PresetOpt, SceneArg, SetOpt,
                         ShadingOpt, LookOpt, UnitsOpt, UvOpt, ViewOpt, guarded, parse_size, scene_from_flags,
                         set_values)
from ..errors import DermisError
from ..settings import flag_switches

VIEWER_MODULES = ("moderngl_window", "imgui_bundle")  # and glfw for a real window
INSTALL = 'pip install "dermis[viewer]"'


def _missing_dependency(headless: bool) -> str | None:
    """What of the viewer's optional packages cannot be imported, and why; None: all there."""
    for name in VIEWER_MODULES + (() if headless else ("glfw",)):
        try:
            importlib.import_module(name)
        except ImportError as exc:
            return f"'{name}' ({' '.join(str(exc).split()) or 'not installed'})"
    return None


def _is_canonical(name: str) -> bool:
    from ..reference.scenes import is_canonical

    return is_canonical(name)


def _canonical_scene(name: str, sets, enable, disable, shading, look):
    """A canonical scene as `dermis compare` renders it, and its stored reference for compare mode; the
    flags that change parameters and switches are given for this render (dermis.settings)."""
    from ..look import read_look
    from ..settings import RenderSettings
    from ..viewer.compare_view import reference_side

    given = RenderSettings(shading=shading, look=read_look(look) if look is not None else None,
                           params=set_values(sets), techniques=flag_switches(enable, disable))
    reference = reference_side(name, given)
    return reference.scene, reference


def _compare_choice(text: str | None, layout: str, source):
    """(kind, options, look file) of --compare, checked before the scene loads; None without it."""
    from ..params import check_layer, shading, technique
    from ..viewer.compare_view import LAYOUTS

    layout = layout.replace("-", " ")
    if layout not in LAYOUTS:
        raise DermisError(f"--compare-layout {layout}: choose split or side-by-side")
    if text is None:
        return None
    kind, _, choice = text.partition(":")
    kind = kind.strip().replace("-", " ")
    options: dict = {"layout": layout}
    if kind == "look":
        options["shading"] = shading(choice or "physical").name
    elif kind == "technique" and choice:
        options["technique"] = technique(choice).name
    elif kind == "layer" and choice:
        options["layer"] = check_layer(choice)
    elif kind == "look file" and choice:
        from ..look import read_look

        read_look(choice)  # checked now, before the window and the scene
        return kind, options, Path(choice)
    elif kind == "reference" and not choice:
        if source is None or source.exists() or not _is_canonical(str(source)):
            raise DermisError("--compare reference: open a canonical scene (e.g. dermis view head-back; "
                              "`dermis info` lists them)")
    else:
        raise DermisError(f"--compare {text}: give look[:paper|physical], technique:NAME, layer:NAME, "
                          "look-file:PATH or reference")
    return kind, options, None


@guarded
def view(
    source: SceneArg = None,
    size: Annotated[str, typer.Option("--size", help="window size, WIDTHxHEIGHT")] = "1280x720",
    maps: MapOpt = None,
    uv_origin: UvOpt = None,
    units_per_meter: UnitsOpt = None,
    sets: SetOpt = None,
    view: ViewOpt = None,
    layer: Annotated[str, typer.Option("--layer", help="the layer shown first; `dermis info` lists them")] = "final",
    enable: EnableOpt = None,
    disable: DisableOpt = None,
    preset: PresetOpt = None,
    environment: EnvironmentOpt = None,
    pipeline: Annotated[str, typer.Option("--pipeline", help="single-pass | texture-space (§6)")] = "single-pass",
    ts_size: Annotated[Optional[int], typer.Option("--ts-size", help="texture-space lighting resolution; default: from the head's size on screen")] = None,
    headless: Annotated[bool, typer.Option("--headless", help="no window: the same viewer, offscreen (EGL)")] = False,
    frames: Annotated[Optional[int], typer.Option("--frames", help="draw N frames, then exit (headless: 1 unless given)")] = None,
    screenshot: Annotated[Optional[Path], typer.Option("--screenshot", help="save the last frame as this PNG, then exit")] = None,
    with_ui: Annotated[bool, typer.Option("--with-ui", help="the screenshot shows the panel too")] = False,
    confine: ConfineOpt = None,
    shading: ShadingOpt = None,
    look: LookOpt = None,
    compare: Annotated[Optional[str], typer.Option(
        "--compare", help="start in compare mode: look[:paper|physical], technique:NAME, layer:NAME, "
                          "look-file:PATH, or reference (a canonical scene's path-traced image)")] = None,
    compare_layout: Annotated[str, typer.Option("--compare-layout", help="split | side-by-side")] = "split",
):
    """Open the interactive viewer: orbit the head, a control for every parameter, compare mode, shader hot
    reload. SOURCE may also be a canonical scene (e.g. head-back): compare mode then shows its path-traced
    reference."""
    from ..user_paths import output_file
    from ..params import check_layer
    from ..render.renderer import check_pipeline, check_ts_size

    dims = parse_size(size)
    check_layer(layer)
    check_pipeline(pipeline)
    if ts_size is not None:
        check_ts_size(ts_size)
    if frames is not None and frames < 1:
        raise DermisError(f"--frames {frames}: draw at least one frame")
    if screenshot is not None:
        if screenshot.suffix.lower() != ".png":
            raise DermisError(f"--screenshot {screenshot}: the viewer saves PNG; name it .png")
        output_file(screenshot, "screenshot")
        if frames is None:
            frames = 1
    if headless and frames is None:
        frames = 1
    compare_args = _compare_choice(compare, compare_layout, source)
    missing = _missing_dependency(headless)
    if missing:
        raise DermisError(f"the viewer needs the optional package {missing}: {INSTALL}")
    from ..viewer.app import Viewer, check_display, open_window

    if not headless:
        check_display()  # before a long scene load
    reference = None
    if source is not None and not source.exists() and _is_canonical(str(source)):
        fixed = [flag for flag, value in (("--map", maps), ("--uv-origin", uv_origin),
                                          ("--units-per-meter", units_per_meter), ("--view", view),
                                          ("--preset", preset), ("--environment", environment),
                                          ("--confine", confine)) if value]
        if fixed:
            raise DermisError(f"{source} is a canonical scene, set up as its path-traced reference was: "
                              f"{', '.join(fixed)} would not match it (--set, --enable, --disable, --shading and "
                              "--look apply)")
        scene, reference = _canonical_scene(str(source), sets, enable, disable, shading, look)
    else:
        scene = scene_from_flags(source, maps, uv_origin, units_per_meter, view, sets, enable, disable, preset,
                                 environment, confine, shading, look)
    window = open_window(dims, headless=headless, title=f"dermis - {scene.source}")
    try:
        viewer = Viewer(window, scene, layer=layer, pipeline=pipeline, ts_size=ts_size, reference=reference)
    except BaseException:
        window.destroy()
        raise
    with viewer:
        if compare_args is not None:
            kind, options, look_file = compare_args
            if look_file is not None:
                viewer.load_compare_look(look_file)
            else:
                viewer.set_compare(kind, **options)
            if viewer.compare.kind != kind:  # what the viewer refused, it says in its status
                raise DermisError(f"--compare {compare}: {viewer.status}")
        viewer.run(frames=frames, screenshot=screenshot, with_ui=with_ui)
