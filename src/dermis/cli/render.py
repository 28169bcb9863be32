"""``dermis render``: one scene (or the default head) to a PNG or EXR file."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import DermisError

from .common import (AnimationOpt, ConfineOpt, DisableOpt, EnableOpt, EnvironmentOpt, FpsOpt, LookOpt, MapOpt,
                     MorphOpt, PresetOpt, SamplesOpt, SceneArg, SetOpt, ShadingOpt, TimeOpt, UnitsOpt, UvOpt, ViewOpt,
                     check_samples, err, guarded, notice, parse_morphs, parse_size, scene_from_flags)


@guarded
def render(
    source: SceneArg = None,
    out_path: Annotated[Path, typer.Option("--out", "-o", help="output image: .png (sRGB 8-bit) or .exr (linear half); with --time A:B, OUT_0000.png ... or one .mp4")] = Path("head.png"),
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
    morph: MorphOpt = None,
    animation: AnimationOpt = None,
    at_time: TimeOpt = None,
    fps: FpsOpt = 24.0,
):
    """Render a scene (or the default head) to a PNG or EXR file, or a frame sequence (--time A:B) to
    numbered images or an .mp4."""
    from ..animation.sequence import frame_times, is_video, parse_time
    from ..output import check_output_path, output_encoding
    from ..params import check_layer
    from ..render.renderer import check_pipeline, check_ts_size

    start, end = parse_time(at_time) if at_time is not None else (None, None)
    dims = parse_size(size)
    video = is_video(out_path)
    if video:
        _check_video(out_path, end, dims)
    else:
        check_output_path(out_path)
    check_layer(layer)
    check_samples(samples)
    check_pipeline(pipeline)
    if ts_size is not None:
        check_ts_size(ts_size)
    morphs = parse_morphs(morph)
    times = frame_times(start, end, fps) if end is not None else [start]
    began = time.perf_counter()
    scene = scene_from_flags(source, maps, uv_origin, units_per_meter, view, sets, enable, disable, preset,
                             environment, confine, shading, look)
    encoding = "srgb" if video else output_encoding(out_path)
    frames = _render_frames(scene, dims, samples, times, animation, morphs,
                            dict(layer=layer, encoding=encoding, pipeline=pipeline, ts_size=ts_size))
    what = _write_frames(frames, out_path, len(times), video, dims, fps)
    err.print(f"wrote {what} ({dims[0]}x{dims[1]}, {scene.source}, {time.perf_counter() - began:.2f} s)", soft_wrap=True)


def _check_video(out_path: Path, end, dims) -> None:
    from ..user_paths import output_file
    from ..video import check_video_size

    if end is None:
        raise DermisError(f"{out_path}: a video needs frames; give --time A:B (for example --time 0:4)")
    check_video_size(dims)
    output_file(out_path, "output video")


def _render_frames(scene, dims, samples, times, animation, morphs, options):
    """Each frame of ``times`` (one None: a still, posed only by --morph and the scene's [morphs]), rendered."""
    from ..output import check_frame
    from ..render.renderer import Renderer
    from ..settings import scene_pose

    poses = [scene_pose(scene, animation, t, morphs) for t in times]  # every pose checked before the first frame
    with Renderer(scene, size=dims, samples=samples) as renderer:
        for line in renderer.notices:
            notice(line)
        for t, pose in zip(times, poses):
            renderer.set_pose(pose)
            image = renderer.render(**options)
            check_frame(image, f"the render of {scene.source}" + (f" at {t:g} s" if t is not None else ""))
            yield image


def _write_frames(frames, out_path: Path, count: int, video: bool, dims, fps: float) -> str:
    """Write the frames as they come: one image, numbered images, or one video; what was written, in words."""
    from ..animation.sequence import frame_path
    from ..output import write_image

    if video:
        from ..video import video_writer

        with video_writer(out_path, dims, fps) as write:
            for image in frames:
                write(image)
        return f"{out_path} ({count} frames at {fps:g} fps)"
    if count == 1:
        write_image(out_path, next(iter(frames)))
        return str(out_path)
    for i, image in enumerate(frames):
        write_image(frame_path(out_path, i, count), image)
    return f"{frame_path(out_path, 0, count)} .. {frame_path(out_path, count - 1, count).name} ({count} frames)"
