"""The ``dermis`` command line. Every user mistake ends here as one line on stderr and exit 2."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console
from rich.markup import escape

from .errors import DermisError
from .params import LAYERS, PARAMETERS, PIPELINES, PRESETS, TECHNIQUES, ParamError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="dermis: real-time realistic skin shading (after 'Realistic Shading of Human Skin in Real Time').",
)
err = Console(stderr=True, highlight=False)
out = Console(highlight=False)

EXIT_USER_ERROR = 2


def fail(message: str) -> typer.Exit:
    from rich.markup import escape

    # the message is the user's data (paths, TOML keys such as [[lights]]): never rich markup
    err.print(f"[bold red]error:[/] {escape(message)}", markup=True, soft_wrap=True)
    return typer.Exit(EXIT_USER_ERROR)


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise DermisError(f"--size '{text}': write it as WIDTHxHEIGHT, for example 1280x720") from None
    from .render.renderer import check_size

    return check_size((w, h))


SceneArg = Annotated[Optional[Path], typer.Argument(help="mesh (.glb/.gltf/.obj) or scene (.toml); none: the default head")]
MapOpt = Annotated[Optional[list[str]], typer.Option("--map", help="KIND[@srgb|@linear]=PATH, repeatable")]
UvOpt = Annotated[Optional[str], typer.Option("--uv-origin", help="where v=0 lies in the images: top-left (glTF) or bottom-left (OBJ/OpenGL)")]
UnitsOpt = Annotated[Optional[float], typer.Option("--units-per-meter", help="mesh units in one metre")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="NAME=VALUE, repeatable; `dermis info` lists the names")]
ViewOpt = Annotated[Optional[str], typer.Option("--view", help="front | left | right | back")]
PresetOpt = Annotated[Optional[str], typer.Option("--preset", help="light situation: three-point | outdoor | front | backlit")]
EnableOpt = Annotated[Optional[list[str]], typer.Option("--enable", help="switch a technique on, repeatable")]
DisableOpt = Annotated[Optional[list[str]], typer.Option("--disable", help="switch a technique off, repeatable")]
EnvironmentOpt = Annotated[Optional[Path], typer.Option(
    "--environment", help="environment light: an equirectangular .hdr/.exr or a baked environment folder")]


def _scene_from_flags(source, maps, uv_origin, units_per_meter, view, sets, enable, disable, preset=None,
                      environment=None):
    from .params import parse_assignment
    from .scene.scene import MapRequest, load_scene

    requests = [MapRequest.parse(m) for m in maps or []]
    assignments = [parse_assignment(s) for s in sets or []]
    for name in (enable or []) + (disable or []):
        from .params import technique

        technique(name)
    if preset is not None:
        from .params import preset as preset_spec

        preset_spec(preset)
    scene = load_scene(source, maps=requests, uv_origin=uv_origin, units_per_meter=units_per_meter, view=view,
                       preset=preset, environment=environment)
    for name, value in assignments:
        scene.params[name] = value
    for name in enable or []:
        scene.params.set_technique(name, True)
    for name in disable or []:
        scene.params.set_technique(name, False)
    for notice in scene.notices:
        err.print(f"[yellow]notice:[/] {escape(notice)}", markup=True, soft_wrap=True)
    return scene


@app.command()
def render(
    source: SceneArg = None,
    out_path: Annotated[Path, typer.Option("--out", "-o", help="output image: .png (sRGB 8-bit) or .exr (linear half)")] = Path("head.png"),
    size: Annotated[str, typer.Option("--size", help="WIDTHxHEIGHT")] = "1280x720",
    maps: MapOpt = None,
    uv_origin: UvOpt = None,
    units_per_meter: UnitsOpt = None,
    sets: SetOpt = None,
    view: ViewOpt = None,
    layer: Annotated[str, typer.Option("--layer", help="render one layer alone; `dermis info` lists them")] = "final",
    enable: EnableOpt = None,
    disable: DisableOpt = None,
    samples: Annotated[int, typer.Option("--samples", help="MSAA samples (0 = off)")] = 4,
    preset: PresetOpt = None,
    environment: EnvironmentOpt = None,
    pipeline: Annotated[str, typer.Option("--pipeline", help="single-pass | texture-space (§6)")] = "single-pass",
    ts_size: Annotated[Optional[int], typer.Option("--ts-size", help="texture-space lighting resolution; default: from the head's size on screen")] = None,
):
    """Render a scene (or the default head) to a PNG or EXR file."""
    try:
        from .output import check_output_path, output_encoding, write_image
        from .params import check_layer

        check_output_path(out_path)
        dims = parse_size(size)
        check_layer(layer)
        if not 0 <= samples <= 16:
            raise DermisError(f"--samples {samples} is out of range [0, 16]")
        from .render.renderer import check_pipeline, check_ts_size

        check_pipeline(pipeline)
        if ts_size is not None:
            check_ts_size(ts_size)
        start = time.perf_counter()
        scene = _scene_from_flags(source, maps, uv_origin, units_per_meter, view, sets, enable, disable, preset,
                                  environment)
        from .render.renderer import Renderer

        with Renderer(scene, size=dims, samples=samples) as renderer:
            image = renderer.render(layer=layer, encoding=output_encoding(out_path), pipeline=pipeline, ts_size=ts_size)
        write_image(out_path, image)
        err.print(f"wrote {out_path} ({image.shape[1]}x{image.shape[0]}, {scene.source}, {time.perf_counter() - start:.2f} s)", soft_wrap=True)
    except (DermisError, ParamError) as exc:
        raise fail(str(exc)) from None


@app.command()
def info(as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False):
    """List every parameter, technique and layer, from the one parameter table."""
    from .scene.maps import MAP_KINDS

    data = {
        "parameters": [
            {"name": p.name, "default": p.default, "min": p.min, "max": p.max, "units": p.units, "doc": p.doc, "kind": p.kind}
            for p in PARAMETERS
        ],
        "techniques": [{"name": t.name, "default": t.default, "doc": t.doc, "maps": list(t.maps)} for t in TECHNIQUES],
        "layers": [{"name": layer.name, "doc": layer.doc} for layer in LAYERS],
        "pipelines": list(PIPELINES),
        "presets": [{"name": p.name, "rig": p.rig, "doc": p.doc, "values": p.values} for p in PRESETS],
        "maps": [{"kind": k.name, "color_space": k.color_space, "doc": k.doc} for k in MAP_KINDS.values()],
    }
    if as_json:
        out.print(json.dumps(data, indent=2), soft_wrap=True, markup=False)
        return
    from rich.table import Table

    for title, rows, columns in (
        ("parameters", data["parameters"], ("name", "default", "min", "max", "units", "doc")),
        ("techniques", data["techniques"], ("name", "default", "maps", "doc")),
        ("layers", data["layers"], ("name", "doc")),
        ("presets", data["presets"], ("name", "doc")),
        ("maps", data["maps"], ("kind", "color_space", "doc")),
    ):
        table = Table(title=title, title_justify="left")
        for c in columns:
            table.add_column(c)
        for row in rows:
            table.add_row(*(str(row[c]) for c in columns))
        out.print(table)


from .cli_bake import bake_app  # noqa: E402  (the bake commands need `fail` and `err` above)

app.add_typer(bake_app, name="bake")

from .cli_reference import compare, reference  # noqa: E402

app.command()(reference)
app.command()(compare)

from .cli_bench import bench  # noqa: E402

app.command()(bench)

from .cli_view import view  # noqa: E402

app.command()(view)


def main() -> None:
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":
    main()
