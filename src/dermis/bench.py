"""Measured speed: frame, pass and Python times of the renderer, and the raster floor.

Per frame, after a warm-up: the time spent running Python to issue the frame (dermis and
moderngl's Python layer, every call into the GL driver excluded), this thread's whole CPU
time while issuing it (which on a software rasteriser includes the driver's own vertex and
setup work), the frame time with the GPU finished, and the frame time including the read
back into a numpy array. The GPU time of
each pass comes from timer queries in a separate profiled loop (each pass synced), so it
never slows the frames measured above. ``floor=True`` runs the same passes with a trivial
fragment shader: the least this machine needs to draw those pixels.
"""

from __future__ import annotations

import cProfile
import functools
import itertools
from pathlib import Path
import pstats
import statistics
import time
from contextlib import contextmanager
from dataclasses import replace

from .render.context import renderer_name


def _stats(values) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def _is_driver_call(function: tuple) -> bool:
    """A cProfile entry of moderngl: its extension's methods (``mgl.*``, calls into GL) and its thin
    Python wrappers around them, to which cProfile sometimes books the call's own time."""
    filename, _, name = function
    return (filename == "~" and "of 'mgl." in name) or Path(filename).parent.name == "moderngl" \
        or Path(filename).name == "_moderngl.py"


def _noop() -> None:
    pass


@functools.lru_cache(maxsize=None)
def profiler_cost_per_call_s() -> float:
    """What cProfile (with a CPU-time clock) books per function call on this machine, measured on
    an empty function, as Python's own profile module calibrates itself."""
    calls = 20000
    profile = cProfile.Profile(time.thread_time)
    profile.enable()
    for _ in range(calls):
        _noop()
    profile.disable()
    entries = pstats.Stats(profile).stats
    booked = sum(own for _, _, own, _, _ in entries.values())
    start = time.thread_time()
    for _ in range(calls):
        _noop()
    bare = time.thread_time() - start
    return max(booked - bare, 0.0) / sum(calls for _, calls, _, _, _ in entries.values())


def python_time_ms(renderer, **kwargs) -> float:
    """One frame's Python time: cProfile's own CPU time of every function but moderngl's (its GL
    calls and the thin wrappers around them), less the profiler's own measured cost per call. CPU
    time, because a GL call that waits for the rasteriser (a blit waits for the pass before it) is
    sometimes booked to its Python caller."""
    profile = cProfile.Profile(time.thread_time)
    renderer.ctx.finish()
    profile.enable()
    renderer.draw(**kwargs)
    profile.disable()
    entries = pstats.Stats(profile).stats  # function -> (calls, primitive calls, own time, cumulative, callers)
    own = sum(own for function, (_, _, own, _, _) in entries.items() if not _is_driver_call(function))
    calls = sum(calls for _, calls, _, _, _ in entries.values())
    return 1000.0 * max(own - calls * profiler_cost_per_call_s(), 0.0)


@contextmanager
def _moving_view(renderer, moving: bool):
    """With ``moving``, a callable that changes the view before each frame, as orbiting does: the
    camera (and the camera-space lights with it) moves by a hair, so every per-view product
    (uniform blocks, shadow maps) is redone. Without it, the same frame again and again."""
    scene = renderer.scene
    steps = itertools.cycle((1e-3, 0.0))  # the first frame already differs from the last static one
    try:
        yield (lambda: setattr(renderer, "scene", replace(scene, camera=replace(
            scene.camera, fov_y=scene.camera.fov_y + next(steps))))) if moving else (lambda: None)
    finally:
        renderer.scene = scene


def measure(renderer, frames: int = 20, warmup: int = 3, pipeline: str = "single-pass", ts_size=None,
            moving: bool = False) -> dict:
    with _moving_view(renderer, moving) as step:
        return _measure(renderer, frames, warmup, {"pipeline": pipeline, "ts_size": ts_size}, step) | {"moving": moving}


def _measure(renderer, frames: int, warmup: int, kwargs: dict, step) -> dict:
    pipeline = kwargs["pipeline"]
    ctx = renderer.ctx
    for _ in range(warmup):  # compile, allocate, fill caches
        renderer.render(**kwargs)
    issuing_ms, frame_ms, readback_ms = [], [], []
    for _ in range(frames):
        step()
        ctx.finish()
        wall, cpu = time.perf_counter(), time.thread_time()
        renderer.draw(**kwargs)
        issuing_ms.append((time.thread_time() - cpu) * 1000.0)
        ctx.finish()
        frame_ms.append((time.perf_counter() - wall) * 1000.0)
    python_ms = []
    for _ in range(frames):
        step()
        python_ms.append(python_time_ms(renderer, **kwargs))
    for _ in range(frames):
        step()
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
        "issuing_cpu_ms": _stats(issuing_ms),
        "fps": 1000.0 / frame["median"],
        "passes": [{"name": name, "gpu_ms": _stats(values)} for name, values in passes.items()],
        "size": list(renderer.size),
        "pipeline": pipeline,
        "ts_size": renderer._texture_space.size if pipeline == "texture-space" and renderer._texture_space else None,
        "samples": renderer.samples,
        "visibility_buffer": renderer.visibility_buffer,
        "renderer": renderer_name(ctx),
    }


def bench(renderer, frames: int = 20, pipeline: str = "single-pass", ts_size=None, floor: bool = False,
          moving: bool = False) -> dict:
    """The measurement, and with ``floor`` the same passes unshaded beside it."""
    result = measure(renderer, frames, pipeline=pipeline, ts_size=ts_size, moving=moving)
    if floor:
        renderer.floor = True
        try:
            result["floor"] = measure(renderer, frames, pipeline=pipeline, ts_size=ts_size, moving=moving)
        finally:
            renderer.floor = False
        result["shading_over_floor"] = result["frame_ms"]["median"] / result["floor"]["frame_ms"]["median"]
    return result
