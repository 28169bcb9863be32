"""A batch job: scenes and the axes swept over them, read from a TOML file and expanded into items.

    scenes = ["lee-perry-smith.toml", "default"]   # scene or mesh files (relative to the job), or "default"
    size = "512x512"
    format = "png"                                 # png (sRGB 8-bit) or exr (linear half)
    layers = ["specular"]                          # beside the final image, optional
    data = ["depth", "normal", "uv", "mask"]       # data channels, optional: one multi-layer EXR per item
    seed = 0

    [sweep]
    mode = "product"                               # product | zip | random
    count = 16                                     # random only: how many draws
    [sweep.axes]
    shading = ["paper", "physical"]
    "light.azimuth" = [0, 90, 180]                 # the key light, degrees around the view axis
    "light.elevation" = [20]                       # degrees above the horizon, in camera space
    "set.sss_intensity" = [0.2, 0.5]               # any parameter `dermis info` lists
    "technique.separable-sss" = [true, false]

An axis is a list of values (product: every combination; zip: the i-th of each, all equally long;
random: one of the list each draw) or, for ``random``, a ``{ min = , max = }`` range drawn uniformly.
Axes: ``shading``, ``preset``, ``view``, ``pipeline``, ``size``, ``environment`` (a file), ``look`` (a look
file, dermis.look: applied after ``shading`` and before ``set.``/``technique.``), ``light.azimuth``,
``light.elevation``, ``light.intensity``, ``camera.azimuth`` and ``camera.elevation`` (an orbit around the
framed view's target, degrees), ``environment.rotation`` (degrees about the up axis), ``set.NAME``,
``technique.NAME``, and for an animated scene ``animation`` (a name), ``time`` (seconds into it) and
``morph.NAME`` (a morph target's weight; checked against each scene's mesh as it renders). An item is a scene and one
value per axis; its id hashes both, so the same job and seed always give the same items.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import random
from dataclasses import dataclass, field
from pathlib import Path

from ..checked_values import a_list, boolean, number, text
from ..errors import DermisError
from ..params import PARAMETERS, PIPELINES, PRESET_NAMES, SHADING_NAMES, TECHNIQUES

MODES = ("product", "zip", "random")
FORMATS = ("png", "exr")
# float channels of ID.data.exr (geometry, then the intrinsic layers), and the files beside each image
DATA_CHANNELS = ("depth", "normal", "uv", "mask", "albedo", "diffuse", "specular", "shadow", "landmarks",
                 "segmentation")
EXR_CHANNELS = DATA_CHANNELS[:8]
MAX_ITEMS = 1_000_000
JOB_KEYS = ("scenes", "size", "format", "layers", "data", "seed", "sweep", "olat")
OLAT_KEYS = ("count", "intensity")
MAX_OLAT = 1024
_PARAMETERS = {p.name: p for p in PARAMETERS}
_TECHNIQUES = {t.name for t in TECHNIQUES}
_CHOICES = {"shading": SHADING_NAMES, "preset": PRESET_NAMES, "view": ("front", "left", "right", "back"),
            "pipeline": PIPELINES}


@dataclass(frozen=True)
class Item:
    """One render: a scene and a value per swept axis."""

    scene: str  # the scene file's path, or "default"
    settings: tuple  # ((axis, value), ...) in the job's axis order
    index: int

    @property
    def id(self) -> str:
        blob = json.dumps([self.scene, [list(kv) for kv in self.settings]], sort_keys=True, default=str)
        return hashlib.sha1(blob.encode()).hexdigest()[:12]

    def setting(self, name: str, default=None):
        return dict(self.settings).get(name, default)


@dataclass
class Job:
    path: Path | None
    scenes: list[str]
    size: tuple[int, int] = (512, 512)
    format: str = "png"
    layers: list[str] = field(default_factory=list)
    data: list[str] = field(default_factory=list)
    seed: int = 0
    mode: str = "product"
    count: int = 0
    axes: dict = field(default_factory=dict)
    olat: int = 0  # lights of the OLAT layout per setting (batch.olat); 0: no OLAT
    olat_intensity: float = 1.0

    def items(self) -> list[Item]:
        """Every item, scene by scene (so a worker keeps its renderer across them), deterministic."""
        names = list(self.axes)
        if not names:
            combos = [()]
        elif self.mode == "product":
            combos = list(itertools.product(*(self.axes[n] for n in names)))
        elif self.mode == "zip":
            combos = list(zip(*(self.axes[n] for n in names)))
        else:
            rng = random.Random(self.seed)
            combos = [tuple(_draw(rng, self.axes[n]) for n in names) for _ in range(self.count)]
        lights = range(self.olat) if self.olat else [None]
        if len(combos) * len(self.scenes) * len(lights) > MAX_ITEMS:
            raise DermisError(f"the job makes {len(combos) * len(self.scenes) * len(lights):,} items; "
                              f"at most {MAX_ITEMS:,}")
        out = []
        for scene in self.scenes:
            for combo in combos:
                for light in lights:
                    settings = tuple(zip(names, combo)) + ((("olat", light),) if light is not None else ())
                    out.append(Item(scene, settings, len(out)))
        return out


def _draw(rng: random.Random, axis):
    if isinstance(axis, dict):
        return rng.uniform(axis["min"], axis["max"])
    return axis[rng.randrange(len(axis))]


def _check_value(axis: str, value, where: str):
    """One value of an axis, checked as the scene's own inputs are."""
    if axis in _CHOICES:
        return text(value, where, _CHOICES[axis])
    if axis == "size":
        from ..render.renderer import parse_size

        return "x".join(str(v) for v in parse_size(text(value, where), where))
    if axis in ("environment", "look"):  # files, resolved against the job's folder in parse_job
        return text(value, where)
    if axis == "light.azimuth":
        return number(value, where, -360.0, 360.0)
    if axis == "light.elevation":
        return number(value, where, -90.0, 90.0)
    if axis == "light.intensity":
        return number(value, where, 0.0, 1e6)
    if axis == "environment.rotation":
        return number(value, where, -360.0, 360.0)
    if axis == "camera.azimuth":
        return number(value, where, -360.0, 360.0)
    if axis == "camera.elevation":
        return number(value, where, -89.0, 89.0)
    if axis.startswith("set."):
        p = _PARAMETERS[axis[4:]]
        if p.per_channel:
            from ..checked_values import triple

            return triple(value, where, p.min, p.max, "r, g, b")
        return number(value, where, p.min, p.max)
    if axis.startswith("technique."):
        return boolean(value, where)
    if axis == "animation":
        return text(value, where)
    if axis == "time":
        return number(value, where, 0.0, 1e6)
    if axis.startswith("morph."):
        from ..scene.scene_file import MAX_MORPH_WEIGHT

        return number(value, where, -MAX_MORPH_WEIGHT, MAX_MORPH_WEIGHT)
    raise AssertionError(axis)


def _check_axis_name(axis: str, where: str) -> str:
    fixed = (*_CHOICES, "size", "environment", "look", "light.azimuth", "light.elevation", "light.intensity",
             "camera.azimuth", "camera.elevation", "environment.rotation", "animation", "time")
    if axis in fixed or (axis.startswith("set.") and axis[4:] in _PARAMETERS) or \
            (axis.startswith("technique.") and axis[10:] in _TECHNIQUES) or \
            (axis.startswith("morph.") and len(axis) > len("morph.")):
        return axis
    raise DermisError(f"{where}: unknown axis '{axis}'; sweep {', '.join(fixed)}, set.NAME (a parameter of "
                      "`dermis info`), technique.NAME or morph.NAME (a morph target of the mesh)")


def parse_job(data: dict, path: Path | None = None) -> Job:
    """A job from its TOML table (``read_job`` reads the file); every value checked, one line per mistake."""
    where = str(path or "job")
    unknown = sorted(set(data) - set(JOB_KEYS))
    if unknown:
        raise DermisError(f"{where}: unknown key(s) {', '.join(unknown)}; a job has {', '.join(JOB_KEYS)}")
    scenes = data.get("scenes", ["default"])
    if isinstance(scenes, str):
        scenes = [scenes]
    if not isinstance(scenes, list) or not scenes or not all(isinstance(s, str) for s in scenes):
        raise DermisError(f"{where} scenes: give a list of scene or mesh files (or \"default\")")
    base = path.parent if path is not None else Path.cwd()
    resolved = []
    for s in scenes:
        if s == "default":
            resolved.append(s)
            continue
        p = (base / s).resolve()
        if not p.is_file():
            raise DermisError(f"{where} scenes: {s}: file not found (paths are relative to the job file)")
        resolved.append(str(p))
    from ..render.renderer import parse_size

    size = parse_size(text(data.get("size", "512x512"), f"{where} size"), f"{where} size")
    fmt = text(data.get("format", "png"), f"{where} format", FORMATS)
    from ..params import LAYER_NAMES

    layers = [text(v, f"{where} layers", LAYER_NAMES) for v in a_list(data.get("layers", []), f"{where} layers")]
    channels = [text(v, f"{where} data", DATA_CHANNELS) for v in a_list(data.get("data", []), f"{where} data")]
    seed = int(number(data.get("seed", 0), f"{where} seed", 0, 2 ** 31))
    sweep = data.get("sweep", {})
    if not isinstance(sweep, dict):
        raise DermisError(f"{where} sweep: expected a table")
    mode = text(sweep.get("mode", "product"), f"{where} sweep.mode", MODES)
    count = int(number(sweep.get("count", 0), f"{where} sweep.count", 0, MAX_ITEMS))
    if mode == "random" and count < 1:
        raise DermisError(f"{where} sweep.count: a random sweep needs count = N draws")
    raw_axes = sweep.get("axes", {})
    if not isinstance(raw_axes, dict):
        raise DermisError(f"{where} sweep.axes: expected a table of axis = [values]")
    axes = {}
    for name, values in raw_axes.items():
        here = f"{where} sweep.axes.{name}"
        _check_axis_name(name, here)
        if isinstance(values, dict):
            if mode != "random" or set(values) != {"min", "max"}:
                raise DermisError(f"{here}: a {{ min, max }} range is for random sweeps; give a list of values")
            lo, hi = (_check_value(name, values[k], f"{here}.{k}") for k in ("min", "max"))
            if not (isinstance(lo, float) and hi >= lo):
                raise DermisError(f"{here}: min must be a number no larger than max")
            axes[name] = {"min": lo, "max": hi}
            continue
        if not isinstance(values, list) or not values:
            raise DermisError(f"{here}: expected a non-empty list of values")
        axes[name] = [_check_value(name, v, f"{here}[{i}]") for i, v in enumerate(values)]
    if mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        raise DermisError(f"{where} sweep: a zip sweep needs every axis the same length "
                          f"({', '.join(f'{k}: {len(v)}' for k, v in axes.items())})")
    olat, olat_intensity = _olat(data.get("olat"), where)
    job = Job(path, resolved, size, fmt, layers, channels, seed, mode, count, axes, olat, olat_intensity)
    if "environment" in axes:  # files, relative to the job
        job.axes["environment"] = [str((base / e).resolve()) for e in axes["environment"]]
        for e in job.axes["environment"]:
            if not Path(e).exists():
                raise DermisError(f"{where} sweep.axes.environment: {e}: not found")
    if "look" in axes:  # look files (dermis.look), relative to the job, each read and checked now
        from ..look import read_look

        job.axes["look"] = [str((base / f).resolve()) for f in axes["look"]]
        for f in job.axes["look"]:
            read_look(f)
    return job


def _olat(table, where: str) -> tuple[int, float]:
    """``[olat] count = N`` (lights of the Fibonacci layout), ``intensity`` (each light's, default 1)."""
    if table is None:
        return 0, 1.0
    if not isinstance(table, dict):
        raise DermisError(f"{where} olat: expected a table, for example [olat] count = 156")
    unknown = sorted(set(table) - set(OLAT_KEYS))
    if unknown:
        raise DermisError(f"{where} olat: unknown key(s) {', '.join(unknown)}; [olat] has {', '.join(OLAT_KEYS)}")
    count = number(table.get("count", 156), f"{where} olat.count", 1, MAX_OLAT)
    if count != int(count):
        raise DermisError(f"{where} olat.count: {count:g} is not a whole number of lights; give one, e.g. 156")
    count = int(count)
    return count, number(table.get("intensity", 1.0), f"{where} olat.intensity", 0.0, 1e6)


def read_job(path) -> Job:
    from ..user_toml import read_toml

    path = Path(path)
    return parse_job(read_toml(path), path)
