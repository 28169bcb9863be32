"""A face dataset's throughput, in one run: `dermis batch` against pyrender's own loop on the same head.

    python benchmarks/dataset_throughput.py [--items 60] [--sizes 256 512] [--memory 10000] [--json docs/measurements/datasets.json]

dermis: a random sweep of the default head (camera orbit, key light, look) rendered by `dermis batch`'s
pool (1 and 2 workers), the image alone and with the dataset's entries (landmarks, segmentation, depth,
normal, albedo, diffuse, specular); items per second over the whole run, workers' start included.
pyrender: the same head (exported with its colour map), the same camera, a loop that moves the light,
renders, reads back and writes a PNG per item, in its own venv (pyrender needs numpy < 2; see
peer_pyrender.py). ``--memory N``: N small items on one worker, the resident memory of the batch's
processes sampled as it runs (workers are replaced every ITEMS_PER_WORKER items).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ANNOTATIONS = ["landmarks", "segmentation", "depth", "normal", "albedo", "diffuse", "specular"]


def dataset_job(items: int, size: int, data: list[str]):
    from dermis.batch import parse_job

    return parse_job({"scenes": ["default"], "size": f"{size}x{size}", "data": data, "seed": 1,
                      "sweep": {"mode": "random", "count": items, "axes": {
                          "camera.azimuth": {"min": -40.0, "max": 40.0}, "camera.elevation": {"min": -10.0, "max": 15.0},
                          "light.azimuth": {"min": -80.0, "max": 80.0}, "light.elevation": {"min": 0.0, "max": 50.0},
                          "shading": ["paper", "physical"]}}})


def dermis_rate(items: int, size: int, workers: int, data: list[str]) -> float:
    from dermis.batch import run

    job = dataset_job(items, size, data)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = run(job, out, workers=workers)
        seconds = time.perf_counter() - start
    assert not result.failed, result.failed[:1]
    return items / seconds


def pyrender_rate(items: int, size: int, peer_python: str) -> float:
    """pyrender's loop over the same head at the same size (camera framed by dermis)."""
    import numpy as np

    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    scene = load_scene(None)
    with tempfile.TemporaryDirectory() as folder:
        mesh_path, color_path = _export_default_head(scene, Path(folder))
        with Renderer(scene, size=(size, size), samples=4) as renderer:
            camera = renderer.camera()
        args = {"mesh": str(mesh_path), "color": str(color_path), "size": [size, size], "fov_y": camera.fov_y,
                "camera_pose": np.linalg.inv(camera.view_matrix()).tolist(), "items": items,
                "out": str(Path(folder) / "out")}
        proc = subprocess.run([peer_python, str(Path(__file__).with_name("peer_pyrender_dataset.py")), json.dumps(args)],
                              capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])["items_per_s"]


def _export_default_head(scene, folder: Path):
    import trimesh
    from PIL import Image

    mesh = trimesh.Trimesh(scene.mesh.positions, scene.mesh.indices, vertex_normals=scene.mesh.normals, process=False)
    color = folder / "color.png"
    Image.fromarray(scene.maps["color"].data).save(color)
    # trimesh's UVs have a bottom-left origin; dermis' a top-left one
    mesh.visual = trimesh.visual.TextureVisuals(uv=scene.mesh.uvs * [1.0, -1.0] + [0.0, 1.0])
    path = folder / "head.obj"
    mesh.export(path)
    return path, color


def memory_profile(items: int, size: int = 64) -> dict:
    """Resident memory of the batch (this process and its workers) every few seconds over ``items`` items."""
    from dermis.batch import run
    from dermis.batch.run import ITEMS_PER_WORKER

    job = dataset_job(items, size, ["landmarks", "segmentation", "depth"])
    samples, done = [], threading.Event()
    rendered = [0]

    def sample():
        while not done.is_set():
            samples.append((rendered[0], _resident_mb()))
            done.wait(2.0)

    thread = threading.Thread(target=sample, daemon=True)
    with tempfile.TemporaryDirectory() as out:
        thread.start()
        start = time.perf_counter()
        run(job, out, workers=1, progress=lambda d, total, failed: rendered.__setitem__(0, d))
        seconds = time.perf_counter() - start
        done.set()
        thread.join()
    by_thousand = {}
    for count, mb in samples:
        key = count // 1000 * 1000
        by_thousand[key] = max(by_thousand.get(key, 0.0), mb)
    return {"items": items, "size": size, "items_per_worker": ITEMS_PER_WORKER, "seconds": round(seconds, 1),
            "peak_mb_by_thousand_items": {str(k): round(v) for k, v in sorted(by_thousand.items())}}


def _resident_mb() -> float:
    """This process's resident memory and its children's, from /proc (Linux), megabytes."""
    import os

    total, me = 0, os.getpid()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text().split()
            status = (entry / "status").read_text()
        except OSError:
            continue
        if int(entry.name) == me or int(stat[3]) == me:
            rss = [line for line in status.splitlines() if line.startswith("VmRSS:")]
            total += int(rss[0].split()[1]) if rss else 0
    return total / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--items", type=int, default=60)
    parser.add_argument("--sizes", type=int, nargs="+", default=[256, 512])
    parser.add_argument("--peer-python", default=str(ROOT / ".peer-venv" / "bin" / "python"))
    parser.add_argument("--memory", type=int, default=0, help="also profile memory over this many items")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    rows = []
    for size in args.sizes:
        row = {"size": size, "pyrender_items_per_s": round(pyrender_rate(args.items, size, args.peer_python), 2)}
        for workers in (1, 2):
            row[f"dermis_image_{workers}w_items_per_s"] = round(dermis_rate(args.items, size, workers, []), 2)
            row[f"dermis_dataset_{workers}w_items_per_s"] = round(dermis_rate(args.items, size, workers, ANNOTATIONS), 2)
        print(json.dumps(row), flush=True)
        rows.append(row)
    record = {"source": f"python benchmarks/dataset_throughput.py --items {args.items}",
              "machine": "the development machine: 2 x86-64 cores, no GPU, Mesa llvmpipe (LLVM 15, 256-bit) through EGL",
              "note": "items/s over a whole run (workers' start included); pyrender: its plain PBR frame, one light, "
                      "read back and written as PNG; dermis: every default technique of the look drawn",
              "items": args.items, "throughput": rows}
    if args.memory:
        record["memory"] = memory_profile(args.memory)
        print(json.dumps(record["memory"]), flush=True)
    if args.json:
        stored = json.loads(args.json.read_text()) if args.json.is_file() else {}
        stored["latest"] = record
        args.json.write_text(json.dumps(stored, indent=2) + "\n")


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "src"))
    main()
