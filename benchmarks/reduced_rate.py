"""Shading fewer samples where the eye cannot tell: each mode's picture and cost, in one run.

    python benchmarks/reduced_rate.py [--size 1280x720] [--frames 10] [--shading paper physical]

On both heads (the default head, and the Lee Perry-Smith scan where ../shared has it): the full-rate
frame with 4x MSAA (the baseline); half-rate-diffuse with 4x MSAA; one sample; one sample + FXAA.
Each against the baseline by HDR-FLIP over the head's pixels, its silhouette and crease pixels
against a 16x supersampled render (4x4 one-sample pixels box-filtered) by mean absolute error, and
its frame with read-back (median ms, the modes interleaved round by round so drift hits all alike).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from dermis.bench import measure
from dermis.reference.compare import flip_mean
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
LPS_SCENE = ROOT / "examples" / "lee-perry-smith.toml"
MODES = {  # name: (samples, techniques switched on)
    "full rate, 4x MSAA": (4, ()),
    "half-rate-diffuse, 4x MSAA": (4, ("half-rate-diffuse",)),
    "one sample": (0, ()),
    "one sample + FXAA": (0, ("fxaa",)),
}


def _params(scene, techniques):
    params = scene.params.copy()
    for name in techniques:
        params.set_technique(name, True)
    return params


def measure_head(name: str, source, shading: str, size, frames: int, rounds: int) -> dict:
    scene = load_scene(source, shading=shading)
    w, h = size
    renderers = {samples: Renderer(scene, size=size, samples=samples) for samples in {s for s, _ in MODES.values()}}
    try:
        images = {mode: renderers[s].render(_params(scene, t), encoding="linear") for mode, (s, t) in MODES.items()}
        big = renderers[0].render(_params(scene, ()), encoding="linear", size=(4 * w, 4 * h))
        renderers[0].size = size
        supersampled = big.reshape(h, 4, w, 4, 4).mean(axis=(1, 3))
        del big
        baseline = images["full rate, 4x MSAA"]
        covered = baseline[..., 3] > 0
        edges = (supersampled[..., 3] > 0.02) & (supersampled[..., 3] < 0.98)
        times: dict[str, list[float]] = {mode: [] for mode in MODES}
        for _ in range(rounds):  # interleaved
            for mode, (samples, techniques) in MODES.items():
                renderer = renderers[samples]
                renderer.scene.params = _params(scene, techniques)
                times[mode].append(measure(renderer, frames)["readback_frame_ms"]["median"])
        rows = {}
        for mode, image in images.items():
            rows[mode] = {
                "flip_vs_full_rate": flip_mean(image, baseline, covered),
                "edge_error_vs_16x": float(np.abs(image[..., :3] - supersampled[..., :3])[edges].mean()),
                "frame_ms": float(np.median(times[mode])),
            }
        return {"head": name, "shading": shading, "size": list(size), "edge_pixels": int(edges.sum()), "modes": rows}
    finally:
        for renderer in renderers.values():
            renderer.release()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--shading", nargs="+", default=["paper", "physical"])
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    heads = [("default head", None)]
    if (ROOT.parent / "shared" / "assets" / "lee-perry-smith" / "LeePerrySmith.glb").is_file():
        heads.append(("Lee Perry-Smith", LPS_SCENE))
    results = []
    for shading in args.shading:
        for name, source in heads:
            result = measure_head(name, source, shading, size, args.frames, args.rounds)
            results.append(result)
            base = result["modes"]["full rate, 4x MSAA"]["frame_ms"]
            print(f"{name}, {shading} look, {size[0]}x{size[1]} ({result['edge_pixels']} edge pixels)")
            for mode, row in result["modes"].items():
                print(f"  {mode:28s} FLIP {row['flip_vs_full_rate']:.4f}  edges {row['edge_error_vs_16x']:.4f}  "
                      f"{row['frame_ms']:6.1f} ms ({row['frame_ms'] / base:.2f}x)")
    print(json.dumps(results))


if __name__ == "__main__":
    main()
