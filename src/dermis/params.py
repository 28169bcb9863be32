"""The one table of everything a user can tune: parameters, techniques, layers.

Every other place derives from here: the GLSL uniform block (render.uniforms),
``--set`` and ``--enable/--disable`` (cli), scene files' ``[params]``,
``dermis info --json`` and the docs table. Nothing of dermis is imported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType


class ParamError(ValueError):
    """A bad parameter name or value; the message names the parameter."""


@dataclass(frozen=True)
class Parameter:
    name: str  # snake_case; also the GLSL uniform name, prefixed ``u_``
    default: float | tuple[float, float, float]
    min: float
    max: float
    units: str
    doc: str
    kind: str = "float"  # "float" or "color" (linear RGB, each channel in [min, max])

    @property
    def glsl_type(self) -> str:
        return "vec3" if self.kind == "color" else "float"


@dataclass(frozen=True)
class Technique:
    name: str  # kebab-case public name; GLSL define is TECH_<NAME>
    default: bool
    doc: str

    @property
    def define(self) -> str:
        return "TECH_" + self.name.upper().replace("-", "_")


@dataclass(frozen=True)
class Layer:
    name: str
    doc: str

    @property
    def index(self) -> int:
        return LAYER_NAMES.index(self.name)


PARAMETERS: tuple[Parameter, ...] = (
    Parameter("exposure", 0.0, -10.0, 10.0, "EV", "camera exposure in stops; the image is scaled by 2^exposure"),
    Parameter("background", (0.02, 0.021, 0.024), 0.0, 1.0, "", "linear colour behind the head", kind="color"),
    Parameter("ambient", 0.04, 0.0, 2.0, "", "flat ambient light, a fraction of the colour map, before environment light exists"),
    Parameter("normal_strength", 1.0, 0.0, 4.0, "", "scale of the tangent-space normal map's x/y tilt, paper §2"),
    Parameter("specular_intensity", 0.25, 0.0, 4.0, "", "Blinn-Phong specular scale, paper §3.2/§4"),
    Parameter("specular_power", 40.0, 1.0, 512.0, "", "Blinn-Phong exponent (shininess), paper §3.2"),
)

TECHNIQUES: tuple[Technique, ...] = (
    Technique("normal-map", True, "tangent-space detail normal map, paper §2"),
    Technique("specular", True, "Blinn-Phong specular highlight, paper §3.2"),
)

LAYERS: tuple[Layer, ...] = (
    Layer("final", "the full shaded image"),
    Layer("normals", "the shading normal in world space, encoded n*0.5+0.5"),
)
LAYER_NAMES = tuple(layer.name for layer in LAYERS)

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


def check_layer(name: str) -> str:
    if name not in LAYER_NAMES:
        raise ParamError(f"unknown layer '{name}'{_suggest(name, LAYER_NAMES)}; known: {', '.join(LAYER_NAMES)}")
    return name


def validate(name: str, value) -> float | tuple[float, float, float]:
    """Check one value against its parameter's kind and range; return it normalised."""
    p = parameter(name)
    if p.kind == "color":
        try:
            rgb = tuple(float(c) for c in value)
        except TypeError:
            rgb = (float(value),) * 3
        if len(rgb) != 3:
            raise ParamError(f"parameter '{name}' is a colour: give three numbers r,g,b")
        values = rgb
    else:
        try:
            values = (float(value),)
        except (TypeError, ValueError):
            raise ParamError(f"parameter '{name}' needs a number, got {value!r}") from None
    for v in values:
        if not math.isfinite(v) or not (p.min <= v <= p.max):
            units = f" {p.units}" if p.units else ""
            raise ParamError(f"parameter '{name}' = {v:g} is out of range [{p.min:g}, {p.max:g}]{units}")
    return values if p.kind == "color" else values[0]


def parse_assignment(text: str) -> tuple[str, float | tuple[float, float, float]]:
    """Parse ``name=value`` (a colour as ``name=r,g,b``) from the command line."""
    if "=" not in text:
        raise ParamError(f"--set '{text}': write it as NAME=VALUE, for example specular_power=60")
    name, raw = (s.strip() for s in text.split("=", 1))
    p = parameter(name)
    value = raw.split(",") if p.kind == "color" else raw
    return name, validate(name, value)


class Params:
    """A full set of validated parameter values and technique switches.

    Mutable on purpose: a viewer slider or a script changes one value and renders
    again; the renderer re-uploads the uniform block and keeps everything else.
    """

    def __init__(self, values: dict | None = None, techniques: dict[str, bool] | None = None):
        self._values = {p.name: p.default for p in PARAMETERS}
        self._techniques = {t.name: t.default for t in TECHNIQUES}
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
        self._techniques[name] = bool(on)

    def enabled(self, name: str) -> bool:
        technique(name)
        return self._techniques[name]

    def techniques(self) -> dict[str, bool]:
        return dict(self._techniques)

    def copy(self) -> "Params":
        return Params(self._values, self._techniques)

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._values.items() if v != PARAMETERS_BY_NAME[k].default}
        return f"Params({changed}, techniques={self._techniques})"
