"""A scene: mesh, maps, camera, lights, units. Loaded once, with no GL.

Three ways in, one result: a scene file (TOML), a mesh file plus flags, or
nothing at all (the embedded procedural head).

Scene file::

    mesh = "head.glb"                 # relative to this file
    uv_origin = "bottom-left"         # where v = 0 lies in the images: top-left (glTF) | bottom-left (OBJ, OpenGL)
    units_per_meter = 19.86           # mesh units in one metre
    double_sided = false              # draw back faces too (default: the glTF material's doubleSided)
    environment = "studio.hdr"        # environment light: an equirectangular .hdr/.exr or a baked
                                      # environment folder, relative to this file; none: the procedural studio
    [maps]
    color = "Map-COL.jpg"                                  # colour space: the kind's default
    specular = { path = "Map-SPEC.jpg", color_space = "srgb" }
    [camera]
    view = "front"                    # front | left | right | back
    fov = 25                          # vertical, degrees
    [[lights]]
    type = "directional"              # or "point" with position = [x, y, z]
    direction = [1, 1, 1]             # toward the light
    color = [1, 0.95, 0.9]
    intensity = 2.5
    [params]
    specular_power = 40
    [techniques]
    specular = false
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import DermisError
from ..params import ParamError, Params, preset as preset_spec
from .camera import CameraSpec, check_view
from .lights import LIGHT_RIGS, Light
from .loaders import check_uv_origin, load_mesh
from .maps import MapImage, check_color_space, load_map, map_kind
from .mesh import Mesh

SCENE_SUFFIXES = {".toml"}


@dataclass
class Scene:
    mesh: Mesh
    maps: dict[str, MapImage]
    camera: CameraSpec = field(default_factory=CameraSpec)
    lights: tuple[Light, ...] = LIGHT_RIGS["three-point"]
    units_per_meter: float = 1.0
    params: Params = field(default_factory=Params)
    source: str = "default head"
    notices: list[str] = field(default_factory=list)
    environment: Path | None = None  # .hdr/.exr or baked folder (bake.environment.load_environment); None: procedural


@dataclass(frozen=True)
class MapRequest:
    """A map asked for by the user: ``--map KIND[@SPACE]=PATH`` or a scene file's [maps] entry."""

    kind: str
    path: Path
    color_space: str | None = None

    @classmethod
    def parse(cls, text: str) -> "MapRequest":
        if "=" not in text:
            raise DermisError(f"--map '{text}': write it as KIND=PATH or KIND@srgb=PATH, for example color=albedo.png")
        key, path = text.split("=", 1)
        kind, _, space = key.partition("@")
        map_kind(kind.strip(), "--map")
        return cls(kind.strip(), Path(path.strip()), check_color_space(space.strip(), f"--map {kind}") if space else None)


def _vec3(value, where: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        v = ()
    if len(v) != 3:
        raise DermisError(f"{where}: expected three numbers [x, y, z], got {value!r}")
    return v


def _number(value, where: str, lo: float, hi: float) -> float:
    """A scene file's number, checked: one clear line for text, NaN or a value out of range."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise DermisError(f"{where}: expected a number, got {value!r}") from None
    if not lo <= number <= hi:
        raise DermisError(f"{where} = {number:g} is out of range [{lo:g}, {hi:g}]")
    return number


def _units(value, where: str) -> float:
    try:
        units = float(value)
    except (TypeError, ValueError):
        units = float("nan")
    if not units > 0 or units == float("inf"):
        raise DermisError(f"{where}: units per metre must be a positive number, got {value!r}")
    return units


def _read_toml(path: Path) -> dict:
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise DermisError(f"{path}: not a valid scene file ({exc})") from None
    except OSError as exc:
        raise DermisError(f"{path}: cannot read the scene file ({exc.strerror})") from None


def _parse_lights(entries, where: str) -> tuple[Light, ...]:
    lights = []
    for i, entry in enumerate(entries):
        here = f"{where} [[lights]] #{i + 1}"
        kind = entry.get("type", "directional")
        key = "position" if kind == "point" else "direction"
        if key not in entry:
            raise DermisError(f"{here}: a {kind} light needs '{key}'")
        lights.append(
            Light(
                kind,
                _vec3(entry[key], f"{here} {key}"),
                _vec3(entry.get("color", (1.0, 1.0, 1.0)), f"{here} color"),
                _number(entry.get("intensity", 1.0), f"{here} intensity", 0.0, 1e6),
                bool(entry.get("shadows", True)),
                entry.get("space", "world"),
            )
        )
    return tuple(lights)


def _scene_file_settings(path: Path) -> dict:
    """Turn a scene file into the keyword arguments of :func:`load_scene`."""
    data = _read_toml(path)
    base = path.parent
    where = str(path)
    known = {"mesh", "uv_origin", "units_per_meter", "double_sided", "environment", "maps", "camera", "lights", "params", "techniques"}
    unknown = set(data) - known
    if unknown:
        raise DermisError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(known))}")
    settings: dict = {}
    if "mesh" in data:
        settings["mesh"] = base / data["mesh"]
    if "uv_origin" in data:
        settings["uv_origin"] = data["uv_origin"]
    if "units_per_meter" in data:
        settings["units_per_meter"] = data["units_per_meter"]
    if "double_sided" in data:
        if not isinstance(data["double_sided"], bool):
            raise DermisError(f"{where}: double_sided must be true or false, got {data['double_sided']!r}")
        settings["double_sided"] = data["double_sided"]
    if "environment" in data:
        if not isinstance(data["environment"], str):
            raise DermisError(f"{where}: environment must be a path (an .hdr/.exr or a baked folder), got {data['environment']!r}")
        settings["environment"] = base / data["environment"]
    maps = []
    for kind, entry in data.get("maps", {}).items():
        map_kind(kind, where)
        entry = {"path": entry} if isinstance(entry, str) else dict(entry)
        if "path" not in entry:
            raise DermisError(f"{where}: map '{kind}' needs a path")
        space = entry.get("color_space")
        maps.append(MapRequest(kind, base / entry["path"], check_color_space(space, f"{where} map '{kind}'") if space else None))
    settings["maps"] = maps
    camera = data.get("camera", {})
    if camera:
        settings["camera"] = CameraSpec(
            view=check_view(camera.get("view", "front")),
            fov_y=_number(camera.get("fov", 25.0), f"{where} camera.fov", 1.0, 170.0),
            position=_vec3(camera["position"], f"{where} camera.position") if "position" in camera else None,
            target=_vec3(camera["target"], f"{where} camera.target") if "target" in camera else None,
        )
    if "lights" in data:
        settings["lights"] = _parse_lights(data["lights"], where)
    settings["params"] = data.get("params", {})
    settings["techniques"] = data.get("techniques", {})
    return settings


def missing_map_notices(maps: dict, params: Params) -> list[str]:
    """One line per switched-on technique whose maps the scene lacks."""
    from ..params import TECHNIQUES

    notices = []
    for t in TECHNIQUES:
        missing = [kind for kind in t.maps if kind not in maps]
        if not params.enabled(t.name) or not missing:
            continue
        if t.derived:
            notices.append(f"{t.name}: the scene has no {' or '.join(missing)} map; dermis derives one")
        else:
            notices.append(f"{t.name}: the scene has no {' or '.join(missing)} map; it uses a neutral one")
    return notices


def load_scene(
    source: str | Path | None = None,
    *,
    maps: list[MapRequest] | None = None,
    uv_origin: str | None = None,
    units_per_meter: float | None = None,
    view: str | None = None,
    lights: tuple[Light, ...] | None = None,
    preset: str | None = None,
    environment: str | Path | None = None,
) -> Scene:
    """Load a scene file, a mesh file, or (``source=None``) the embedded default head.

    Flags given here override what a scene file says. ``preset`` names a light situation
    (params.PRESETS): its rig replaces the lights and its values are applied first.
    ``environment`` (an .hdr/.exr or a baked environment folder) is checked to exist here and
    loaded by the renderer.
    """
    notices: list[str] = []
    settings: dict = {"maps": [], "params": {}, "techniques": {}}
    mesh_path = None
    if source is not None:
        source = Path(source)
        if not source.exists():
            raise DermisError(f"{source}: file not found")
        if source.suffix.lower() in SCENE_SUFFIXES:
            settings = _scene_file_settings(source)
            mesh_path = settings.get("mesh")
        else:
            mesh_path = source
    if uv_origin is not None:
        settings["uv_origin"] = uv_origin
    if units_per_meter is not None:
        settings["units_per_meter"] = units_per_meter
    if uv_origin is not None:
        check_uv_origin(uv_origin)
    if environment is not None:
        settings["environment"] = Path(environment)
    if settings.get("environment") is not None and not settings["environment"].exists():
        raise DermisError(f"{settings['environment']}: environment not found "
                          "(give an equirectangular .hdr/.exr or a baked environment folder)")

    if mesh_path is None:
        from .default_head import build_default_head

        if settings.get("uv_origin"):
            notices.append("--uv-origin is ignored for the embedded default head")
        mesh, embedded = build_default_head()
        scene_units = 1.0  # the default head is modelled in metres
        label = "default head"
    else:
        mesh, embedded = load_mesh(mesh_path, settings.get("uv_origin"), notices)
        scene_units = 1.0
        label = str(source)
    if "units_per_meter" in settings:
        scene_units = _units(settings["units_per_meter"], "units_per_meter")
    if "double_sided" in settings:
        mesh = replace(mesh, double_sided=settings["double_sided"])

    loaded = dict(embedded)
    for request in settings["maps"] + list(maps or []):
        loaded[request.kind] = load_map(request.kind, request.path, request.color_space)

    try:
        params = Params()
        if preset is not None:
            params.apply_preset(preset)
            lights = LIGHT_RIGS[preset_spec(preset).rig]
        for name, value in settings["params"].items():
            params[name] = value
        for name, on in settings["techniques"].items():
            if not isinstance(on, bool):
                raise ParamError(f"technique '{name}' must be true or false, got {on!r}")
            params.set_technique(name, on)
    except ParamError as exc:
        raise DermisError(f"{source or 'scene'}: {exc}") from None
    notices += missing_map_notices(loaded, params)
    camera = settings.get("camera", CameraSpec())
    if view is not None:
        camera = replace(camera, view=check_view(view))
    return Scene(
        mesh=mesh,
        maps=loaded,
        camera=camera,
        lights=lights or settings.get("lights") or LIGHT_RIGS["three-point"],
        units_per_meter=scene_units,
        params=params,
        source=label,
        notices=notices,
        environment=settings.get("environment"),
    )
