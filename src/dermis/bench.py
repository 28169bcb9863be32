"""Measured speed: frame, pass and Python times of the renderer, and the raster floor.

Per frame, after a warm-up: the Python time spent issuing the frame (this thread's CPU
time, GPU work excluded where the driver runs it elsewhere), the frame time with the GPU
finished, and the frame time including the read back into a numpy array. The GPU time of
each pass comes from timer queries in a separate profiled loop (each pass synced), so it
never slows the frames measured above. ``floor=True`` runs the same passes with a trivial
fragment shader: the least this machine needs to draw those pixels.
"""

from __future__ import annotations

import statistics
import time

from .render.context import renderer_name


def _stats(values) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def measure(renderer, frames: int = 20, warmup: int = 3, pipeline: str = "single-pass", ts_size=None) -> dict:
    kwargs = {"pipeline": pipeline, "ts_size": ts_size}
    ctx = renderer.ctx
    for _ in range(warmup):  # compile, allocate, fill caches
        renderer.render(**kwargs)
    python_ms, frame_ms, readback_ms = [], [], []
    for _ in range(frames):
        ctx.finish()
        wall, cpu = time.perf_counter(), time.thread_time()
        renderer.draw(**kwargs)
        python_ms.append((time.thread_time() - cpu) * 1000.0)
        ctx.finish()
        frame_ms.append((time.perf_counter() - wall) * 1000.0)
    for _ in range(frames):
        ctx.finish()
        wall = time.perf_counter()
        renderer.render(**kwargs)
        readback_ms.append((time.perf_counter() - wall) * 1000.0)
    # Each pass timed as it runs; the map packs and shadow maps are redrawn only when their
    # inputs change, so here they are invalidated first to time them too.
    passes: dict[str, list[float]] = {}
    renderer.profile = True
    try:
        for _ in range(max(3, frames // 4)):
            renderer.invalidate()
            renderer.render(**kwargs)
            for name, ms in renderer.last_gpu_timings.items():
                passes.setdefault(name, []).append(ms)
    finally:
        renderer.profile = False
    frame = _stats(frame_ms)
    return {
        "frame_ms": frame,
        "readback_frame_ms": _stats(readback_ms),
        "python_ms": _stats(python_ms),
        "fps": 1000.0 / frame["median"],
        "passes": [{"name": name, "gpu_ms": _stats(values)} for name, values in passes.items()],
        "size": list(renderer.size),
        "pipeline": pipeline,
        "ts_size": renderer._texture_space.size if pipeline == "texture-space" and renderer._texture_space else None,
        "samples": renderer.samples,
        "renderer": renderer_name(ctx),
    }


def bench(renderer, frames: int = 20, pipeline: str = "single-pass", ts_size=None, floor: bool = False) -> dict:
    """The measurement, and with ``floor`` the same passes unshaded beside it."""
    result = measure(renderer, frames, pipeline=pipeline, ts_size=ts_size)
    if floor:
        renderer.floor = True
        try:
            result["floor"] = measure(renderer, frames, pipeline=pipeline, ts_size=ts_size)
        finally:
            renderer.floor = False
        result["shading_over_floor"] = result["frame_ms"]["median"] / result["floor"]["frame_ms"]["median"]
    return result
