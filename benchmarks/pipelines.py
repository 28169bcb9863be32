"""Frame and pass times of both pipelines on one scene, measured in one run.

    python benchmarks/pipelines.py [SCENE] [--size 1280x720] [--frames 5]

Each pass is timed with a GPU sync before and after (Renderer.profile), so the passes
sum to a little more than an unprofiled frame, which is timed separately.
"""

from __future__ import annotations

import argparse
import statistics
import time

from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene


def measure(renderer, frames, **kwargs):
    renderer.profile = False
    renderer.render(**kwargs)  # compile and allocate outside the timing
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        renderer.render(**kwargs)
        times.append((time.perf_counter() - start) * 1000.0)
    renderer.profile = True
    passes: dict[str, list[float]] = {}
    for _ in range(frames):
        renderer.render(**kwargs)
        for name, ms in renderer.last_timings.items():
            passes.setdefault(name, []).append(ms)
    renderer.profile = False
    return statistics.median(times), {k: statistics.median(v) for k, v in passes.items()}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("scene", nargs="?", default=None)
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=5)
    args = parser.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    scene = load_scene(args.scene)
    with Renderer(scene, size=(w, h)) as renderer:
        print(f"{scene.source} at {w}x{h}, {renderer.ctx.info['GL_RENDERER']}, median of {args.frames} frames")
        base, passes = measure(renderer, args.frames)
        print(f"single-pass: {base:7.1f} ms/frame  " + "  ".join(f"{k} {v:.1f}" for k, v in passes.items()))
        for ts in (512, 1024, 2048):
            frame, passes = measure(renderer, args.frames, pipeline="texture-space", ts_size=ts)
            print(f"texture-space ts={ts:4d}: {frame:7.1f} ms/frame ({frame / base:.2f}x)  "
                  + "  ".join(f"{k} {v:.1f}" for k, v in passes.items()))


if __name__ == "__main__":
    main()
