"""The files and manifest fields beside a batch item's image: the data EXR (geometry and intrinsic layers),
the landmarks JSON, the face-parsing PNG, and the camera, lights and environment of the row."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .annotations import camera_record, label_map, landmark_records, lights_record
from .job import EXR_CHANNELS

# EXR channel letters of each data entry
CHANNEL_LETTERS = {"depth": ("Z",), "normal": ("X", "Y", "Z"), "uv": ("U", "V"), "mask": ("Y",),
                   "albedo": ("R", "G", "B"), "diffuse": ("R", "G", "B"), "specular": ("R", "G", "B"),
                   "shadow": ("R", "G", "B")}
# the intrinsic split of the final image (linear, before the sRGB encoding): the specular is the boundary's
# reflection (the specular layer and the sweat beads'), the diffuse all the rest (the diffuse light with the
# subsurface light, the translucency, the rim), so diffuse + specular = final
SPECULAR_LAYERS = ("specular", "perspiration")


def annotations(renderer, size, settings: dict) -> dict:
    """The row's camera (OpenCV K and extrinsics, and OpenGL's view), lights (world space) and environment."""
    camera = renderer.camera()
    record = camera_record(camera, size)
    record["lights"] = lights_record(renderer.scene.lights, camera)
    if "olat" in settings:
        record["environment"] = None
        record["olat"] = {"index": int(settings["olat"]), **record["lights"][0]}
    else:
        scene = renderer.scene
        source = settings.get("environment") or (str(scene.environment) if scene.environment else "procedural studio")
        record["environment"] = {"source": source, "rotation_deg": float(settings.get("environment.rotation", 0.0))}
    return record


def write_data(renderer, params, size, pipeline, frame, wanted, stem: Path, scene) -> dict:
    """Write what ``wanted`` names beside the image (``stem``.data.exr, .landmarks.json,
    .segmentation.png); returns {output name: path}."""
    mask = frame[..., 3].astype(np.float32) / (255.0 if frame.dtype == np.uint8 else 1.0)
    layer = _layers(renderer, params, size, pipeline)
    outputs = {}
    channels = [c for c in wanted if c in EXR_CHANNELS]
    if channels:
        values = {c: _channel(c, renderer, layer, mask, size) for c in channels}
        outputs["data"] = Path(f"{stem}.data.exr")
        write_data_exr(outputs["data"], values, channels)
    if "landmarks" in wanted and getattr(scene, "landmarks", ()):
        from ..scene.landmarks import landmark_positions

        points = landmark_positions(renderer.posed_mesh(), scene.landmarks)  # they follow the expression
        rows = landmark_records([lm.name for lm in scene.landmarks], points, renderer.camera(), size,
                                    layer("distance")[..., 0], scene.units_per_meter)
        outputs["landmarks"] = Path(f"{stem}.landmarks.json")
        _write_json(outputs["landmarks"], {"landmarks": rows})
    labels = scene_labels(scene) if "segmentation" in wanted else None
    if labels is not None:
        from ..images import write_png

        outputs["segmentation"] = Path(f"{stem}.segmentation.png")
        write_png(outputs["segmentation"], label_map(layer("uv"), mask, labels)[..., None], 1)
    return outputs


def scene_labels(scene) -> np.ndarray | None:
    """The scene's UV-space label ids: its label texture, else what its baked ear and nose masks say (skin
    everywhere else: `dermis bake masks`), else none (the item has no segmentation)."""
    from ..scene.face_labels import LABEL_IDS

    if getattr(scene, "labels", None) is not None:
        return scene.labels.data
    masks = [(kind, name) for kind, name in (("ear-mask", "ears"), ("nose-mask", "nose")) if kind in scene.maps]
    if not masks:
        return None
    size = max(scene.maps[kind].data.shape[:2] for kind, _ in masks)
    ids = np.full((*size, 1), LABEL_IDS["skin"], np.uint8)
    for kind, name in masks:
        data = scene.maps[kind].data[..., :1]
        if data.shape[:2] != size:  # masks of another size: nearest texel
            rows = np.arange(size[0]) * data.shape[0] // size[0]
            cols = np.arange(size[1]) * data.shape[1] // size[1]
            data = data[rows][:, cols]
        ids[data >= (128 if data.dtype == np.uint8 else 0.5)] = LABEL_IDS[name]
    return ids


def _layers(renderer, params, size, pipeline):
    """A layer of this item's render, linear (each rendered once however many channels read it)."""
    cache: dict = {}

    def get(name: str) -> np.ndarray:
        if name not in cache:
            cache[name] = renderer.render(params, layer=name, encoding="linear", size=size, pipeline=pipeline)
        return cache[name]

    return get


def _channel(name: str, renderer, layer, mask, size) -> np.ndarray:
    camera = renderer.camera()
    covered = mask[..., None] > 0
    if name == "mask":
        return mask
    if name == "depth":  # the distance along the ray to the distance along the view axis
        w, h = size
        ty = np.tan(np.radians(camera.fov_y) / 2.0)
        x = ((np.arange(w) + 0.5) / w * 2.0 - 1.0) * ty * w / h
        y = (1.0 - (np.arange(h) + 0.5) / h * 2.0) * ty
        cos_ray = 1.0 / np.sqrt(1.0 + x[None, :] ** 2 + y[:, None] ** 2)
        return np.where(mask > 0, layer("distance")[..., 0] * cos_ray, 0.0)
    if name == "normal":  # world space to the camera's (x right, y up, z toward the camera)
        world = layer("normals")[..., :3] * 2.0 - 1.0
        return np.where(covered, world @ camera.view_matrix()[:3, :3].T, 0.0)
    if name == "uv":
        return layer("uv")[..., :2]
    if name in ("albedo", "shadow"):
        return np.where(covered, layer(name)[..., :3], 0.0)
    specular = sum(layer(n)[..., :3] for n in SPECULAR_LAYERS)
    part = specular if name == "specular" else layer("final")[..., :3] - specular
    return np.where(covered, part, 0.0)  # the background belongs to neither


def write_data_exr(path, channels: dict, wanted) -> None:
    """One multi-layer float EXR: depth.Z, normal.X/Y/Z, uv.U/V, mask.Y, albedo.R/G/B, ... (``wanted``)."""
    import OpenEXR

    from ..images import atomic_path

    layers = {}
    for kind in wanted:
        data = np.asarray(channels[kind], np.float32)
        data = data[..., None] if data.ndim == 2 else data
        for c, letter in enumerate(CHANNEL_LETTERS[kind]):
            layers[f"{kind}.{letter}"] = np.ascontiguousarray(data[..., c])
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        OpenEXR.File(header, layers).write(str(tmp))


def _write_json(path: Path, value) -> None:
    from ..images import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(value, indent=1) + "\n")
