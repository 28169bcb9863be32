"""``dermis bench``: measured speed of every pass, the raster floor beside it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import ShadingOpt, LookOpt, check_samples, guarded, out, parse_size, scene_from_flags
from ..errors import DermisError


@guarded
def bench(
    source: Annotated[Optional[Path], typer.Argument(help="mesh or scene; none: the default head")] = None,
    sizes: Annotated[Optional[list[str]], typer.Option("--size", help="WIDTHxHEIGHT, repeatable")] = None,
    pipeline: Annotated[str, typer.Option("--pipeline", help="single-pass | texture-space")] = "single-pass",
    ts_size: Annotated[Optional[int], typer.Option("--ts-size", help="texture-space resolution")] = None,
    frames: Annotated[int, typer.Option("--frames", help="frames measured per figure")] = 20,
    floor: Annotated[bool, typer.Option("--floor", help="also run the same passes with trivial shaders")] = False,
    moving: Annotated[bool, typer.Option("--moving", help="change the view every frame, as orbiting does "
                                                         "(shadow maps redrawn each frame)")] = False,
    forward: Annotated[bool, typer.Option("--forward", help="shade every fragment drawn instead of "
                                                           "a visibility buffer")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False,
    maps: Annotated[Optional[list[str]], typer.Option("--map", help="KIND[@srgb|@linear]=PATH, repeatable")] = None,
    uv_origin: Annotated[Optional[str], typer.Option("--uv-origin")] = None,
    units_per_meter: Annotated[Optional[float], typer.Option("--units-per-meter")] = None,
    sets: Annotated[Optional[list[str]], typer.Option("--set", help="NAME=VALUE, repeatable")] = None,
    preset: Annotated[Optional[str], typer.Option("--preset")] = None,
    enable: Annotated[Optional[list[str]], typer.Option("--enable")] = None,
    disable: Annotated[Optional[list[str]], typer.Option("--disable")] = None,
    samples: Annotated[int, typer.Option("--samples", help="MSAA samples")] = 4,
    shading: ShadingOpt = None,
    look: LookOpt = None,
):
    """Warm up, then time frames, passes and Python per frame; median, min and max."""
    from ..bench import bench as run_bench
    from ..render.renderer import Renderer, check_pipeline, check_ts_size

    check_pipeline(pipeline)
    if ts_size is not None:
        check_ts_size(ts_size)
    check_samples(samples)
    if not 1 <= frames <= 10000:
        raise DermisError(f"--frames {frames} is out of range [1, 10000]")
    dims = [parse_size(s) for s in (sizes or ["1280x720"])]
    scene = scene_from_flags(source, maps, uv_origin, units_per_meter, None, sets, enable, disable, preset,
                             shading=shading, look=look)
    results = []
    with Renderer(scene, size=dims[0], samples=samples) as renderer:
        renderer.visibility_buffer = not forward
        for size in dims:
            renderer.size = size
            results.append(run_bench(renderer, frames, pipeline, ts_size, floor, moving))
    if as_json:
        out.print(json.dumps(results[0] if len(results) == 1 else results, indent=2), markup=False, soft_wrap=True)
        return
    from rich.table import Table

    for r in results:
        table = Table(title=f"{scene.source}, {r['size'][0]}x{r['size'][1]}, {r['pipeline']}"
                            f"{' ts ' + str(r['ts_size']) if r['ts_size'] else ''}, {r['samples']}x MSAA, "
                            f"{'view moving' if r['moving'] else 'static view'}, "
                            f"{'visibility buffer' if r['visibility_buffer'] else 'forward'}, {r['renderer']}",
                      title_justify="left")
        for column in ("figure", "median ms", "min ms", "max ms"):
            table.add_column(column, justify="right" if column != "figure" else "left")
        rows = [("frame (GPU finished)", r["frame_ms"]), ("frame + read back", r["readback_frame_ms"]),
                ("Python per frame", r["python_ms"]),
                ("issuing thread CPU", r["issuing_cpu_ms"])]
        rows += [(f"  pass {p['name']} (GPU)", p["gpu_ms"]) for p in r["passes"]]
        if "floor" in r:
            rows.append(("raster floor frame", r["floor"]["frame_ms"]))
        for label, stats in rows:
            table.add_row(label, f"{stats['median']:.2f}", f"{stats['min']:.2f}", f"{stats['max']:.2f}")
        out.print(table)
        line = f"{r['fps']:.1f} fps"
        if "floor" in r:
            line += f"; shading costs {r['shading_over_floor']:.1f}x the raster floor"
        out.print(line)
