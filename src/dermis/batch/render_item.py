"""Rendering one batch item in a worker: one Renderer per scene kept across items, the item's settings
applied to a copy of the scene's parameters, its outputs written atomically, a manifest row returned."""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import replace
from pathlib import Path


from ..errors import DermisError
from ..settings import RenderSettings, layered_params, preset_lights, scene_pose
from ..scene.orbit import light_vector, orbit_camera
from .job import Item, Job

# zlib level of the batch's PNGs: 1 writes a 512x512 frame several times faster than Pillow's 6, for
# files about a fifth larger (a batch writes many; `dermis render` keeps 6)
PNG_COMPRESSION = 1


def file_hash(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:16]


class ItemRenderer:
    """What a worker keeps: a GL context, the scenes loaded and a Renderer for each (loaded on first use)."""

    def __init__(self, job: Job, out_dir: Path, worker: str):
        self.job, self.out_dir, self.worker = job, Path(out_dir), worker
        self._scenes: dict = {}
        self._environments: dict = {}
        self._looks: dict = {}
        from .olat import black_environment

        self._black = black_environment()

    def _renderer(self, source: str):
        if source not in self._scenes:
            from ..render.renderer import Renderer
            from ..scene.scene import load_scene

            scene = load_scene(None if source == "default" else source)
            self._scenes[source] = (scene, scene.lights, scene.camera, Renderer(scene, size=self.job.size))
        return self._scenes[source]

    def _environment(self, path: str, rotation_deg: float = 0.0):
        key = (path, rotation_deg)
        if key not in self._environments:
            from ..bake.environment import IMAGE_SUFFIXES, environment_from_image, load_environment

            if not rotation_deg:
                self._environments[key] = load_environment(Path(path))
            elif Path(path).suffix.lower() in IMAGE_SUFFIXES:
                self._environments[key] = environment_from_image(Path(path), rotation_deg=rotation_deg)
            else:
                raise DermisError(f"{path}: environment.rotation turns an equirectangular .hdr/.exr; a baked "
                                  "folder's cubes cannot be turned (give the image it was baked from)")
        return self._environments[key]

    def _look(self, path: str):
        """A look file of the job, read once per worker."""
        if path not in self._looks:
            from ..look import read_look

            self._looks[path] = read_look(path)
        return self._looks[path]

    def render(self, item: Item) -> dict:
        """Render ``item`` and write its outputs; a row for the manifest (status failed, with the one-line
        error, where the item cannot be rendered: the batch goes on)."""
        row = {"id": item.id, "index": item.index, "scene": item.scene, "settings": dict(item.settings),
               "worker": self.worker, "status": "ok", "error": None, "outputs": {}, "hashes": {}, "ms": None}
        start = time.perf_counter()
        try:
            self._render(item, row)
        except DermisError as exc:
            row.update(status="failed", error=str(exc))
        row["ms"] = round((time.perf_counter() - start) * 1000.0, 2)
        return row

    def render_settings(self, settings: dict) -> RenderSettings:
        """What an item gives for its render, as dermis.settings layers it over the scene's own."""
        return RenderSettings(settings.get("preset"), settings.get("shading"),
                              self._look(settings["look"]) if "look" in settings else None,
                              {name[4:]: value for name, value in settings.items() if name.startswith("set.")},
                              {name[10:]: on for name, on in settings.items() if name.startswith("technique.")})

    def prepare(self, item: Item):
        """The item's renderer with its scene set as the item says, and (params, size, pipeline)."""
        from ..scene.lights import Light

        scene, base_lights, base_camera, renderer = self._renderer(item.scene)
        settings = dict(item.settings)
        params = layered_params(scene.settings, self.render_settings(settings))
        lights = preset_lights(settings.get("preset"), base_lights)
        if any(k.startswith("light.") for k in settings):  # the key light (the first), in camera space
            key = lights[0]
            azimuth, elevation = settings.get("light.azimuth", 0.0), settings.get("light.elevation", 0.0)
            key = Light("directional", light_vector(azimuth, elevation), key.color,
                        settings.get("light.intensity", key.intensity), key.shadows, "camera")
            lights = (key, *lights[1:])
        if "olat" in settings:  # one light of the layout, world space, no environment (batch.olat)
            lights = (self._olat_light(settings["olat"]),)
            params["ambient"], params["background"] = 0.0, (0.0, 0.0, 0.0)  # frames are summed: nothing constant
            params.set_technique("rim", False)  # a light of its own, not the layout's: no OLAT frame has it
        renderer.scene.lights = lights
        renderer.scene.camera = (replace(base_camera, view=settings["view"]) if "view" in settings
                                 else base_camera)
        if "camera.azimuth" in settings or "camera.elevation" in settings:
            renderer.scene.camera = orbit_camera(renderer.camera(), renderer.scene.camera,
                                                 settings.get("camera.azimuth", 0.0), settings.get("camera.elevation", 0.0))
        if "environment" in settings or "environment.rotation" in settings:
            source = settings.get("environment") or (str(scene.environment) if scene.environment else None)
            if source is None:
                raise DermisError("environment.rotation: the scene has no environment file to turn; sweep "
                                  "environment = [\"studio.hdr\"] beside it")
            renderer.set_environment(self._environment(source, settings.get("environment.rotation", 0.0)))
        if "olat" in settings:
            renderer.set_environment(self._black)
        elif renderer.environment is self._black:
            renderer.set_environment(self._scene_environment(scene))
        morphs = {name[6:]: w for name, w in settings.items() if name.startswith("morph.")}
        renderer.set_pose(scene_pose(scene, settings.get("animation"), settings.get("time"), morphs))
        size = tuple(int(v) for v in settings.get("size", "x".join(map(str, self.job.size))).split("x"))
        return renderer, params, size, settings.get("pipeline", "single-pass")

    def _olat_light(self, index: int):
        from .olat import fibonacci_directions, olat_light

        return olat_light(fibonacci_directions(self.job.olat)[index], intensity=self.job.olat_intensity)

    def _scene_environment(self, scene):
        from ..bake.environment import default_environment, load_environment

        return load_environment(scene.environment) if scene.environment else default_environment()

    def _render(self, item: Item, row: dict) -> None:
        from ..output import write_image
        from .item_outputs import annotations, write_data

        renderer, params, size, pipeline = self.prepare(item)
        olat = "olat" in dict(item.settings)
        linear = olat or self.job.format == "exr"  # OLAT frames are summed after: linear EXR whatever the format
        suffix, encoding = (".exr", "linear") if linear else (".png", "srgb")
        folder = self.out_dir / "items"
        folder.mkdir(parents=True, exist_ok=True)
        frame = renderer.render(params, encoding=encoding, size=size, pipeline=pipeline)
        outputs = {"final": folder / f"{item.id}{suffix}"}
        write_image(outputs["final"], frame, PNG_COMPRESSION)
        for layer in self.job.layers:
            outputs[layer] = folder / f"{item.id}.{layer}{suffix}"
            write_image(outputs[layer], renderer.render(params, layer=layer, encoding=encoding, size=size,
                                                        pipeline=pipeline), PNG_COMPRESSION)
        scene = renderer.scene
        row.update(annotations(renderer, size, settings=dict(item.settings)))
        if self.job.data:
            outputs.update(write_data(renderer, params, size, pipeline, frame, self.job.data,
                                      folder / item.id, scene))
        row["outputs"] = {k: str(v.relative_to(self.out_dir)) for k, v in outputs.items()}
        row["hashes"] = {k: file_hash(v) for k, v in outputs.items()}

    def close(self) -> None:
        for *_, renderer in self._scenes.values():
            renderer.release()
        self._scenes.clear()


def rasteriser_threads(workers: int) -> int:
    """llvmpipe threads per worker so the workers together use the cores, not more."""
    return max(1, (os.cpu_count() or 1) // max(1, workers))
