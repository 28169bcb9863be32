"""Reading a scene file (TOML) into :func:`dermis.scene.scene.load_scene`'s settings, every value checked.

A scene file may come from anyone (a render service, a batch of scenes someone sent): it is read as a
regular file of at most ``user_toml.MAX_TOML_BYTES``, as UTF-8, and every key's type, finiteness and range is
checked before anything uses it, with one line naming the file and the key. Unknown keys are errors
(a typo must not silently do nothing).
"""

from __future__ import annotations

from pathlib import Path

from ..checked_values import boolean, number, shown as _show, table, text, triple, type_name as _type_name
from ..errors import DermisError
from ..look import read_look
from ..params import SHADING_NAMES
from ..user_paths import confined
from ..user_toml import read_toml
from .camera import CameraSpec, check_view
from .lights import LIGHT_SPACES, LIGHT_TYPES, MAX_LIGHTS, Light
from .loaders import UV_ORIGINS
from .maps import COLOR_SPACES, MapRequest, map_kind
from .units import check_units

MAX_COORDINATE = 1e7  # camera and light coordinates, in mesh units: beyond this float32 view math breaks

TOP_KEYS = ("mesh", "uv_origin", "units_per_meter", "double_sided", "environment", "maps", "camera", "lights",
            "params", "techniques", "skin", "shading", "look", "landmarks", "labels", "morphs", "expressions")
CAMERA_KEYS = ("view", "fov", "position", "target")
LIGHT_KEYS = ("type", "direction", "position", "color", "intensity", "shadows", "space")
MAP_KEYS = ("path", "color_space")
EXPRESSION_KEYS = ("wrinkles", "blood")
MAX_MORPH_WEIGHT = 1e3  # glTF leaves weights unbounded; past this a shape is surely a typo


class _Where:
    """The file and key an error names."""

    def __init__(self, path: Path):
        self.path = path

    def __call__(self, key: str) -> str:
        return f"{self.path}: {key}"


def vec3(value, where: str, lo: float = -MAX_COORDINATE, hi: float = MAX_COORDINATE) -> tuple[float, float, float]:
    return triple(value, where, lo, hi)


def file_path(value, base: Path, where: str, confine) -> Path:
    """A path the scene names, relative to the scene file's folder, confined when asked."""
    if not isinstance(value, str) or not value.strip():
        raise DermisError(f"{where}: expected a file path as text, got {_type_name(value)} {_show(value)}")
    if "\x00" in value:
        raise DermisError(f"{where}: the path holds a NUL character")
    return confined(base / value, confine, where)


def _light(entry, here: str) -> Light:
    entry = table(entry, here, LIGHT_KEYS)
    kind = text(entry.get("type", "directional"), f"{here} type", LIGHT_TYPES)
    key = "position" if kind == "point" else "direction"
    if key not in entry:
        raise DermisError(f"{here}: a {kind} light needs '{key}'")
    vector = vec3(entry[key], f"{here} {key}")
    if kind == "directional" and max(abs(v) for v in vector) == 0.0:
        raise DermisError(f"{here} direction: a directional light needs a non-zero direction")
    return Light(kind, vector, vec3(entry.get("color", [1.0, 1.0, 1.0]), f"{here} color", 0.0, 1e6),
                 number(entry.get("intensity", 1.0), f"{here} intensity", 0.0, 1e6),
                 boolean(entry.get("shadows", True), f"{here} shadows"),
                 text(entry.get("space", "world"), f"{here} space", LIGHT_SPACES))


def _camera(data, where: _Where) -> CameraSpec:
    camera = table(data, where("camera"), CAMERA_KEYS)
    spec = CameraSpec(
        view=check_view(text(camera.get("view", "front"), where("camera.view"))),
        fov_y=number(camera.get("fov", 25.0), where("camera.fov"), 1.0, 170.0),
        position=vec3(camera["position"], where("camera.position")) if "position" in camera else None,
        target=vec3(camera["target"], where("camera.target")) if "target" in camera else None,
    )
    if spec.position is not None and spec.target is not None and spec.position == spec.target:
        raise DermisError(f"{where('camera')}: position and target are the same point; the camera must look "
                          "from somewhere else")
    return spec


def _region_row(value, where: str, lo: float, hi: float) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != 4:
        raise DermisError(f"{where}: expected 4 numbers, one a region, got {_type_name(value)} {_show(value)}")
    return tuple(number(v, where, lo, hi) for v in value)


def _expressions(data, where: _Where) -> tuple:
    """[expressions.NAME]: what the morph target NAME folds (``wrinkles``, 0..1 a region of the wrinkle mask)
    and how it moves the blood (``blood``, a haemoglobin change a region of the blood mask)."""
    from ..animation.expressions import Expression

    found = []
    for name, entry in table(data, where("expressions")).items():
        here = where(f"expressions.{name[:40]}")
        entry = table(entry, here, EXPRESSION_KEYS)
        found.append(Expression(name, "from the scene file",
                                _region_row(entry.get("wrinkles", [0, 0, 0, 0]), f"{here}.wrinkles", 0.0, 1.0),
                                _region_row(entry.get("blood", [0, 0, 0, 0]), f"{here}.blood", -10.0, 10.0)))
    return tuple(found)


def scene_file_settings(path: Path, confine=None) -> dict:
    """Turn a scene file into the keyword arguments of :func:`load_scene`.

    ``confine``: a folder every file the scene names must lie inside (see dermis.user_paths).
    """
    path = Path(path)
    data = read_toml(path)
    base = path.parent
    where = _Where(path)
    table(data, str(path), TOP_KEYS)
    settings: dict = {}
    if "mesh" in data:
        settings["mesh"] = file_path(data["mesh"], base, where("mesh"), confine)
    if "uv_origin" in data:
        settings["uv_origin"] = text(data["uv_origin"], where("uv_origin"), UV_ORIGINS)
    if "units_per_meter" in data:
        units = data["units_per_meter"]
        if not isinstance(units, (int, float)) or isinstance(units, bool):
            raise DermisError(f"{where('units_per_meter')}: expected a number, got {_type_name(units)} {_show(units)}")
        settings["units_per_meter"] = check_units(units, where("units_per_meter"))
    if "double_sided" in data:
        settings["double_sided"] = boolean(data["double_sided"], where("double_sided"))
    if "environment" in data:
        settings["environment"] = file_path(data["environment"], base, where("environment"), confine)
    for key in ("landmarks", "labels"):  # read once the mesh is (landmarks index its triangles)
        if key in data:
            settings[key] = file_path(data[key], base, where(key), confine)
    maps = []
    for kind, entry in table(data.get("maps", {}), where("maps")).items():
        here = where(f"maps.{kind[:40]}")
        map_kind(kind, str(path))
        entry = {"path": entry} if isinstance(entry, str) else table(entry, here, MAP_KEYS)
        if "path" not in entry:
            raise DermisError(f"{here}: a map needs a path")
        space = text(entry["color_space"], f"{here} color_space", COLOR_SPACES) if "color_space" in entry else None
        maps.append(MapRequest(kind, file_path(entry["path"], base, here, confine), space))
    settings["maps"] = maps
    if "camera" in data:
        settings["camera"] = _camera(data["camera"], where)
    if "lights" in data:
        entries = data["lights"]
        if not isinstance(entries, list) or not entries:
            raise DermisError(f"{where('lights')}: expected one or more [[lights]] tables, "
                              f"got {_type_name(entries)} {_show(entries)}")
        if len(entries) > MAX_LIGHTS:
            raise DermisError(f"{where('lights')}: {len(entries)} lights; dermis shades at most {MAX_LIGHTS}")
        settings["lights"] = tuple(_light(e, f"{path} [[lights]] #{i + 1}") for i, e in enumerate(entries))
    if "shading" in data:  # a look (params.SHADINGS): its switches come before [techniques]
        settings["shading"] = text(data["shading"], where("shading"), SHADING_NAMES)
    if "skin" in data:  # the skin's scattering coefficients (dermis.optics.medium)
        from ..optics.medium import medium_from_table

        settings["skin"] = medium_from_table(data["skin"], where("skin"))
    if "look" in data:  # a look file (dermis.look): applied before this file's own [params] and [techniques]
        settings["look"] = read_look(file_path(data["look"], base, where("look"), confine))
    if "morphs" in data:  # the scene's own expression: morph target -> weight (checked against the mesh later)
        settings["morphs"] = {name: number(w, where(f"morphs.{name[:40]}"), -MAX_MORPH_WEIGHT, MAX_MORPH_WEIGHT)
                              for name, w in table(data["morphs"], where("morphs")).items()}
    if "expressions" in data:
        settings["expressions"] = _expressions(data["expressions"], where)
    settings["params"] = table(data.get("params", {}), where("params"))
    settings["techniques"] = {name: boolean(on, where(f"techniques.{name[:40]}"))
                              for name, on in table(data.get("techniques", {}), where("techniques")).items()}
    return settings
