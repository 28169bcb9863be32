"""dermis against a peer, in one run: the same real head, the same camera, the same size.

    python benchmarks/compare_peer.py [--size 1280x720] [--frames 10] [--peer-python .peer-venv/bin/python]

Reports dermis single-pass (every technique on; the same view every frame, and a view that
moves every frame so shadow maps are redrawn) and texture-space (ts 1024), each read back to
numpy, against pyrender's plain PBR frame read back to numpy, as ratios. Both use 4x MSAA
(pyrender's is fixed at 4); ``--samples`` changes dermis' only.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from dermis.bench import bench
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
LPS = ROOT.parent / "shared" / "assets" / "lee-perry-smith"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--peer-python", default=str(ROOT / ".peer-venv" / "bin" / "python"))
    parser.add_argument("--samples", type=int, default=4)
    args = parser.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    scene = load_scene(ROOT / "examples" / "lee-perry-smith.toml")
    with Renderer(scene, size=(w, h), samples=args.samples) as renderer:
        single = bench(renderer, args.frames)
        moving = bench(renderer, args.frames, moving=True)
        texture = bench(renderer, max(3, args.frames // 2), pipeline="texture-space", ts_size=1024)
        cam = renderer.camera()
    pose = np.linalg.inv(cam.view_matrix())  # camera-to-world, as pyrender wants
    peer_args = {"mesh": str(LPS / "LeePerrySmith.glb"), "color": str(LPS / "Map-COL.jpg"), "size": [w, h],
                 "fov_y": cam.fov_y, "camera_pose": pose.tolist(), "frames": args.frames}
    proc = subprocess.run([args.peer_python, str(Path(__file__).with_name("peer_pyrender.py")), json.dumps(peer_args)],
                          capture_output=True, text=True, check=True)
    peer = json.loads(proc.stdout.strip().splitlines()[-1])
    p = peer["frame_ms"]["median"]
    s = single["readback_frame_ms"]["median"]
    m = moving["readback_frame_ms"]["median"]
    t = texture["readback_frame_ms"]["median"]
    print(f"{w}x{h}, real head, {single['renderer']} (peer: {peer['renderer']}), medians of {args.frames} frames, "
          f"dermis {args.samples}x MSAA, pyrender 4x")
    print(f"  pyrender plain PBR frame + read back : {p:8.1f} ms")
    print(f"  dermis single-pass, all techniques    : {s:8.1f} ms   pyrender/dermis = {p / s:.2f}x")
    print(f"  the same, the view moving every frame : {m:8.1f} ms   pyrender/dermis = {p / m:.2f}x")
    print(f"  dermis texture-space, ts 1024          : {t:8.1f} ms   texture-space/single-pass = {t / s:.2f}x")
    print(f"  dermis Python per frame (static/moving): {single['python_ms']['median']:8.2f} / "
          f"{moving['python_ms']['median']:.2f} ms")
    print(json.dumps({"size": [w, h], "samples": args.samples, "pyrender_ms": p, "single_pass_ms": s,
                      "single_pass_moving_ms": m, "texture_space_ms": t,
                      "pyrender_over_single_pass": p / s, "pyrender_over_single_pass_moving": p / m,
                      "texture_space_over_single_pass": t / s, "python_ms": single["python_ms"]["median"],
                      "python_moving_ms": moving["python_ms"]["median"]}))


if __name__ == "__main__":
    main()
