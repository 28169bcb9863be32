"""The comparison modes: which techniques each measured mode of `dermis compare` switches on (a table
of its own so `dermis info` lists them without loading the harness)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import DermisError
from ..params import SHADINGS, TECHNIQUES, Params


@dataclass(frozen=True)
class Mode:
    name: str
    doc: str
    techniques: dict  # technique -> on; the rest as in ``base``
    base: str = "off"  # "off": every technique off first; "defaults": the scene's own switches
    pipeline: str = "single-pass"

    def params(self, scene_params: Params) -> Params:
        params = scene_params.copy()
        if self.base == "off":
            for t in TECHNIQUES:
                params.set_technique(t.name, False)
        for name, on in self.techniques.items():
            params.set_technique(name, on)
        return params


MODES: tuple[Mode, ...] = (
    Mode("lambert", "plain Lambert: every technique off", {}),
    Mode("lambert+shadows", "Lambert with shadow maps", {"shadows": True}),
    Mode("lambert+sss", "Lambert with Campin's subsurface approximation (Eq. 2) alone", {"sss": True}),
    Mode("lambert+translucency", "Lambert with ear and nose translucency (Eq. 3-4) alone", {"translucency": True}),
    Mode("lambert+backscatter", "Lambert with backscattering (Eq. 1) alone", {"backscatter": True}),
    Mode("single-pass", "the paper's single pass: every default technique", {}, base="defaults"),
    Mode("texture-space", "the defaults, lit and blurred in texture space (section 6)", {}, base="defaults",
         pipeline="texture-space"),
    # the skin's own optics (params.SHADINGS["physical"]), term by term on Lambert with shadows, then whole
    Mode("lambert+fresnel-specular", "Lambert, shadows, the boundary's Beckmann/Smith specular and its Fresnel "
         "transmittance", {"shadows": True, "specular-physical": True, "fresnel-diffuse": True}),
    Mode("pre-integrated", "that, with the pre-integrated skin diffuse from the profile",
         {"shadows": True, "specular-physical": True, "fresnel-diffuse": True, "pre-integrated": True}),
    Mode("pre-integrated+penumbra", "that, with the shadows scattered through the profile (a wide disc filter and "
         "the profile's edge response)", {"shadows": True, "specular-physical": True, "fresnel-diffuse": True,
                                          "pre-integrated": True, "shadow-penumbra": True}),
    Mode("pre-integrated+transmittance", "that, with transmittance through thin skin from the shadow maps",
         {"shadows": True, "specular-physical": True, "fresnel-diffuse": True, "pre-integrated": True,
          "transmittance": True}),
    # diffusion passes on the same profile: the physical look with the pre-integrated diffuse swapped for them
    Mode("separable-sss", "the physical look with the diffuse blurred on screen by the separable SSS passes "
         "instead of pre-integrated [Jimenez et al. 2015]",
         {**next(shading.techniques for shading in SHADINGS if shading.name == "physical"),
          "pre-integrated": False, "separable-sss": True}, base="defaults"),
    Mode("texture-space-gaussians", "the physical look lit in texture space and diffused there by the profile as "
         "a sum of six Gaussians instead of pre-integrated [d'Eon et al. 2007]",
         {**next(shading.techniques for shading in SHADINGS if shading.name == "physical"),
          "pre-integrated": False, "sum-of-gaussians": True}, base="defaults", pipeline="texture-space"),
    Mode("physical", "the physical look whole (--shading physical): the defaults with the paper's additive terms off",
         next(shading.techniques for shading in SHADINGS if shading.name == "physical"), base="defaults"),
)
MODE_NAMES = tuple(m.name for m in MODES)


def modes_by_name(names) -> list[Mode]:
    if not names:
        return list(MODES)
    wanted = [n.strip() for entry in names for n in str(entry).split(",") if n.strip()]
    out = []
    for name in wanted:
        if name not in MODE_NAMES:
            raise DermisError(f"unknown mode '{name}'; known: {', '.join(MODE_NAMES)}")
        out.append(MODES[MODE_NAMES.index(name)])
    return out
