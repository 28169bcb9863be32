"""`dermis bench`: the figures it reports exist and are consistent (never a timing threshold)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from dermis.cli import app


def test_bench_json_has_every_figure_and_the_floor():
    result = CliRunner().invoke(app, ["bench", "--size", "64x48", "--frames", "2", "--floor", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    for key in ("frame_ms", "readback_frame_ms", "python_ms"):
        assert set(data[key]) == {"median", "min", "max"} and data[key]["min"] <= data[key]["median"] <= data[key]["max"]
    assert data["size"] == [64, 48] and data["pipeline"] == "single-pass" and data["renderer"]
    names = [p["name"] for p in data["passes"]]
    assert names[:6] == ["packs", "shadows", "visibility", "cells", "shade", "output"] and all(p["gpu_ms"]["median"] >= 0 for p in data["passes"])
    assert data["fps"] > 0 and data["floor"]["frame_ms"]["median"] > 0 and data["shading_over_floor"] > 0


def test_bench_texture_space_reports_its_passes():
    result = CliRunner().invoke(app, ["bench", "--size", "48x48", "--frames", "1", "--pipeline", "texture-space",
                                      "--ts-size", "128", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert {"ts-light", "ts-dilate", "ts-blur", "shade"} <= {p["name"] for p in data["passes"]}
    assert data["ts_size"] == 128


def test_bench_refuses_bad_flags():
    result = CliRunner().invoke(app, ["bench", "--frames", "0"])
    assert result.exit_code == 2 and "--frames" in result.output


def test_moving_view_redraws_the_shadow_maps_every_frame_and_a_static_one_never(ctx):
    from dermis.bench import measure
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    scene = load_scene()
    with Renderer(scene, size=(48, 32), ctx=ctx) as renderer:
        drawn = []
        shadow_pass = renderer._shadow_pass
        renderer._shadow_pass = lambda projections: (drawn.append(1), shadow_pass(projections))
        renderer.render()
        static = measure(renderer, frames=2, warmup=0)
        static_draws = len(drawn)
        moving = measure(renderer, frames=2, warmup=0, moving=True)
        assert renderer.scene is scene  # the view is put back
    # the profiled frames invalidate on purpose: max(3, frames // 4) = 3 of them
    profiled = 3
    assert static["moving"] is False and moving["moving"] is True
    assert static_draws - 1 == profiled                     # the first render drew them; static frames reused them
    assert len(drawn) - static_draws >= 3 * 2 + profiled    # frame, Python and read-back loops redrew them
