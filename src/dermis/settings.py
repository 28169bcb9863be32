"""The one order of settings: which of the places a parameter or a switch can come from wins.

    the table's defaults
    < the preset (a light situation, params.PRESETS)
    < the shading (params.SHADINGS; the one given for this render, else the scene file's)
    < the scene file's look file (``look = "FILE"``)
    < the scene file's [params] and [techniques]
    < the look file given for this render (--look, a batch item's look, the viewer's compare side)
    < the values given for this render (--set, --enable/--disable, a batch item's set.NAME and technique.NAME)

Explicit beats bundle: a preset or a shading never overrides a value the scene file sets; whatever is
given for one render overrides the scene. A look file given for the render comes after the scene
because a look saved in the viewer names every value as it was tuned over that scene: under the
scene's [params] it would lose the changes made to them. Every entry point (dermis render, view,
bench, batch, reference, compare, and load_scene for API callers) goes through :func:`layered_params`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .params import Params, preset as preset_spec


@dataclass(frozen=True)
class SceneSettings:
    """What a scene says about its own parameters: its shading, its look file, [params], [techniques]."""

    shading: str | None = None
    look: object = None  # a dermis.look.Look, read and checked
    params: dict = field(default_factory=dict)
    techniques: dict = field(default_factory=dict)


@dataclass(frozen=True)
class RenderSettings:
    """What is given for one render: a preset, a shading, a look file, single values and switches."""

    preset: str | None = None
    shading: str | None = None
    look: object = None  # a dermis.look.Look, read and checked
    params: dict = field(default_factory=dict)
    techniques: dict = field(default_factory=dict)


def layered_params(scene: SceneSettings = SceneSettings(), render: RenderSettings = RenderSettings()) -> Params:
    """The parameters and switches of one render, every layer in the order above (ParamError on a bad one)."""
    params = Params()
    if render.preset is not None:
        params.apply_preset(render.preset)
    shading = render.shading or scene.shading
    if shading is not None:
        params.apply_shading(shading)
    for look, values, switches in ((scene.look, scene.params, scene.techniques),
                                   (render.look, render.params, render.techniques)):
        if look is not None:
            look.apply(params)
        for name, value in values.items():
            params[name] = value
        for name, on in switches.items():
            params.set_technique(name, on)
    return params


def preset_lights(preset: str | None, lights):
    """The lights of a render: a preset's rig replaces the scene's (a preset is a light situation)."""
    if preset is None:
        return lights
    from .scene.lights import LIGHT_RIGS

    return LIGHT_RIGS[preset_spec(preset).rig]


def flag_switches(enable=None, disable=None) -> dict:
    """--enable and --disable as one table of switches (a name in both: off, as --disable comes last)."""
    return {**{name: True for name in enable or []}, **{name: False for name in disable or []}}


def scene_pose(scene, animation=None, time=None, morphs=None):
    """The pose of one render (a dermis.animation.rig.Pose), its layers in one order:

        the mesh's own weights (glTF mesh.weights) and its nodes' rest transforms
        < the scene file's [morphs] (the scene's own resting expression)
        < the animation given for this render (--animation, the first one when only --time is given), at ``time``
        < the morph weights given for this render (--morph, a batch item's morph.NAME, the viewer's sliders)

    None when nothing poses the mesh: a still render draws the rest mesh exactly as loaded. Every entry point
    (dermis render, view, batch, bench) goes through here.
    """
    from .errors import DermisError

    if animation is None and time is None and not morphs and not scene.morphs:
        return None
    rig = scene.rig
    if rig is None:
        raise DermisError(f"{scene.source}: the scene has no morph targets, skin or animation to pose; "
                          "leave out --morph, --animation and --time")
    from .animation.pose import evaluate_pose

    return evaluate_pose(rig, animation, time, morphs, rest_morphs=scene.morphs)
