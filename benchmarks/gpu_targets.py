"""The GPU targets of the benchmark, measured in one short run: single pass at 1920x1080 and
texture space at ts 2048, each shaded from the visibility buffer and drawn forward.

    python benchmarks/gpu_targets.py [SCENE] [--frames 200]

Targets: >= 1000 fps single pass at 1920x1080, >= 500 fps texture space at ts 2048 (frames
with the GPU finished, no read back). Prints a table and one JSON line. On a software
rasteriser it runs too, slowly; use --frames 3 there.
"""

from __future__ import annotations

import argparse
import json

from dermis.bench import bench
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

CASES = (("single-pass", (1920, 1080), None, 1000.0), ("texture-space", (1920, 1080), 2048, 500.0))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scene", nargs="?", default=None)
    parser.add_argument("--frames", type=int, default=200)
    args = parser.parse_args()
    rows = []
    with Renderer(load_scene(args.scene), size=CASES[0][1]) as renderer:
        for pipeline, size, ts_size, target in CASES:
            renderer.size = size
            for visibility in (True, False):
                renderer.visibility_buffer = visibility
                result = bench(renderer, args.frames, pipeline, ts_size)
                rows.append({"pipeline": pipeline, "size": list(size), "ts_size": ts_size,
                             "shading": "visibility buffer" if visibility else "forward",
                             "fps": result["fps"], "frame_ms": result["frame_ms"]["median"], "target_fps": target,
                             "met": result["fps"] >= target, "renderer": result["renderer"]})
    for r in rows:
        ts = f" ts {r['ts_size']}" if r["ts_size"] else ""
        print(f"{r['pipeline']}{ts} {r['size'][0]}x{r['size'][1]}, {r['shading']:17s}: {r['fps']:8.1f} fps "
              f"({r['frame_ms']:.2f} ms)  target {r['target_fps']:.0f}: {'met' if r['met'] else 'not met'}")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
