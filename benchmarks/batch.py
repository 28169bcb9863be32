"""Throughput of `dermis batch`, measured in one run: items per second on the default head and the real
head, for 1 and 2 local workers and for Ray on this machine, against a plain loop of `dermis render`
calls; the first item's cost against the steady one's; the per-item overhead outside rendering; the
memory of a worker.

    python benchmarks/batch.py [--items 12] [--size 512x512] [--no-ray]

Each run renders ITEMS key-light directions of one scene into a fresh folder. "Render" is the same
items drawn in this process by one Renderer (what the batch cannot avoid); "overhead" is the steady
per-item wall time of one worker beyond it (manifest, hashing, the files, the hand-over).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = {"default head": "default", "Lee Perry-Smith": str(ROOT / "examples" / "lee-perry-smith.toml")}


def job_for(scene: str, items: int, size: str):
    from dermis.batch import parse_job

    azimuths = [round(-180.0 + 360.0 * i / items, 3) for i in range(items)]
    return parse_job({"scenes": [scene], "size": size, "format": "png",
                      "sweep": {"axes": {"light.azimuth": azimuths, "light.elevation": [30.0]}}},
                     ROOT / "benchmarks" / "batch-job.toml")


def timed_batch(job, workers: int, use_ray: bool = False) -> dict:
    from dermis.batch import run

    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = run(job, out, workers=workers, use_ray=use_ray)
        wall = time.perf_counter() - start
        ms = [r["ms"] for r in result.rows]
        assert not result.failed, result.failed[0]["error"]
    return {"items_per_s": len(ms) / wall, "wall_s": wall, "first_ms": ms[0], "steady_ms": statistics.median(ms[2:] or ms)}


def in_process_render_ms(job) -> tuple[float, float]:
    """(the render alone, a whole item) per item, steady medians, of the same items in this process by
    one ItemRenderer: the render alone is each item's frame drawn and read back, no files."""
    from dermis.batch.render_item import ItemRenderer

    with tempfile.TemporaryDirectory() as out:
        worker = ItemRenderer(job, Path(out), "bench")
        renders, items = [], []
        for item in job.items():
            renderer, params, size, pipeline = worker.prepare(item)
            renderer.render(params, size=size, pipeline=pipeline)  # this item's shadow maps drawn
            start = time.perf_counter()
            renderer.render(params, size=size, pipeline=pipeline)
            renders.append(time.perf_counter() - start)
            start = time.perf_counter()
            worker.render(item)  # the same frame again, with the files, the hashes, the row
            items.append(time.perf_counter() - start)
        worker.close()
    return statistics.median(renders[2:]) * 1000.0, statistics.median(items[2:]) * 1000.0


def plain_loop(scene: str, items: int, size: str) -> float:
    """Items per second of one `dermis render` process per item (the loop people write by hand)."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        for i in range(items):
            cmd = [sys.executable, "-m", "dermis", "render", *([] if scene == "default" else [scene]),
                   "--size", size, "--out", f"{out}/{i}.png"]
            subprocess.run(cmd, check=True, capture_output=True)
        return items / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--items", type=int, default=48)
    parser.add_argument("--size", default="512x512")
    parser.add_argument("--no-ray", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = {}
    for label, scene in SCENES.items():
        if scene != "default" and not Path(scene).is_file():
            continue
        job = job_for(scene, args.items, args.size)
        r = {"pool-1": timed_batch(job, 1), "pool-2": timed_batch(job, 2)}
        if not args.no_ray:
            import ray

            ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
            try:
                timed_batch(job, 2, use_ray=True)  # Ray's own start-up and the actors' imports, once
                r["ray-2"] = timed_batch(job, 2, use_ray=True)
            finally:
                ray.shutdown()
        render_ms, item_ms = in_process_render_ms(job)
        r["render_ms"], r["item_ms"] = render_ms, item_ms
        r["plain_loop_items_per_s"] = plain_loop(scene, min(args.items, 8), args.size)
        r["worker_max_rss_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
        results[label] = r
    if args.json:
        print(json.dumps(results, indent=1))
        return
    for label, r in results.items():
        print(f"{label}, {args.items} items at {args.size}:")
        for name in ("pool-1", "pool-2", "ray-2"):
            if name in r:
                x = r[name]
                workers = 1 if name == "pool-1" else 2
                print(f"  {name:7s} {x['items_per_s']:6.2f} items/s ({x['wall_s']:.1f} s, start-up included; per item: "
                      f"first {x['first_ms']:.0f} ms, steady {x['steady_ms']:.0f} ms: {workers * 1000 / x['steady_ms']:.1f} items/s "
                      f"steady)")
        print(f"  render alone {r['render_ms']:.0f} ms, an item in one worker {r['item_ms']:.0f} ms: overhead "
              f"{(r['item_ms'] / r['render_ms'] - 1) * 100:.1f} %")
        print(f"  plain loop of `dermis render`: {r['plain_loop_items_per_s']:.2f} items/s; the 2-worker pool is "
              f"{r['pool-2']['items_per_s'] / r['plain_loop_items_per_s']:.1f}x that")
        if "ray-2" in r:
            print(f"  Ray / pool with 2 workers: {r['ray-2']['items_per_s'] / r['pool-2']['items_per_s']:.2f}")
        print(f"  largest worker process so far: {r['worker_max_rss_mb']:.0f} MB resident")


if __name__ == "__main__":
    main()
