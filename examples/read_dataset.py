"""Read a finished `dermis batch` folder into numpy batches: images, face-parsing labels, landmarks and
the cameras, the way a training loop wants them.

    python examples/read_dataset.py faces [--batch 16]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from PIL import Image


def rows(folder: Path) -> list[dict]:
    """The manifest's finished rows, the last of each item (a rerun appends)."""
    last = {}
    for line in (folder / "manifest.jsonl").read_text().splitlines():
        row = json.loads(line)
        last[row["id"]] = row
    return [r for r in sorted(last.values(), key=lambda r: r["index"]) if r["status"] == "ok"]


def batches(folder: Path, size: int):
    """Yield dicts of stacked arrays: image (B, H, W, 3) uint8, labels (B, H, W) uint8, landmarks_xy
    (B, L, 2) pixels, visible (B, L) bool, K (B, 3, 3), world_to_camera (B, 4, 4) (OpenCV)."""
    finished = [r for r in rows(folder) if {"segmentation", "landmarks"} <= set(r["outputs"])]
    for start in range(0, len(finished), size):
        chunk = finished[start: start + size]
        marks = [json.loads((folder / r["outputs"]["landmarks"]).read_text())["landmarks"] for r in chunk]
        count = min(len(m) for m in marks)  # scenes may name different sets: the common prefix here
        yield {
            "image": np.stack([np.asarray(Image.open(folder / r["outputs"]["final"]).convert("RGB")) for r in chunk]),
            "labels": np.stack([np.asarray(Image.open(folder / r["outputs"]["segmentation"])) for r in chunk]),
            "landmarks_xy": np.array([[p["xy"] for p in m[:count]] for m in marks]),
            "visible": np.array([[p["visible"] for p in m[:count]] for m in marks]),
            "K": np.array([r["camera_intrinsics"] for r in chunk]),
            "world_to_camera": np.array([r["camera_world_to_camera"] for r in chunk]),
        }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--batch", type=int, default=16)
    args = parser.parse_args()
    names = {entry["id"]: entry["name"] for entry in json.loads((args.folder / "labels.json").read_text())["labels"]}
    for k, batch in enumerate(batches(args.folder, args.batch)):
        present = sorted({int(v) for v in np.unique(batch["labels"])})
        print(f"batch {k}: images {batch['image'].shape}, labels {[names[i] for i in present]}, "
              f"landmarks {batch['landmarks_xy'].shape} ({batch['visible'].mean():.0%} visible)")


if __name__ == "__main__":
    main()
