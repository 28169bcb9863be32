"""The peer's dataset loop: pyrender renders the head once per item with the light moved, reads the frame
back and writes it as a PNG, as a dataset script built on pyrender does (run in its own venv: pyrender
needs numpy < 2; dataset_throughput.py runs it). Prints one JSON line: {"items_per_s": ...}.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402
import pyrender  # noqa: E402
import trimesh  # noqa: E402
from PIL import Image  # noqa: E402


def _light_pose(azimuth: float, elevation: float, camera_pose: np.ndarray) -> np.ndarray:
    """A directional light's pose: the camera's, turned by azimuth and elevation (degrees)."""
    a, e = math.radians(azimuth), math.radians(elevation)
    turn_y = np.array([[math.cos(a), 0, math.sin(a), 0], [0, 1, 0, 0], [-math.sin(a), 0, math.cos(a), 0], [0, 0, 0, 1]])
    turn_x = np.array([[1, 0, 0, 0], [0, math.cos(e), -math.sin(e), 0], [0, math.sin(e), math.cos(e), 0], [0, 0, 0, 1]])
    return camera_pose @ turn_y @ turn_x


def main() -> None:
    args = json.loads(sys.argv[1])
    mesh = trimesh.load(args["mesh"], force="mesh", process=False)
    mesh.visual = trimesh.visual.TextureVisuals(uv=mesh.visual.uv, image=Image.open(args["color"]))
    scene = pyrender.Scene(ambient_light=[0.05, 0.05, 0.05], bg_color=[0.02, 0.021, 0.024, 1.0])
    scene.add(pyrender.Mesh.from_trimesh(mesh, smooth=True))
    w, h = args["size"]
    camera_pose = np.array(args["camera_pose"])
    scene.add(pyrender.PerspectiveCamera(yfov=math.radians(args["fov_y"]), aspectRatio=w / h), pose=camera_pose)
    light = scene.add(pyrender.DirectionalLight(color=np.ones(3), intensity=3.0), pose=camera_pose)
    renderer = pyrender.OffscreenRenderer(w, h)
    out = Path(args["out"])
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(1)
    start = time.perf_counter()
    for k in range(args["items"]):
        scene.set_pose(light, _light_pose(rng.uniform(-80, 80), rng.uniform(0, 50), camera_pose))
        color, _ = renderer.render(scene)
        Image.fromarray(color).save(out / f"{k:06d}.png", compress_level=1)
    seconds = time.perf_counter() - start
    renderer.delete()
    print(json.dumps({"items_per_s": args["items"] / seconds, "renderer": "pyrender " + pyrender.__version__}))


if __name__ == "__main__":
    main()
