"""What a moving face costs: the still default head's frame against the same head skinned and morphed, a new
pose every frame (the GPU deformation, the shadow maps drawn again, the expression terms on), measured in one
run, frames interleaved so drift hits all alike; and the viewer playing the default head's animation.

The still head is measured twice: the same frame again (its shadow maps kept from the last: the cheapest
frame there is), and with its camera turning half a degree a frame, as in the viewer or a batch, where the
shadow maps are drawn again every frame as they are for a moving face. The second is the like-for-like
comparison; the first says what the shadow maps cost on top.

    python benchmarks/animation_cost.py [--size 1280x720] [--frames 30] [--json docs/measurements/animation.json]

The default head's rig has its expressions as morph targets and no skin; here it gets one of two slots (neck
and head, weighted by height, the head nodding about the neck's top) so that both halves of the deformation
run: a skinned and morphed head, as the issue's cost bound names it.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from dermis.animation.pose import evaluate_pose
from dermis.animation.rig import Pose
from dermis.render.renderer import Renderer, parse_size
from dermis.scene.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
NECK_PIVOT = np.array([0.0, -0.07, -0.02])  # metres: where the default head nods


def skinned(rig, positions):
    """The rig with a two-slot skin: the neck (slot 0) below the jaw, the head (slot 1) above, blended."""
    t = np.clip((positions[:, 1] - (-0.11)) / 0.05, 0.0, 1.0)
    joints = np.zeros((len(positions), 4), np.uint32)
    joints[:, 1] = 1
    weights = np.zeros((len(positions), 4), np.float32)
    weights[:, 0], weights[:, 1] = 1.0 - t, t
    return replace(rig, joints=joints, joint_weights=weights, slot_nodes=(0, 1),
                   inverse_binds=np.tile(np.identity(4), (2, 1, 1)))


def nod(angle: float) -> np.ndarray:
    """The head slot's matrix: a rotation of ``angle`` radians about x through the neck's pivot."""
    c, s = math.cos(angle), math.sin(angle)
    m = np.identity(4)
    m[1:3, 1:3] = [[c, -s], [s, c]]
    m[:3, 3] = NECK_PIVOT - m[:3, :3] @ NECK_PIVOT
    return m


def pose_at(rig, t: float) -> Pose:
    """The expressions animation's weights at ``t`` (the morph-only ``rig``'s), the head nodding."""
    weights = evaluate_pose(rig, "expressions", t % rig.animations[0].duration).weights
    return Pose(weights, np.stack([np.identity(4), nod(0.15 * math.sin(2.0 * t))]))


def frame_ms(renderer, pose, turn_deg: float | None = None) -> float:
    """One frame's wall time: the pose set (deformed on the GPU when it changed), then the frame rendered
    and read back; ``turn_deg``: the camera orbited that far from the scene's first."""
    from dermis.scene.orbit import orbit_camera

    start = time.perf_counter()
    if turn_deg is not None:
        renderer.scene.camera = orbit_camera(renderer.camera(), renderer.scene.camera, turn_deg, 0.0)
    renderer.set_pose(pose)
    renderer.render()
    return (time.perf_counter() - start) * 1000.0


def measure(size, frames: int) -> dict:
    still = load_scene()
    turning = load_scene()
    moving = replace(still, rig=skinned(still.rig, still.mesh.positions))
    with Renderer(still, size=size) as a, Renderer(turning, size=size) as o, Renderer(moving, size=size) as b:
        frame_ms(a, None), frame_ms(o, None, 0.0), frame_ms(b, pose_at(still.rig, 0.0))  # programs compiled
        series = {"still": [], "still_turning": [], "moving": []}
        for i in range(frames):
            series["still"].append(frame_ms(a, None))
            series["still_turning"].append(frame_ms(o, None, 0.5))
            series["moving"].append(frame_ms(b, pose_at(still.rig, 0.1 + i / 24.0)))
        b.set_pose(pose_at(still.rig, 5.0))
        b.ctx.finish()
        start = time.perf_counter()
        b.set_pose(pose_at(still.rig, 5.5))
        b.ctx.finish()
        deform_ms = (time.perf_counter() - start) * 1000.0
    ms = {name: statistics.median(values) for name, values in series.items()}
    return {"size": list(size), "frames": frames, "vertices": int(still.mesh.vertex_count),
            "still_ms": round(ms["still"], 1), "still_turning_ms": round(ms["still_turning"], 1),
            "skinned_morphed_ms": round(ms["moving"], 1),
            "ratio_to_still_turning": round(ms["moving"] / ms["still_turning"], 3),
            "ratio_to_still": round(ms["moving"] / ms["still"], 3), "deform_ms": round(deform_ms, 2)}


def scan_deformation(scene_file: Path, size, targets: int = 52) -> dict | None:
    """The GPU deformation alone on the Lee Perry-Smith scan (when it is there) with ``targets`` smooth
    synthetic morph targets (ARKit's face has 52), 4 of them weighted and then all: its time a pose."""
    if not scene_file.exists():
        return None
    from dermis.animation.rig import Rig

    scene = load_scene(scene_file)
    m = scene.mesh
    rng = np.random.default_rng(1)
    centres = rng.uniform(m.positions.min(0), m.positions.max(0), (targets, 1, 3))
    reach = np.linalg.norm(m.positions.max(0) - m.positions.min(0)) / 8
    falloff = np.exp(-np.sum((m.positions[None] - centres) ** 2, axis=2, keepdims=True) / reach ** 2)
    deltas = (rng.normal(0, reach / 20, (targets, 1, 3)) * falloff).astype(np.float32)
    rig = Rig(m.positions, m.normals, m.tangents, tuple(f"t{k}" for k in range(targets)), deltas,
              np.zeros_like(deltas), None, np.zeros(targets))
    out = {"vertices": int(m.vertex_count), "targets": targets}
    with Renderer(replace(scene, rig=rig), size=size) as r:
        r.render()
        for active in (4, targets):
            times = []
            for _ in range(7):
                weights = np.zeros(targets)
                weights[:active] = rng.uniform(0.1, 1.0, active)
                r.ctx.finish()
                start = time.perf_counter()
                r.set_pose(Pose(weights, np.zeros((0, 4, 4))))
                r.ctx.finish()
                times.append((time.perf_counter() - start) * 1000.0)
            out[f"deform_ms_{active}_weighted"] = round(statistics.median(times), 2)
        out["frame_ms"] = round(statistics.median(frame_ms(r, None) for _ in range(5)), 1)
    return out


def viewer_playing(size, frames: int) -> dict:
    """The viewer playing the default head's animation headless, as `dermis view` runs its frame loop."""
    from dermis.viewer.app import Viewer, open_window

    viewer = Viewer(open_window(size, headless=True), load_scene())
    try:
        viewer.frame()
        viewer.play(True)
        start = time.perf_counter()
        for _ in range(frames):
            viewer.frame()
        elapsed = time.perf_counter() - start
        return {"fps": round(frames / elapsed, 1), "render_ms": round(viewer.render_ms, 1),
                "image_width": int(viewer.image.shape[1])}
    finally:
        viewer.close()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    size = parse_size(args.size)
    result = {"frame": measure(size, args.frames), "viewer": viewer_playing(size, 60),
              "scan": scan_deformation(ROOT / "examples" / "lee-perry-smith.toml", size)}
    print(json.dumps(result, indent=1))
    if args.json:
        stored = json.loads(args.json.read_text()) if args.json.exists() else {}
        stored["latest"] = {"source": "python benchmarks/animation_cost.py", **result,
                            "machine": "the development machine: 2 x86-64 cores, no GPU, Mesa llvmpipe through EGL"}
        args.json.write_text(json.dumps(stored, indent=1) + "\n")


if __name__ == "__main__":
    main()
