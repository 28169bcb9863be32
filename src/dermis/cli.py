"""The ``dermis`` command line. Every user mistake ends here as one line on stderr and exit 2."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from .cli_bake import bake_app
from .cli_bench import bench
from .cli_batch import batch
from .cli_common import (ConfineOpt, DisableOpt, EnableOpt, EnvironmentOpt, MapOpt, OneLineUsageErrors, PresetOpt,
                         SamplesOpt, SceneArg, SetOpt, ShadingOpt, LookOpt, UnitsOpt, UvOpt, ViewOpt, check_samples, err,
                         guarded, notice, out, parse_size, scene_from_flags)
from .cli_profile import profile
from .cli_reference import compare, reference
from .cli_view import view
from .params import LAYERS, PARAMETERS, PIPELINES, PRESETS, SECTIONS, SHADINGS, TECHNIQUES

app = typer.Typer(
    cls=OneLineUsageErrors,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="dermis: real-time realistic skin shading (after 'Realistic Shading of Human Skin in Real Time').",
)


@app.command()
@guarded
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
    samples: SamplesOpt = 4,
    preset: PresetOpt = None,
    environment: EnvironmentOpt = None,
    pipeline: Annotated[str, typer.Option("--pipeline", help="single-pass | texture-space (§6)")] = "single-pass",
    ts_size: Annotated[Optional[int], typer.Option("--ts-size", help="texture-space lighting resolution; default: from the head's size on screen")] = None,
    confine: ConfineOpt = None,
    shading: ShadingOpt = None,
    look: LookOpt = None,
):
    """Render a scene (or the default head) to a PNG or EXR file."""
    from .output import check_frame, check_output_path, output_encoding, write_image
    from .params import check_layer
    from .render.renderer import Renderer, check_pipeline, check_ts_size

    check_output_path(out_path)
    dims = parse_size(size)
    check_layer(layer)
    check_samples(samples)
    check_pipeline(pipeline)
    if ts_size is not None:
        check_ts_size(ts_size)
    start = time.perf_counter()
    scene = scene_from_flags(source, maps, uv_origin, units_per_meter, view, sets, enable, disable, preset,
                             environment, confine, shading, look)
    with Renderer(scene, size=dims, samples=samples) as renderer:
        for line in renderer.notices:
            notice(line)
        image = renderer.render(layer=layer, encoding=output_encoding(out_path), pipeline=pipeline, ts_size=ts_size)
    check_frame(image, f"the render of {scene.source}")
    write_image(out_path, image)
    err.print(f"wrote {out_path} ({image.shape[1]}x{image.shape[0]}, {scene.source}, {time.perf_counter() - start:.2f} s)", soft_wrap=True)


@app.command()
def info(as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False):
    """List every parameter, technique and layer, from the one parameter table."""
    from .reference.compare import MODES
    from .reference.scenes import all_names
    from .scene.maps import MAP_KINDS

    data = {
        "parameters": [
            {"name": p.name, "default": p.default, "min": p.min, "max": p.max, "units": p.units, "doc": p.doc, "kind": p.kind,
             "section": p.section}
            for p in PARAMETERS
        ],
        "techniques": [{"name": t.name, "default": t.default, "doc": t.doc, "maps": list(t.maps), "section": t.section}
                       for t in TECHNIQUES],
        "sections": [{"name": s.name, "title": s.title} for s in SECTIONS],
        "layers": [{"name": layer.name, "doc": layer.doc} for layer in LAYERS],
        "pipelines": list(PIPELINES),
        "presets": [{"name": p.name, "rig": p.rig, "doc": p.doc, "values": p.values} for p in PRESETS],
        "shadings": [{"name": s.name, "doc": s.doc, "techniques": s.techniques} for s in SHADINGS],
        "maps": [{"kind": k.name, "color_space": k.color_space, "doc": k.doc} for k in MAP_KINDS.values()],
        "compare_modes": [{"name": m.name, "pipeline": m.pipeline, "doc": m.doc} for m in MODES],
        "canonical_scenes": all_names(),
    }
    if as_json:
        out.print(json.dumps(data, indent=2), soft_wrap=True, markup=False)
        return
    from rich.table import Table

    for title, rows, columns in (
        ("parameters", data["parameters"], ("name", "section", "default", "min", "max", "units", "doc")),
        ("techniques", data["techniques"], ("name", "section", "default", "maps", "doc")),
        ("layers", data["layers"], ("name", "doc")),
        ("presets", data["presets"], ("name", "doc")),
        ("shadings", data["shadings"], ("name", "doc")),
        ("maps", data["maps"], ("kind", "color_space", "doc")),
        ("compare modes (dermis compare)", data["compare_modes"], ("name", "pipeline", "doc")),
    ):
        table = Table(title=title, title_justify="left")
        for c in columns:
            table.add_column(c)
        for row in rows:
            table.add_row(*(str(row[c]) for c in columns))
        out.print(table)
    out.print(f"canonical scenes (dermis reference / compare): {', '.join(data['canonical_scenes'])}", soft_wrap=True)


app.add_typer(bake_app, name="bake")
app.command()(reference)
app.command()(compare)
app.command()(bench)
app.command()(batch)
app.command()(profile)
app.command()(view)


def main() -> None:
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":
    main()
