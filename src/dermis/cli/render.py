"""``dermis render``: one scene (or the default head) to a PNG or EXR file."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import (ConfineOpt, DisableOpt, EnableOpt, EnvironmentOpt, LookOpt, MapOpt, PresetOpt, SamplesOpt,
                     SceneArg, SetOpt, ShadingOpt, UnitsOpt, UvOpt, ViewOpt, check_samples, err, guarded, notice,
                     parse_size, scene_from_flags)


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
    from ..output import check_frame, check_output_path, output_encoding, write_image
    from ..params import check_layer
    from ..render.renderer import Renderer, check_pipeline, check_ts_size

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
