"""The viewer orbiting a head, driven headless as a user's mouse would: frames per second while
dragging, with the adaptive resolution and without, and how long after the drag ends the window
shows the full-resolution image again.

    python benchmarks/viewer_orbit.py [--size 1280x720] [--frames 60] [--scene examples/lee-perry-smith.toml]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import Counter
from pathlib import Path

from dermis.scene.scene import load_scene
from dermis.viewer.adaptive import DEFAULT_TARGET_FPS
from dermis.viewer.app import Viewer, open_window

ROOT = Path(__file__).resolve().parents[1]


def orbit(viewer: Viewer, frames: int) -> dict:
    """Drag the view ``frames`` frames (4 px a frame, as a slow hand), then release; time both."""
    x, y = viewer.window.width - 300, viewer.window.height // 2
    viewer.mouse_position_event(x, y, 0, 0)
    viewer.frame()
    viewer.mouse_press_event(x, y, viewer.window.mouse.left)
    widths, renders = Counter(), []
    start = time.perf_counter()
    for i in range(frames):
        viewer.mouse_drag_event(x + 4 * (i + 1), y, 4, 0)
        viewer.frame()
        widths[viewer.image.shape[1]] += 1
        renders.append(viewer.render_ms)
    dragging_s = time.perf_counter() - start
    viewer.mouse_release_event(x + 4 * frames, y, viewer.window.mouse.left)
    released = time.perf_counter()
    while True:  # the frame loop goes on as `dermis view` runs it
        viewer.frame()
        if not viewer.reduced:
            break
    return {"fps": frames / dragging_s, "render_ms": statistics.median(renders),
            "widths": dict(sorted(widths.items())), "full_image_after_s": time.perf_counter() - released}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--scene", default=str(ROOT / "examples" / "lee-perry-smith.toml"))
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    viewer = Viewer(open_window(size, headless=True), load_scene(args.scene))
    try:
        viewer.frame()
        viewer.frame()
        results = {}
        for label, fps in (("full resolution", 0.0), (f"adaptive, target {DEFAULT_TARGET_FPS:g} fps", DEFAULT_TARGET_FPS)):
            viewer.set_target_fps(fps)
            orbit(viewer, 10)  # warm: programs compiled, the resolution learned
            results[label] = orbit(viewer, args.frames)
    finally:
        viewer.close()
    print(f"{args.scene}, {size[0]}x{size[1]} window, {args.frames} frames of orbit")
    for label, r in results.items():
        print(f"  {label:26s} {r['fps']:5.1f} fps  render {r['render_ms']:5.1f} ms  widths {r['widths']}  "
              f"full image {r['full_image_after_s'] * 1000:.0f} ms after release")
    print(json.dumps(results))


if __name__ == "__main__":
    main()
