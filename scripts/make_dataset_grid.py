"""The picture docs/datasets.md shows: a few items of a finished dataset batch, each as its image with
the landmarks drawn (green: visible, red: hidden), its face-parsing labels over the image, and its
albedo, diffuse and specular layers.

    python scripts/make_dataset_grid.py faces [--items 4] [--out docs/images/dataset-grid.png]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from read_dataset import rows  # noqa: E402

# a colour per face-parsing id (0, the background, transparent)
PALETTE = np.array([[0, 0, 0], [224, 172, 140], [250, 150, 40], [60, 160, 255], [120, 70, 30], [220, 30, 60],
                    [150, 90, 220], [80, 200, 120], [240, 230, 60], [40, 220, 220], [255, 120, 200], [140, 140, 140]],
                   np.uint8)


def _srgb(linear: np.ndarray) -> np.ndarray:
    from dermis.images import linear_to_srgb

    return np.rint(linear_to_srgb(np.clip(linear, 0.0, 1.0)) * 255.0).astype(np.uint8)


def _layers(path: Path) -> dict:
    import OpenEXR

    with OpenEXR.File(str(path)) as exr:
        return {name: np.asarray(channel.pixels, np.float32) for name, channel in exr.channels().items()}


def tiles(folder: Path, row: dict) -> list[np.ndarray]:
    image = np.asarray(Image.open(folder / row["outputs"]["final"]).convert("RGB"))
    marked = Image.fromarray(image.copy())
    draw = ImageDraw.Draw(marked)
    for point in json.loads((folder / row["outputs"]["landmarks"]).read_text())["landmarks"]:
        x, y = point["xy"]
        draw.ellipse((x - 1.6, y - 1.6, x + 1.6, y + 1.6), fill=(40, 230, 60) if point["visible"] else (230, 40, 40))
    labels = np.asarray(Image.open(folder / row["outputs"]["segmentation"]))
    colour = PALETTE[labels % len(PALETTE)]
    overlay = np.where(labels[..., None] > 0, (0.35 * image + 0.65 * colour).astype(np.uint8), image // 3)
    data = _layers(folder / row["outputs"]["data"])
    return [np.asarray(marked), overlay] + [_srgb(data[name][..., :3]) for name in ("albedo", "diffuse", "specular")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--items", type=int, default=4, help="per scene")
    parser.add_argument("--out", type=Path, default=Path("docs/images/dataset-grid.png"))
    args = parser.parse_args()
    chosen, seen = [], {}
    for row in rows(args.folder):
        if seen.get(row["scene"], 0) < args.items and {"landmarks", "segmentation", "data"} <= set(row["outputs"]):
            chosen.append(row)
            seen[row["scene"]] = seen.get(row["scene"], 0) + 1
    grid = np.concatenate([np.concatenate(tiles(args.folder, row), axis=1) for row in chosen], axis=0)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(grid).save(args.out, optimize=True)
    print(f"wrote {args.out} ({len(chosen)} items: image and landmarks, labels, albedo, diffuse, specular)")


if __name__ == "__main__":
    main()
