"""The one table of everything a user can tune: parameters, techniques, layers.

Every other place derives from here: the GLSL uniform block (render.uniforms),
``--set`` and ``--enable/--disable`` (cli), scene files' ``[params]``,
``dermis info --json`` and the docs table. Nothing of dermis but its error type is imported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from types import MappingProxyType

from .errors import DermisError, short_repr


class ParamError(DermisError, ValueError):
    """A bad parameter name or value; the message names the parameter (a user's mistake, as every
    :class:`DermisError`; still a ``ValueError`` for API callers that catch that)."""


@dataclass(frozen=True)
class Parameter:
    name: str  # snake_case; also the GLSL uniform name, prefixed ``u_``
    default: float | tuple[float, float, float]
    min: float
    max: float
    units: str
    doc: str
    kind: str = "float"  # "float", "color" (linear RGB) or "rgb" (a quantity per channel); each channel in [min, max]
    section: str = ""  # a SECTIONS name: where the viewer's panel and the docs group it (set by _in below)

    @property
    def per_channel(self) -> bool:
        """Three values, red, green, blue: a colour or a quantity per channel."""
        return self.kind in ("color", "rgb")

    @property
    def glsl_type(self) -> str:
        return "vec3" if self.per_channel else "float"


@dataclass(frozen=True)
class Technique:
    name: str  # kebab-case public name; GLSL define is TECH_<NAME>
    default: bool
    doc: str
    maps: tuple[str, ...] = ()  # map kinds it reads; without them it gets their neutral value
    derived: bool = False  # True: a lacking map is derived in the shader instead (still works)
    section: str = ""  # a SECTIONS name (set by _in below)
    through: str = ""  # a technique whose input this one changes: it shows only with that one on
    moving: bool = False  # acts on a posed face only (the expressions' terms): a still scene needs none of its maps

    @property
    def define(self) -> str:
        return "TECH_" + self.name.upper().replace("-", "_")


@dataclass(frozen=True)
class Layer:
    name: str
    doc: str
    data: bool = False  # values are data, not light: written as they are, no exposure or sRGB curve
    texture_space: bool = False  # a UV-space image of the texture-space pipeline, at --ts-size

    @property
    def index(self) -> int:
        return LAYER_NAMES.index(self.name)


@dataclass(frozen=True)
class Section:
    """A group of parameters and techniques: the paper's sections, and what lies beyond the paper."""

    name: str
    title: str


SECTIONS: tuple[Section, ...] = (
    Section("output", "Output"),
    Section("detail", "§2 Geometric detail"),
    Section("illumination", "§3 Maps, illumination, occlusion and shadows"),
    Section("specular", "§4 Specular and perspiration"),
    Section("scattering", "§5 Scattering, translucency and rim light"),
    Section("process", "§6 Rendering process"),
    Section("physical", "Physical skin (beyond the paper)"),
    Section("diffusion", "Diffusion passes (beyond the paper)"),
    Section("expression", "Expressions: wrinkles and blood flow (beyond the paper)"),
)
SECTION_NAMES = tuple(s.name for s in SECTIONS)


def _in(section: str, *entries):
    """The table's entries of one section, each told its section."""
    assert section in SECTION_NAMES, section
    return tuple(replace(entry, section=section) for entry in entries)


# Jensen et al.'s skin1 as a mean free path l per channel: the length d of Burley's profile fitted to the
# Monte-Carlo walk of its coefficients (optics.transmittance.skin_shape_length_mm) times s(Rd), so that at
# skin1's own albedo d = l / s(A) is that fit (optics.transmittance.mean_free_path_mm; tests/test_optics.py)
SKIN1_MEAN_FREE_PATH_MM = (2.440, 1.678, 0.978)
PARAMETERS: tuple[Parameter, ...] = (
    # output
    *_in("output",
        Parameter("exposure", 0.0, -10.0, 10.0, "EV", "camera exposure in stops; the image is scaled by 2^exposure"),
        Parameter("background", (0.02, 0.021, 0.024), 0.0, 1.0, "", "linear colour behind the head", kind="color"),
    ),
    # §2 geometric detail
    *_in("detail",
        Parameter("normal_strength", 1.0, 0.0, 4.0, "", "tilt of the detail normal map (0 flat, 1 as baked), §2"),
        Parameter("detail_shadow", 0.6, 0.0, 1.0, "", "normal-map detail kept in shadow (§4: details are weaker in shadow)"),
        Parameter("detail_highlight", 1.5, 1.0, 3.0, "", "normal-map detail in highlights (§4: stronger in highlights)"),
        Parameter("bump_strength", 12.0, 0.0, 128.0, "", "slope per height step of one texel: how deep the bump map's pores read, §2"),
        Parameter("parallax_scale", 0.012, 0.0, 0.08, "UV", "parallax offset per unit height, with offset limiting [Welsh 2004]"),
    ),
    # §3.1 fundamental maps
    *_in("illumination",
        Parameter("diffuse_map_strength", 0.3, 0.0, 1.0, "", "how much the diffuse (roughness) map scales diffuse light around its mid-grey, §3.1"),
        # §3.2 illumination
        Parameter("ambient", 0.03, 0.0, 2.0, "", "flat ambient light (a fraction of the colour map) when env-diffuse is off"),
        Parameter("ramp_strength", 1.0, 0.0, 1.0, "", "blend from plain Lambert (0) to the colour gradient (1), §3.2"),
        Parameter("ramp_outdoor", 0.0, 0.0, 1.0, "", "which gradient: indoor three-point (0) to soft outdoor (1), §3.2"),
        Parameter("backscatter_strength", 1.0, 0.0, 1.0, "", "weight of Eq. 1's luminance blend toward the blurred normal and saturated colour"),
        Parameter("oren_nayar_sigma", 0.35, 0.0, 1.5, "rad", "Oren-Nayar surface roughness at a roughness-map value of 1 [Oren & Nayar 1994]"),
        Parameter("env_diffuse_intensity", 0.35, 0.0, 4.0, "", "diffuse environment cube light, §3.2 [Dietrich 2002]"),
        Parameter("env_contrast", 0.8, 0.0, 2.0, "", "contrast of the diffuse cube around its mean (1 unchanged), §3.2"),
        Parameter("env_saturation", 0.9, 0.0, 2.0, "", "saturation of the diffuse cube (1 unchanged), §3.2"),
        # §3.3 occlusion and shadows
        Parameter("ao_strength", 1.0, 0.0, 1.0, "", "how much the ambient-occlusion map darkens indirect light, §3.3"),
        Parameter("shadow_strength", 1.0, 0.0, 1.0, "", "how dark the shadow-mapped areas get, §3.3"),
        Parameter("shadow_bias", 1.5, 0.0, 20.0, "texel", "normal-offset bias in shadow-map texels (against acne)"),
        Parameter("shadow_softness", 1.5, 0.0, 6.0, "texel",
                  "PCF filter radius in shadow-map texels (texture space lights with one tap: its blur softens)"),
    ),
    # §4 specular
    *_in("specular",
        Parameter("specular_intensity", 0.2, 0.0, 4.0, "", "Blinn-Phong specular scale, times the oiliness map, §4"),
        Parameter("specular_power", 36.0, 1.0, 512.0, "", "Blinn-Phong exponent (shininess), §3.2/§4"),
        Parameter("specular_tint", (0.92, 0.96, 1.0), 0.0, 1.0, "", "the oil's subtle blue/white tint, §4", kind="color"),
        Parameter("sweat", 0.0, 0.0, 1.0, "", "the character's sweat factor: how much of the noise map forms beads, §4"),
        Parameter("sweat_contrast", 8.0, 1.0, 32.0, "", "contrast that turns the noise map into sparkling beads, §4"),
        Parameter("sweat_power", 220.0, 1.0, 1024.0, "", "shininess of the sweat beads, §4"),
        Parameter("sweat_intensity", 1.5, 0.0, 8.0, "", "specular scale of the sweat beads, §4"),
        Parameter("env_specular_intensity", 0.15, 0.0, 4.0, "", "blurred cube-map reflections, times oiliness, §4"),
        Parameter("env_specular_contrast", 0.5, 0.0, 2.0, "", "contrast of the reflection cube (§4: lowered), 1 unchanged"),
        Parameter("env_specular_blur", 3.0, 0.0, 8.0, "mip", "mip level of the reflection cube: how blurred reflections are, §4"),
    ),
    # §5 subsurface scattering, translucency, rim
    *_in("scattering",
        Parameter("softness_min", 0.0, -5.0, 5.0, "", "Campin's lower softness bound in Eq. 2, §5.1"),
        Parameter("softness_max", 0.8, -5.0, 5.0, "", "Campin's upper softness bound in Eq. 2, §5.1"),
        Parameter("sss_intensity", 0.5, 0.0, 4.0, "", "strength of the Eq. 2 ramp colour added to the skin, §5.1"),
        Parameter("sss_use_map", 1.0, 0.0, 1.0, "", "colour ramp (0) or black-white ramp times the SSS colour map (1), §5.1"),
        Parameter("translucency_intensity", 2.0, 0.0, 16.0, "", "glow of ears and nose lit from behind, Eq. 3-4, §5.2"),
        Parameter("translucency_env", 0.15, 0.0, 4.0, "", "translucency from the environment cube looked up by -V, §5.2"),
        Parameter("rim_intensity", 0.15, 0.0, 4.0, "", "rim light: the facing ratio times a bluish colour, §5.3"),
        Parameter("rim_power", 3.0, 0.5, 8.0, "", "exponent on the facing ratio: higher hugs the silhouette, §5.3"),
        Parameter("rim_color", (0.55, 0.68, 1.0), 0.0, 1.0, "", "the rim light's bluish colour, §5.3", kind="color"),
    ),
    # §6 rendering process
    *_in("process",
        Parameter("ts_blur_mm", 4.0, 0.0, 30.0, "mm", "texture-space blur radius on the skin where the mask is 1, §6"),
        Parameter("ts_blur_min", 0.25, 0.0, 1.0, "", "fraction of that radius where the mask is 0 (the skin's base softness), §6"),
        Parameter("post_blur_radius", 6.0, 0.0, 32.0, "px", "post-process blur radius where Eq. 4's translucency is 1, §6"),
    ),
    # physically based skin (beyond the paper): the boundary's specular, d'Eon & Luebke 2007, Unreal's dual lobe
    *_in("physical",
        Parameter("spec_roughness", 0.3, 0.05, 1.0, "",
                  "Beckmann slope roughness of the skin's oily boundary (d'Eon 2007: 0.3; the path tracer's too)"),
        Parameter("spec_strength", 1.0, 0.0, 4.0, "",
                  "rho_s of the microfacet lobe: 1 = the rough dielectric exactly, times the oiliness map / its neutral 0.25"),
        Parameter("boundary_f0", 0.028, 0.0, 0.1, "", "Fresnel reflectance at normal incidence: 0.028 is eta 1.4, skin's"),
        Parameter("lobe_mix", 0.85, 0.0, 1.0, "", "weight of the sharper of the two specular lobes (Unreal's skin: 0.85)"),
        Parameter("lobe_roughness_0", 0.75, 0.1, 2.0, "", "the sharper lobe's roughness, times spec_roughness (Unreal: 0.75)"),
        Parameter("lobe_roughness_1", 1.3, 0.1, 3.0, "", "the wider lobe's roughness, times spec_roughness (Unreal: 1.3)"),
        Parameter("transmittance_intensity", 1.0, 0.0, 8.0, "",
                  "light through thin skin from behind (1: as the Monte-Carlo walk through a slab of skin lets it) [Jimenez et al. 2010]"),
        Parameter("penumbra_mm", 4.0, 0.25, 8.0, "mm",
                  "radius on the skin of the shadow filter the scattered shadow reads: the wider, the further red "
                  "bleeds into shadow (skin's red edge response still holds 8 % at 4 mm) [FaceWorks]"),
        Parameter("curvature_scale", 1.0, 0.0, 4.0, "",
                  "scales the surface curvature the pre-integrated diffuse reads (1: the mesh's own) [Penner 2011]"),
        Parameter("mean_free_path_mm", SKIN1_MEAN_FREE_PATH_MM, 0.01, 20.0, "mm",
                  "how far light scatters in the skin, per channel: the profile's shape length is this over s(A) of "
                  "the albedo A [Christensen & Burley 2015, Eq. 5]; default skin1's (a [skin] medium gives its own)",
                  kind="rgb"),
    ),
    # diffusion passes on the skin's profile (beyond the paper)
    *_in("diffusion",
        Parameter("sss_samples", 17.0, 3.0, 63.0, "",
                  "taps per 1D pass of the separable SSS kernel (rounded to odd) [Jimenez et al. 2015: 17 for close-ups]"),
    ),
    # the face in motion (beyond the paper): what an expression does to the skin's folds and colour
    *_in("expression",
        Parameter("wrinkle_strength", 1.0, 0.0, 2.0, "",
                  "tilt of the expressions' wrinkle normal map where its masks and the expression weights say "
                  "[Jimenez et al. 2011]"),
        Parameter("blood_flow", 1.0, 0.0, 4.0, "",
                  "scales the change of haemoglobin an expression causes (flushing, blanching where the skin "
                  "stretches) [Jimenez et al. 2010]"),
    ),
)

TECHNIQUES: tuple[Technique, ...] = (
    *_in("detail",
        Technique("normal-map", True, "detail normal map, weaker in shadow and stronger in highlights, §2/§4", ("normal",)),
        Technique("bump", True, "bump normals from the grey height map, merged with the detail normals (RNM), §2", ("height",)),
        Technique("parallax", False, "parallax mapping with offset limiting from the height map [Welsh 2004], §2", ("height",)),
    ),
    *_in("illumination",
        Technique("ramp", True, "Blinn-Phong diffuse remapped through a colour gradient per light situation, §3.2"),
        Technique("backscatter", True, "Eq. 1: less normal detail and more saturated colour where luminance is low, §3.2",
                  ("normal-blurred", "color-saturated"), derived=True),
        Technique("oren-nayar", False, "Oren-Nayar diffuse instead of Lambert, roughness from the diffuse map, §3.2", ("roughness",)),
        Technique("env-diffuse", True, "diffuse light from the blurred environment cube, by the normal-mapped normal, §3.2"),
        Technique("ao", True, "ambient-occlusion map on indirect light, §3.3", ("ao",)),
        Technique("shadows", True, "a PCF-filtered shadow map per shadowing light, §3.3"),
    ),
    *_in("specular",
        Technique("specular", True, "Blinn-Phong specular scaled by the oiliness map, blue/white tint, §4", ("specular",)),
        Technique("perspiration", True, "sweat beads from the noise map and the sweat factor, §4", ("perspiration",),
                  derived=True),
        Technique("env-specular", True, "blurred cube-map reflections by the reflection vector, §4"),
    ),
    *_in("scattering",
        Technique("sss", True, "Campin's subsurface approximation, Eq. 2, through a ramp, §5.1", ("sss",)),
        Technique("translucency", True, "ears and nose glowing when lit from behind, Eq. 3 and 4, §5.2", ("ear-mask", "nose-mask")),
        Technique("rim", True, "rim light: facing ratio times a bluish colour, §5.3"),
    ),
    *_in("process",
        Technique("post-blur", False, "post-process blur of the screen image where the translucency factor says, §6"),
        Technique("fxaa", False, "fast approximate anti-aliasing of the resolved image [Lottes 2009], for one sample "
                  "a pixel (--samples 0) instead of 4x MSAA"),
        Technique("half-rate-diffuse", False, "the diffuse light and the shadows shaded at half resolution each way and "
                  "brought up by a depth- and normal-aware (joint bilateral) upsampling; the colour map, specular, "
                  "perspiration and silhouettes stay at full rate [Kopf et al. 2007] (visibility buffer)"),
    ),
    *_in("physical",
        Technique("specular-physical", False, "the boundary's specular instead of Blinn-Phong: dual Beckmann lobes "
                  "with Smith shadowing and Schlick Fresnel, and split-sum environment reflections [d'Eon 2007, Karis 2013]", ("specular",)),
        Technique("fresnel-diffuse", False, "the diffuse receives only what the boundary transmits, in and out (Fresnel)"),
        Technique("skin-albedo", False, "the colour map as the skin's multiple-scattering albedo: each texel's profile "
                  "length from its albedo and the mean free path (d = l / s(A), Christensen & Burley 2015); off: one "
                  "length for all the skin, the scene's medium's", ("color",), through="pre-integrated"),
        Technique("transmittance", False, "light through thin skin from behind: the thickness behind the light's first "
                  "surface from the shadow map, and the light that scatters through that much skin (a fit to the Monte-Carlo walk "
                  "through slabs); no masks needed [Jimenez et al. 2010]"),
        Technique("shadow-penumbra", False, "shadows through the skin's profile: a wide disc filter and the profile's "
                  "edge response per channel, so red light bleeds millimetres into shadow; the specular's shadow "
                  "stays sharp [NVIDIA FaceWorks, after Penner & Borshukov 2011]"),
        Technique("pre-integrated", False, "pre-integrated skin diffuse: light wraps around curved skin through the skin's "
                  "own diffusion profile, by N.L and curvature [Penner & Borshukov 2011]", ("curvature",), derived=True),
    ),
    *_in("diffusion",
        Technique("separable-sss", False, "separable screen-space subsurface scattering: the diffuse light blurred on "
                  "screen by two 1D passes with a kernel from the skin's profile in millimetres, depth-aware at "
                  "silhouettes, the specular added after [Jimenez et al. 2015]"),
        Technique("post-scatter", False, "with separable-sss: the colour map applied after the blur only (HDRP's "
                  "post-scatter texturing: the map's detail stays sharp), instead of half before and half after "
                  "(sqrt(A) in and out, the path tracer's pigment boundary)", through="separable-sss"),
        Technique("sum-of-gaussians", False, "texture-space diffusion by the skin's profile as a sum of six Gaussians, "
                  "each a separable blur of the last, stretch-corrected, weighted per channel, instead of the paper's "
                  "single spatially varying blur (texture-space pipeline) [d'Eon, Luebke & Enderton 2007]"),
    ),
    *_in("expression",
        Technique("wrinkles", True, "expression wrinkles: a wrinkle normal map blended over the detail normals by "
                  "region masks times the weights of the expressions that fold them, along Langer's lines, §2 "
                  "[Jimenez et al. 2011]", ("wrinkles", "wrinkle-mask"), moving=True),
        Technique("blood-flow", True, "the haemoglobin an expression moves: the colour map (the physical look's "
                  "albedo) flushes or blanches by region masks times the expression weights [Jimenez et al. 2010]",
                  ("blood-mask",), moving=True),
    ),
)

LAYERS: tuple[Layer, ...] = (
    Layer("final", "the full shaded image"),
    Layer("diffuse", "diffuse light on the colour map: lights through the ramp, environment, occlusion, shadows"),
    Layer("diffuse-blurred", "the diffuse light after the separable SSS passes (with separable-sss off: as diffuse)"),
    Layer("specular", "oily Blinn-Phong specular and cube-map reflections"),
    Layer("perspiration", "the sweat beads' specular alone"),
    Layer("sss", "the Eq. 2 subsurface colour added to the skin"),
    Layer("translucency", "light through ears and nose: the Eq. 3-4 glow, and the transmittance"),
    Layer("rim", "the rim light"),
    Layer("ao", "the ambient-occlusion factor (data)", data=True),
    Layer("shadow", "the shadow-map visibility of the key light as the diffuse sees it, per channel (data; "
                    "with shadow-penumbra, red reaches furthest into the shadow; with half-rate-diffuse, the "
                    "specular's sharp shadow, upsampled: the diffuse's is inside its light)", data=True),
    Layer("normals", "the shading normal in world space, encoded n*0.5+0.5 (data)", data=True),
    Layer("distance", "the distance from the eye to the surface, metres; 0 where nothing is (data)", data=True),
    Layer("uv", "the texture coordinate, u and v in red and green (data; at a silhouette a pixel whose centre "
                "falls just off its triangle extrapolates a little past the mesh's range)", data=True),
    Layer("albedo", "the diffuse reflectance the look shades with, linear: the colour map as the shader reads it "
                    "(data; a face dataset's intrinsic albedo)", data=True),
    Layer("texture-space-irradiance", "§6: the diffuse light in UV space before the blur (skin turned away from the eye unlit)",
          texture_space=True),
    Layer("texture-space-blurred", "§6: the same after the spatially varying blur", texture_space=True),
    Layer("sss-mask", "§6: the blur mask in UV space, from sssFactor and translucency (data)", data=True,
          texture_space=True),
)
PIPELINES = ("single-pass", "texture-space")
LAYER_NAMES = tuple(layer.name for layer in LAYERS)


@dataclass(frozen=True)
class Preset:
    """A light situation: a light rig (named in scene.lights.LIGHT_RIGS) and the values that suit it."""

    name: str
    rig: str
    doc: str
    values: dict


PRESETS: tuple[Preset, ...] = (
    Preset("three-point", "three-point", "indoor key, fill and back light [Birn 2000]; saturated transitions, soft shadows",
           {"ramp_outdoor": 0.0, "env_diffuse_intensity": 0.35}),
    Preset("outdoor", "outdoor", "light from all directions: environment-dominated, softer gradient, weaker shadows",
           {"ramp_outdoor": 1.0, "env_diffuse_intensity": 1.1, "shadow_strength": 0.6, "rim_intensity": 0.1}),
    Preset("front", "front", "one light from the camera and nothing from behind",
           {"env_diffuse_intensity": 0.25, "translucency_env": 0.0}),
    Preset("backlit", "backlit", "one light behind the head, facing the camera: ears and nose glow",
           {"env_diffuse_intensity": 0.2, "rim_intensity": 0.3}),
)
PRESET_NAMES = tuple(p.name for p in PRESETS)


@dataclass(frozen=True)
class Shading:
    """A look: which techniques a way of shading skin switches on and off (the rest keep their state), and
    the values it sets (the rest keep theirs)."""

    name: str
    doc: str
    techniques: dict
    values: dict = field(default_factory=dict)


# The paper's additive terms (the ramp, Campin's SSS, rim light, Eq. 1's colour and Eq. 3-4) add light a
# path tracer does not see (docs/accuracy.md); the physical look swaps them for the skin's own optics.
PAPER_TERMS = ("ramp", "backscatter", "sss", "translucency", "rim", "specular", "env-specular", "oren-nayar")
# shadow-penumbra is not among them: on the real head at 1280x720 its 8-tap disc
# costs the physical pass 1.31x the paper's where the look without it costs 1.16-1.17x
# (docs/measurements/bench.json, "penumbra"; tests/test_docs.py checks these numbers against it), and at
# the references' sizes a millimetre of bleed is not measurable (it moves rel. RMSE* by under 0.004):
# docs/accuracy.md
# The paper art-directs the environment's diffuse light (dimmer, flatter, less saturated); the physical look
# takes the light as it is, so a uniform white environment on a white skin returns white (a white furnace)
PHYSICAL_ENVIRONMENT = {"env_diffuse_intensity": 1.0, "env_contrast": 1.0, "env_saturation": 1.0}
PHYSICAL_TERMS = ("specular-physical", "fresnel-diffuse", "pre-integrated", "transmittance", "skin-albedo")
SHADINGS: tuple[Shading, ...] = (
    Shading("paper", "the paper's look (the default): every technique of §2-§5 at its default",
            {t.name: t.default for t in TECHNIQUES if t.name in PAPER_TERMS + PHYSICAL_TERMS}),
    Shading("physical", "the skin's own optics: the colour map as the skin's albedo, the boundary's Fresnel specular "
                        "over the diffuse it leaves; the paper's additive terms off; the environment as given",
            {**{name: False for name in PAPER_TERMS}, **{name: True for name in PHYSICAL_TERMS}},
            PHYSICAL_ENVIRONMENT),
)
SHADING_NAMES = tuple(s.name for s in SHADINGS)


def shading(name: str) -> Shading:
    for s in SHADINGS:
        if s.name == name:
            return s
    raise ParamError(f"unknown shading '{name}'{_suggest(name, SHADING_NAMES)}; known: {', '.join(SHADING_NAMES)}")

PARAMETERS_BY_NAME = MappingProxyType({p.name: p for p in PARAMETERS})
TECHNIQUES_BY_NAME = MappingProxyType({t.name: t for t in TECHNIQUES})


def _suggest(name: str, known) -> str:
    import difflib

    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def parameter(name: str) -> Parameter:
    try:
        return PARAMETERS_BY_NAME[name]
    except KeyError:
        raise ParamError(f"unknown parameter '{name}'{_suggest(name, PARAMETERS_BY_NAME)}; `dermis info` lists them") from None


def technique(name: str) -> Technique:
    try:
        return TECHNIQUES_BY_NAME[name]
    except KeyError:
        known = ", ".join(TECHNIQUES_BY_NAME)
        raise ParamError(f"unknown technique '{name}'{_suggest(name, TECHNIQUES_BY_NAME)}; known: {known}") from None


def preset(name: str) -> Preset:
    for p in PRESETS:
        if p.name == name:
            return p
    raise ParamError(f"unknown preset '{name}'{_suggest(name, PRESET_NAMES)}; known: {', '.join(PRESET_NAMES)}")


def layer(name: str) -> Layer:
    check_layer(name)
    return LAYERS[LAYER_NAMES.index(name)]


def check_layer(name: str) -> str:
    if name not in LAYER_NAMES:
        raise ParamError(f"unknown layer '{name}'{_suggest(name, LAYER_NAMES)}; known: {', '.join(LAYER_NAMES)}")
    return name


def _number(name: str, value) -> float:
    """One number of parameter ``name``: a real number, or text that reads as one (``--set``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ParamError(f"parameter '{name}' needs a number, got {short_repr(value)}")
    try:
        return float(value)
    except (ValueError, OverflowError):  # text that is no number; an integer too large for a float
        raise ParamError(f"parameter '{name}' needs a number, got {short_repr(value)}") from None


def validate(name: str, value) -> float | tuple[float, float, float]:
    """Check one value against its parameter's kind and range; return it normalised."""
    p = parameter(name)
    if p.per_channel:
        if isinstance(value, (list, tuple)):
            if len(value) != 3:
                raise ParamError(f"parameter '{name}' is {'a colour' if p.kind == 'color' else 'per channel'}: "
                                 "give three numbers r,g,b")
            values = tuple(_number(name, c) for c in value)
        else:
            values = (_number(name, value),) * 3
    else:
        values = (_number(name, value),)
    for v in values:
        if not math.isfinite(v) or not (p.min <= v <= p.max):
            units = f" {p.units}" if p.units else ""
            shown = f"{v:g}" if not math.isfinite(v) or float(f"{v:g}") == v else repr(v)  # 1 + 1e-9 is not "1"
            raise ParamError(f"parameter '{name}' = {shown} is out of range [{p.min:g}, {p.max:g}]{units}")
    return values if p.per_channel else values[0]


def parse_assignment(text: str) -> tuple[str, float | tuple[float, float, float]]:
    """Parse ``name=value`` (a colour as ``name=r,g,b``) from the command line."""
    if "=" not in text:
        raise ParamError(f"--set '{text}': write it as NAME=VALUE, for example specular_power=60")
    name, raw = (s.strip() for s in text.split("=", 1))
    p = parameter(name)
    value = raw.split(",") if p.per_channel else raw
    return name, validate(name, value)


class Params:
    """A full set of validated parameter values and technique switches.

    Mutable on purpose: a viewer slider or a script changes one value and renders
    again; the renderer re-uploads the uniform block and keeps everything else.
    """

    def __init__(self, values: dict | None = None, techniques: dict[str, bool] | None = None):
        self._values = {p.name: p.default for p in PARAMETERS}
        self._techniques = {t.name: t.default for t in TECHNIQUES}
        self._before_shading: dict = {}  # the values the last shading replaced, given back by the next one
        for name, value in (values or {}).items():
            self[name] = value
        for name, on in (techniques or {}).items():
            self.set_technique(name, on)

    def __getitem__(self, name: str):
        parameter(name)
        return self._values[name]

    def __setitem__(self, name: str, value) -> None:
        self._values[name] = validate(name, value)

    def values(self) -> dict:
        return dict(self._values)

    def set_technique(self, name: str, on: bool) -> None:
        technique(name)
        if not isinstance(on, (bool, int)) or isinstance(on, int) and on not in (0, 1):
            raise ParamError(f"technique '{name}' must be true or false, got {short_repr(on)}")
        self._techniques[name] = bool(on)

    def enabled(self, name: str) -> bool:
        technique(name)
        return self._techniques[name]

    def techniques(self) -> dict[str, bool]:
        return dict(self._techniques)

    def apply_shading(self, name: str) -> None:
        """Switch the techniques of a look (params.SHADINGS) on and off and set its values. The values the
        previous shading set go back to what they were before it (a look switched back and forth in the
        viewer keeps the preset's and the user's values)."""
        look = shading(name)
        for technique_name, on in look.techniques.items():
            self.set_technique(technique_name, on)
        for key, value in self._before_shading.items():
            self[key] = value
        self._before_shading = {key: self[key] for key in look.values}
        for key, value in look.values.items():
            self[key] = value

    def apply_preset(self, name: str) -> None:
        for key, value in preset(name).values.items():
            self[key] = value

    def copy(self) -> "Params":
        twin = Params(self._values, self._techniques)
        twin._before_shading = dict(self._before_shading)
        return twin

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._values.items() if v != PARAMETERS_BY_NAME[k].default}
        return f"Params({changed}, techniques={self._techniques})"
