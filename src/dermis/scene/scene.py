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
    landmarks = "head-landmarks.json" # named points on the mesh (dermis.scene.landmarks), relative to this file
    labels = "head-labels.png"        # face-parsing ids in UV space, 8-bit grey (dermis.scene.face_labels)
    [morphs]                          # the scene's own expression: a weight per morph target of the mesh
    smile = 0.5
    [expressions.smile]               # what a morph target folds and flushes (animation/expressions.py):
    wrinkles = [0, 0, 1, 1]           # 0..1 for the wrinkle-mask's regions (forehead, glabella, crow's feet, nasolabial)
    blood = [0, 0.5, -0.3, 0]         # haemoglobin change in the blood-mask's (forehead, cheeks, perioral, chin)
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

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Callable

from ..errors import DermisError
from ..look import read_look
from ..optics.medium import DEFAULT_SKIN, SkinMedium
from ..params import ParamError, Params
from ..settings import RenderSettings, SceneSettings, layered_params, preset_lights
from ..user_paths import kind_of
from .camera import CameraSpec, check_view
from .lights import LIGHT_RIGS, Light
from .loaders import check_uv_origin, load_rigged_mesh
from .maps import MapImage, MapRequest, load_map
from .mesh import Mesh
from .scene_file import scene_file_settings
from .units import check_units, estimate_units_per_meter, units_notice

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
    skin: SkinMedium = DEFAULT_SKIN  # the scattering coefficients (a scene file's [skin]; dermis.optics.medium)
    # opaque black shadow casters that are not skin and are not drawn (the edge scene's blade), as
    # (N, 3) float32 positions and (M, 3) triangle indices each; the path tracer sees them too
    occluders: tuple = ()  # of (positions, indices) pairs
    settings: SceneSettings = field(default_factory=SceneSettings)  # its own layers, for dermis.settings
    # what gives the scene's landmarks and labels, {"landmarks": ..., "labels": ...}: called when one of them
    # is first asked for (a render never does; the default head's take seconds the first time on a machine)
    annotations: Callable[[], dict] | None = None
    rig: object = None  # a dermis.animation.rig.Rig: morph targets, a skin, animations; None: a still mesh
    expressions: tuple = ()  # of dermis.animation.expressions.Expression, named like the rig's morph targets
    morphs: dict = field(default_factory=dict)  # the scene file's [morphs]: its own resting expression

    @cached_property
    def landmarks(self) -> tuple:
        """Of dermis.scene.landmarks.Landmark, on ``mesh``."""
        return self._annotations().get("landmarks", ())

    @cached_property
    def labels(self) -> MapImage | None:
        """Face-parsing ids (dermis.scene.face_labels.LABELS) in UV space, (H, W, 1) uint8; read on the CPU
        only, never a texture: not a map kind."""
        return self._annotations().get("labels")

    def _annotations(self) -> dict:
        if "_annotation_values" not in self.__dict__:
            self.__dict__["_annotation_values"] = self.annotations() if self.annotations else {}
        return self.__dict__["_annotation_values"]


def missing_map_notices(maps: dict, params: Params, expressions: tuple = ()) -> list[str]:
    """One line per switched-on technique whose maps the scene lacks (the expressions' terms only where the
    scene has expressions for them to act on)."""
    from ..params import TECHNIQUES

    notices = []
    for t in TECHNIQUES:
        missing = [kind for kind in t.maps if kind not in maps]
        if not params.enabled(t.name) or not missing or (t.moving and not expressions):
            continue
        if t.derived:
            notices.append(f"{t.name}: the scene has no {' or '.join(missing)} map; dermis derives one")
        else:
            notices.append(f"{t.name}: the scene has no {' or '.join(missing)} map; it uses a neutral one")
    return notices


def _skin_params(settings: dict, notices: list[str]) -> dict:
    """The scene file's [params], with the mean free path of the skin its [skin] table names (where [params]
    does not set one): a scene's own medium is a value of the scene, under what it sets itself. A medium
    that scatters further or nearer than the parameter's range gets the range's end, announced."""
    params = settings["params"]
    if "skin" not in settings or "mean_free_path_mm" in params:
        return params
    from ..optics.transmittance import mean_free_path_mm
    from ..params import PARAMETERS_BY_NAME

    p = PARAMETERS_BY_NAME["mean_free_path_mm"]
    derived = [round(float(v), 4) for v in mean_free_path_mm(settings["skin"])]
    kept = tuple(min(p.max, max(p.min, v)) for v in derived)
    if list(kept) != derived:
        notices.append(f"[skin]: its mean free path {', '.join(f'{v:g}' for v in derived)} mm is outside "
                       f"{p.min:g}-{p.max:g} mm; the physical look uses {', '.join(f'{v:g}' for v in kept)} mm")
    return {"mean_free_path_mm": kept, **params}


def _default_head_annotations() -> dict:
    """The default head's own landmarks and label map (both from dermis' disk cache after the first time)."""
    from .default_head_landmarks import default_head_landmarks
    from .face_labels import default_head_label_map

    return {"landmarks": default_head_landmarks(),
            "labels": MapImage("labels", default_head_label_map(), "linear", "procedural default head")}


def _scene_annotations(settings: dict, mesh: Mesh) -> dict:
    """The landmarks and labels a scene file names, read and checked against its mesh."""
    found = {}
    if "landmarks" in settings:
        from .landmarks import read_landmarks

        found["landmarks"] = read_landmarks(settings["landmarks"], mesh)
    if "labels" in settings:
        from .face_labels import read_label_map

        found["labels"] = read_label_map(settings["labels"])
    return found


def _default_head_rig(mesh: Mesh):
    """The default head's expressions as morph targets, and what each folds and flushes."""
    from .default_head_expressions import DEFAULT_EXPRESSIONS, default_head_rig

    return default_head_rig(mesh), DEFAULT_EXPRESSIONS


def _checked_expressions(settings: dict, rig, expressions: tuple, source) -> tuple:
    """The scene's expressions (its file's [expressions] over the mesh's own), and its [morphs], checked
    against the rig's morph targets: a name that is none of them would do nothing."""
    names = tuple(rig.morph_names) if rig is not None else ()
    given = settings.get("expressions", ())
    for kind, entries in (("[morphs]", settings.get("morphs", {})), ("[expressions]", [e.name for e in given])):
        for name in entries:
            if name not in names:
                has = f"its morph targets are {', '.join(names[:12])}" if names else "the mesh has no morph targets"
                raise DermisError(f"{source}: {kind} names '{name[:60]}', which is not a morph target of the mesh; {has}")
    own = {e.name: e for e in expressions}
    own.update({e.name: e for e in given})
    return tuple(own.values())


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
    confine: str | Path | None = None,
    shading: str | None = None,
    look: str | Path | None = None,
    values: dict | None = None,
    switches: dict | None = None,
) -> Scene:
    """Load a scene file, a mesh file, or (``source=None``) the embedded default head.

    Flags given here override what a scene file says; the parameters and switches are layered in
    dermis.settings' one order. ``preset`` names a light situation (params.PRESETS): its rig replaces the
    lights and its values lie under everything the scene file says.
    ``environment`` (an .hdr/.exr or a baked environment folder) is checked to exist here and
    loaded by the renderer. ``confine``: a folder that every file a scene file names (its mesh, maps,
    environment, landmarks, labels, and the files a glTF or OBJ refers to) must resolve inside, for scene
    files from someone else; the caller's own arguments (``source``, ``maps``, ``environment``) are not confined.
    ``shading`` names a look (params.SHADINGS: ``paper``, the default, or ``physical``); it overrides a
    scene file's ``shading``, and a scene file's [techniques] override both. ``look`` is a look file
    (dermis.look), applied after everything a scene file says (a scene file's own ``look`` comes before
    its [params] and [techniques]); ``values`` (name: value) and ``switches`` (technique: on) after that.
    Without ``units_per_meter`` from the caller or the scene file, a mesh file's units are estimated
    from the head's size (dermis.scene.units) and a notice says so.
    """
    notices: list[str] = []
    settings: dict = {"maps": [], "params": {}, "techniques": {}}
    render = RenderSettings(preset, shading, read_look(look) if look is not None else None, dict(values or {}),
                            dict(switches or {}))
    layered_params(render=render)  # what the caller gives, checked before the slow mesh load
    mesh_path = None
    if confine is not None:
        from ..user_paths import input_dir

        input_dir(confine, "confining folder (--confine)")
    if source is not None:
        source = Path(source)
        found = kind_of(source, "scene or mesh file")
        if found == "missing":
            raise DermisError(f"{source}: file not found")
        if source.suffix.lower() in SCENE_SUFFIXES:
            settings = scene_file_settings(source, confine)
            mesh_path = settings.get("mesh")
        else:
            mesh_path = source
    if uv_origin is not None:
        settings["uv_origin"] = check_uv_origin(uv_origin)
    if units_per_meter is not None:
        settings["units_per_meter"] = check_units(units_per_meter, "--units-per-meter")
    if environment is not None:
        settings["environment"] = Path(environment)
    if settings.get("environment") is not None and kind_of(settings["environment"], "environment") == "missing":
        raise DermisError(f"{settings['environment']}: environment not found "
                          "(give an equirectangular .hdr/.exr or a baked environment folder)")

    default_annotations = dict
    if mesh_path is None:
        from .default_head import default_head

        if settings.get("uv_origin"):
            notices.append("--uv-origin is ignored for the embedded default head")
        mesh, embedded = default_head()
        rig, expressions = _default_head_rig(mesh)
        scene_units = 1.0  # the default head is modelled in metres
        label = "default head"
        default_annotations = _default_head_annotations
    else:
        mesh_confine = confine if mesh_path is not source else None
        mesh, embedded, rig = load_rigged_mesh(mesh_path, settings.get("uv_origin"), notices, confine=mesh_confine)
        expressions = ()
        label = str(source)
        if "units_per_meter" not in settings:
            scene_units = estimate_units_per_meter(mesh.positions)
            notices.append(units_notice(str(mesh_path), scene_units))
    if "units_per_meter" in settings:
        scene_units = settings["units_per_meter"]
    if "double_sided" in settings:
        mesh = replace(mesh, double_sided=settings["double_sided"])

    given = _scene_annotations(settings, mesh)  # read and checked now, where they enter
    expressions = _checked_expressions(settings, rig, expressions, source)
    loaded = dict(embedded)
    for request in settings["maps"] + list(maps or []):
        loaded[request.kind] = load_map(request.kind, request.path, request.color_space, notices)

    own = SceneSettings(settings.get("shading"), settings.get("look"), _skin_params(settings, notices),
                        settings["techniques"])
    try:
        params = layered_params(own, render)
    except ParamError as exc:
        raise DermisError(f"{source or 'scene'}: {exc}") from None
    notices += missing_map_notices(loaded, params, expressions)
    camera = settings.get("camera", CameraSpec())
    if view is not None:
        camera = replace(camera, view=check_view(view))
    return Scene(
        mesh=mesh,
        maps=loaded,
        camera=camera,
        lights=lights or preset_lights(preset, settings.get("lights") or LIGHT_RIGS["three-point"]),
        units_per_meter=scene_units,
        params=params,
        source=label,
        notices=notices,
        environment=settings.get("environment"),
        skin=settings.get("skin", DEFAULT_SKIN),
        settings=own,
        annotations=lambda: {**default_annotations(), **given},
        rig=rig,
        expressions=expressions,
        morphs=settings.get("morphs", {}),
    )
