"""Milliseconds per frame over resolutions and --ts-size, with a plot (matplotlib).

    python benchmarks/sweep.py [SCENE] [--frames 3] [--out docs/images/performance-sweep.png]
"""

from __future__ import annotations

import argparse
import json

from dermis.bench import bench
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

SIZES = [(320, 180), (640, 360), (1280, 720), (1920, 1080)]
TS_SIZES = [256, 512, 1024, 2048]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scene", nargs="?", default=None)
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--out", default="docs/images/performance-sweep.png")
    args = parser.parse_args()
    rows = []
    with Renderer(load_scene(args.scene), size=SIZES[0]) as renderer:
        for size in SIZES:
            renderer.size = size
            rows.append({"size": size, "pipeline": "single-pass",
                         "ms": bench(renderer, args.frames)["readback_frame_ms"]["median"]})
        renderer.size = (1280, 720)
        for ts in TS_SIZES:
            rows.append({"size": (1280, 720), "pipeline": f"texture-space {ts}",
                         "ms": bench(renderer, args.frames, "texture-space", ts)["readback_frame_ms"]["median"]})
    print(json.dumps(rows, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    single = [r for r in rows if r["pipeline"] == "single-pass"]
    a.plot([r["size"][0] * r["size"][1] / 1e6 for r in single], [r["ms"] for r in single], "o-")
    a.set_xlabel("megapixels"), a.set_ylabel("ms per frame (read back)"), a.set_title("single pass")
    ts = [r for r in rows if r["pipeline"].startswith("texture")]
    b.plot(TS_SIZES, [r["ms"] for r in ts], "o-", label="texture-space")
    b.axhline(single[2]["ms"], color="grey", linestyle="--", label="single pass")
    b.set_xscale("log", base=2), b.set_xlabel("--ts-size"), b.set_title("1280x720"), b.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
