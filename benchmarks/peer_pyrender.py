"""The peer: pyrender's plain PBR frame of the same head, read back to numpy (run in its own venv).

pyrender needs numpy < 2, so it lives in a separate virtual environment:
    python3 -m venv .peer-venv && .peer-venv/bin/pip install "numpy<2" pyrender PyOpenGL pillow
compare_peer.py runs this script there and passes the camera dermis framed, so both draw
the same pixels. Prints one JSON line: {"frame_ms": {...}, "renderer": ...}.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402
import pyrender  # noqa: E402
import trimesh  # noqa: E402
from PIL import Image  # noqa: E402


def main() -> None:
    args = json.loads(sys.argv[1])
    mesh = trimesh.load(args["mesh"], force="mesh", process=False)
    if args.get("color"):
        mesh.visual = trimesh.visual.TextureVisuals(uv=mesh.visual.uv, image=Image.open(args["color"]))
    scene = pyrender.Scene(ambient_light=[0.05, 0.05, 0.05], bg_color=[0.02, 0.021, 0.024, 1.0])
    scene.add(pyrender.Mesh.from_trimesh(mesh, smooth=True))
    w, h = args["size"]
    camera = pyrender.PerspectiveCamera(yfov=np.radians(args["fov_y"]), aspectRatio=w / h)
    scene.add(camera, pose=np.array(args["camera_pose"]))
    scene.add(pyrender.DirectionalLight(color=np.ones(3), intensity=3.0), pose=np.array(args["camera_pose"]))
    renderer = pyrender.OffscreenRenderer(w, h)
    for _ in range(3):
        renderer.render(scene)
    times = []
    for _ in range(args["frames"]):
        start = time.perf_counter()
        color, _ = renderer.render(scene)  # a numpy array: the read back is included
        times.append((time.perf_counter() - start) * 1000.0)
    from OpenGL import GL

    print(json.dumps({"frame_ms": {"median": statistics.median(times), "min": min(times), "max": max(times)},
                      "renderer": GL.glGetString(GL.GL_RENDERER).decode(), "shape": list(color.shape)}))
    renderer.delete()


if __name__ == "__main__":
    main()
