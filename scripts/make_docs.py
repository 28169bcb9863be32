"""Regenerate docs/techniques.md and the README/docs pictures from the one parameter table.

    python scripts/make_docs.py            # needs ../shared for the real-head picture (skipped without)

Every table row comes from dermis.params; every picture is rendered by dermis itself.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dermis.images import write_png
from dermis.params import LAYERS, PARAMETERS, PRESETS, TECHNIQUES
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
IMAGES = DOCS / "images"
LPS_SCENE = ROOT / "examples" / "lee-perry-smith.toml"

# Which section, equation and parameters each technique has (parameters by name prefix/explicit list).
TECHNIQUE_DOCS = {
    "normal-map": ("§2, §4", "n = normalize(T n_ts.x + B n_ts.y + N n_ts.z), B = w cross(N, T) (MikkTSpace); tilt scaled by "
                   "normal_strength x mix(detail_shadow, 1, luminance), and by detail_highlight for the specular normal",
                   ["normal_strength", "detail_shadow", "detail_highlight"], "normals"),
    "bump": ("§2", "n_bump = normalize(-dh/du k, -dh/dv k, 1) by central differences of the height map, merged with the "
             "detail normal by reoriented normal mapping [Barré-Brisebois & Hill 2012]", ["bump_strength"], "normals"),
    "parallax": ("§2", "uv' = uv + V_ts.xy (h - 0.5) s, offset limiting: no division by V_ts.z [Welsh 2004]",
                 ["parallax_scale"], "final"),
    "ramp": ("§3.2", "diffuse = E ramp(0.5 + 0.5 N.L) / pi, a colour gradient per light situation (indoor, outdoor)",
             ["ramp_strength", "ramp_outdoor"], "diffuse"),
    "backscatter": ("§3.2, Eq. 1", "normal = luminance originalNormal + (1 - luminance) blurredNormal; the same for the "
                    "saturated colour map", ["backscatter_strength"], "diffuse"),
    "oren-nayar": ("§3.2", "f = N.L (A + B max(0, cos(phi_i - phi_r)) sin(alpha) tan(beta)), A = 1 - 0.5 s2/(s2 + 0.33), "
                   "B = 0.45 s2/(s2 + 0.09) [Oren & Nayar 1994]", ["oren_nayar_sigma"], "diffuse"),
    "env-diffuse": ("§3.2", "E = irradianceCube(N) with contrast and saturation around its mean [Dietrich 2002]",
                    ["env_diffuse_intensity", "env_contrast", "env_saturation", "ambient"], "diffuse"),
    "ao": ("§3.3", "indirect light x mix(1, ao, ao_strength)", ["ao_strength"], "ao"),
    "shadows": ("§3.3", "visibility = PCF(shadowMap, p + N_geom bias texel (0.5 + 1 - N.L)) per shadowing light",
                ["shadow_strength", "shadow_bias", "shadow_softness"], "shadow"),
    "specular": ("§4", "tint oiliness (n + 8)/(8 pi) (N.H)^n N.L E", ["specular_intensity", "specular_power", "specular_tint"],
                 "specular"),
    "perspiration": ("§4", "beads = saturate((noise - (1 - sweat)) contrast); beads (n' + 8)/(8 pi) (N.H)^n' N.L E, plus a "
                     "sharp reflection", ["sweat", "sweat_contrast", "sweat_power", "sweat_intensity"], "perspiration"),
    "env-specular": ("§4", "oiliness x grey(reflectionCube(R, blur)) with lowered contrast (a flat spectrum)",
                     ["env_specular_intensity", "env_specular_contrast", "env_specular_blur"], "specular"),
    "sss": ("§5.1, Eq. 2", "facingRatio = 1 - N.V; sssFactor = (facingRatio luminance - softnessMin) / (softnessMax - "
            "softnessMin); added colour = mix(colourRamp(f), bwRamp(f) sssMap, sss_use_map)",
            ["softness_min", "softness_max", "sss_intensity", "sss_use_map"], "sss"),
    "translucency": ("§5.2, Eq. 3, 4", "translucencyMap = (1 - |o.V|) earMap + |o.V| noseMap; translucency = -min(0, V.L) "
                     "translucencyMap, times the SSS colour map; environment by the -V lookup",
                     ["translucency_intensity", "translucency_env"], "translucency"),
    "rim": ("§5.3", "rim = rimColour facingRatio^p", ["rim_intensity", "rim_power", "rim_color"], "rim"),
    "post-blur": ("§6", "a separable gaussian of the screen image with sigma = radius/2 x the first pass's translucency "
                  "factor (Eq. 4), carried in a second target", ["post_blur_radius"], "translucency"),
    # the physical look (--shading physical), beyond the paper
    "specular-physical": ("physical", "f = rho_s D(h) F(V.H) / |L + V|^2 N.L E, D Beckmann of slope m, F Schlick with F0 "
                          "[Kelemen & Szirmay-Kalos 2001, d'Eon & Luebke 2007]; two lobes at m s0 and m s1 mixed by lobe_mix "
                          "(Unreal's skin); reflections: prefilteredCube(R, mip of 2m) (F0 A + B) by Karis' analytic DFG",
                          ["spec_roughness", "spec_strength", "boundary_f0", "lobe_mix", "lobe_roughness_0",
                           "lobe_roughness_1"], "specular"),
    "fresnel-diffuse": ("physical", "direct diffuse x (1 - F(N.L)) (1 - F(N.V)); indirect x (1 - (F0 + (1 - F0)/21)) "
                        "(1 - F(N.V)), F Schlick's", ["boundary_f0"], "diffuse"),
    "pre-integrated": ("physical", "D(theta, rho) = int cos+(theta + x) R(2 rho sin(x/2)) dx / int R(2 rho sin(x/2)) dx "
                       "replaces max(N.L, 0), by the blurred normal's N.L and the curvature 1/rho = |dN| / |dP| "
                       "[Penner & Borshukov 2011]; R the skin's profile (dermis.optics)", ["curvature_scale"], "diffuse"),
    "shadow-penumbra": ("physical", "s = the lit fraction of a disc of radius rho (8 taps, receiver-plane bias); x = rho "
                        "S^-1(s), S(x) = 1/2 + (asin x + x sqrt(1 - x^2)) / pi; diffuse visibility per channel = "
                        "(E(x) - E(-rho)) / (E(rho) - E(-rho)), E the profile's response to a straight shadow edge "
                        "(dermis.optics.shadow_penumbra) [FaceWorks' penumbra table]; specular: saturate(1/2 + x / texel)",
                        ["penumbra_mm"], "shadow"),
    "separable-sss": ("diffusion", "D'(p) = sum_i k_i D(p + o_i / mm_per_px(p) dir), x then y; k = the profile's line-spread "
                      "function binned at o_i = reach t|t| (t even in [-1, 1]), so a straight edge gets the profile's edge "
                      "response; a tap's light is replaced by the centre's as |dz| passes |o_i| (follow the surface); "
                      "the light is blurred over sqrt(albedo) and multiplied by it after [Jimenez et al. 2015, d'Eon 2007]",
                      ["sss_samples"], "diffuse-blurred"),
    "sum-of-gaussians": ("diffusion", "L_1 = irradiance, L_i = G(v_i - v_(i-1)) * L_(i-1) (separable, in mm through the stretch "
                         "map), diffuse = sum_i w_i L_i per channel; v_i, w_i fitted to the skin's Monte-Carlo profile "
                         "(dermis.optics.gaussians) [d'Eon, Luebke & Enderton 2007]", [], "final"),
    "fxaa": ("speed", "luma l = sqrt(Y); dir = (-(l_nw + l_ne - l_sw - l_se), l_nw + l_sw - l_ne - l_se), scaled to at most 8 "
             "texels; two taps along dir, or four where their luma stays in the 3x3 range [Lottes 2009]", [], "final"),
    "half-rate-diffuse": ("speed", "half-rate pass: L_d(q), vis_i(q), N_geom(q), d(q) at the 2x2 block centres q; full rate: "
                          "L_d(p) = sum_k w_k L_d(q_k) / sum_k w_k, w_k = bilinear_k exp(-((d_k - d_p) / tau)^2) "
                          "max(N_k . N_p, 0)^8, tau = 0.004 d_p + 2 (|dd/dx| + |dd/dy|); the most alike sample where "
                          "sum w < 1e-4 [Kopf et al. 2007]", [], "diffuse"),
    "skin-albedo": ("physical", "albedo = Rd min(colourMap s, 1): Rd the skin's total diffuse reflectance from its coefficients "
                    "(the transport equation, dermis.optics), s = 1 / the colour map's 99th percentile per channel "
                    "(the pigment modulation the path tracer filters by)", [], "diffuse"),
    "transmittance": ("physical", "s = |p_in - firstSurface(shadowMap)| in mm; T(s) = e^(-s/d)/4 + 3 e^(-s/(3d))/4 (Burley's "
                      "profile integrated over the exit plane); light = E T(s) saturate(0.3 - N.L) albedo / pi "
                      "[Jimenez et al. 2010]", ["transmittance_intensity"], "translucency"),
}


def fmt(value) -> str:
    return ", ".join(f"{v:g}" for v in value) if isinstance(value, tuple) else f"{value:g}"


def parameter_rows(names) -> list[str]:
    by_name = {p.name: p for p in PARAMETERS}
    return [f"| `{n}` | {fmt(by_name[n].default)} | {by_name[n].min:g} to {by_name[n].max:g} | {by_name[n].units} | "
            f"{by_name[n].doc} |" for n in names]


def render_pictures(ctx=None) -> None:
    (IMAGES / "layers").mkdir(parents=True, exist_ok=True)
    scene = load_scene()
    with Renderer(scene, size=(480, 480)) as renderer:
        write_png(IMAGES / "default-head.png", renderer.render()[..., :3])  # what `dermis render` gives
        sweaty = scene.params.copy()
        sweaty["sweat"] = 0.7  # so the perspiration layer has beads to show
        for layer in LAYERS:
            if not layer.texture_space:
                write_png(IMAGES / "layers" / f"{layer.name}.png",
                          renderer.render(sweaty, layer=layer.name, size=(320, 320))[..., :3])
        # per technique: the final image without it, with it, and its layer
        (IMAGES / "techniques").mkdir(exist_ok=True)
        for t in TECHNIQUES:
            on, off = sweaty.copy(), sweaty.copy()
            on.set_technique(t.name, True)
            off.set_technique(t.name, False)
            # the sum of Gaussians replaces the texture-space pipeline's blur: shown there, on and off
            pipeline = "texture-space" if t.name == "sum-of-gaussians" else "single-pass"
            tiles = [renderer.render(p, size=(240, 240), pipeline=pipeline)[..., :3] for p in (off, on)]
            tiles.append(renderer.render(on, layer=TECHNIQUE_DOCS[t.name][3], size=(240, 240), pipeline=pipeline)[..., :3])
            write_png(IMAGES / "techniques" / f"{t.name}.png", np.concatenate(tiles, axis=1))
    with Renderer(load_scene(), size=(320, 320)) as renderer:
        for layer, name in (("texture-space-irradiance", "ts-irradiance"), ("texture-space-blurred", "ts-blurred"),
                            ("sss-mask", "ts-mask")):
            write_png(IMAGES / f"{name}.png", renderer.render(layer=layer, pipeline="texture-space", ts_size=512)[..., :3])
    render_looks()
    render_viewer_pictures()
    for preset in PRESETS:
        with Renderer(load_scene(preset=preset.name), size=(240, 240)) as renderer:
            write_png(IMAGES / f"preset-{preset.name}.png", renderer.render()[..., :3])
    if LPS_SCENE.exists():
        try:
            with Renderer(load_scene(LPS_SCENE), size=(480, 480)) as renderer:
                write_png(IMAGES / "lee-perry-smith.png", renderer.render()[..., :3])
            render_baked_real_head()
        except Exception as exc:  # the scan lives outside the project
            print(f"skipped the real head: {exc}")


def render_looks() -> None:
    """README: the paper's look beside the physical one under back light, on both heads (no masks baked)."""
    tiles = []
    sources = [None] + ([LPS_SCENE] if LPS_SCENE.exists() else [])
    for source in sources:
        for shading in ("paper", "physical"):
            with Renderer(load_scene(source, preset="backlit", shading=shading), size=(320, 320)) as renderer:
                tiles.append(renderer.render()[..., :3])
    write_png(IMAGES / "looks-backlit.png", np.concatenate(tiles, axis=1))


def render_viewer_pictures() -> None:
    """README: the viewer on the scan, and its compare mode (paper against physical under back light; the
    default head's path-traced reference beside its real-time image), each with the panel, 1280x720."""
    from dermis.viewer.app import Viewer, open_window
    from dermis.viewer.compare_view import reference_side

    source = LPS_SCENE if LPS_SCENE.exists() else None
    shots = (("viewer.png", load_scene(source), None, None),
             ("viewer-compare.png", load_scene(source, preset="backlit"), None, ("look", "split")),
             ("viewer-reference.png", None, "head-back", ("reference", "side by side")))
    for name, scene, canonical, compare in shots:
        reference = reference_side(canonical) if canonical else None
        with Viewer(open_window((1280, 720), headless=True), reference.scene if reference else scene,
                    reference=reference) as viewer:
            viewer.frame()
            if canonical:
                viewer.apply_shading("physical")  # the skin's own optics beside the path tracer
            if compare is not None:
                viewer.set_compare(compare[0], layout=compare[1], shading="physical")
            viewer.frame()
            viewer.frame()
            write_png(IMAGES / name, viewer.window_pixels()[..., :3])


def render_baked_real_head() -> None:
    """README: `dermis bake scene` on the scan, lit from behind (cached after the first run)."""
    import tempfile

    from dermis.bake.scene_bake import bake_scene
    from dermis.scene.maps import load_map

    lps = ROOT.parent / "shared" / "assets" / "lee-perry-smith"
    maps = {"color": load_map("color", lps / "Map-COL.jpg"),
            "normal": load_map("normal", lps / "Infinite-Level_02_Tangent_SmoothUV.jpg"),
            "specular": load_map("specular", lps / "Map-SPEC.jpg", "srgb")}
    with tempfile.TemporaryDirectory() as folder:
        baked = bake_scene(lps / "LeePerrySmith.glb", Path(folder), maps, uv_origin="bottom-left",
                           units_per_meter=19.861, size=1024, rays=64)
        tiles = []
        for view in ("front", "left"):
            with Renderer(load_scene(baked.scene_file, preset="backlit", view=view), size=(400, 400)) as renderer:
                tiles.append(renderer.render()[..., :3])
        write_png(IMAGES / "lee-perry-smith-backlit.png", np.concatenate(tiles, axis=1))


TS_PICTURES = {"texture-space-irradiance": "ts-irradiance", "texture-space-blurred": "ts-blurred", "sss-mask": "ts-mask"}


def layer_picture(name: str) -> str:
    return f"images/{TS_PICTURES[name]}.png" if name in TS_PICTURES else f"images/layers/{name}.png"


def techniques_markdown() -> str:
    out = ["# Techniques", "",
           "Generated by `scripts/make_docs.py` from `src/dermis/params.py`; pictures are the layer of each technique on "
           "the default head (`dermis render --layer NAME`, with `--set sweat=0.7`). Switch with `--enable`/`--disable NAME`, tune with "
           "`--set name=value`.", ""]
    for t in TECHNIQUES:
        section, equation, names, layer = TECHNIQUE_DOCS[t.name]
        out += [f"## `{t.name}` ({section})", "", t.doc + ".", "", f"On by default: {'yes' if t.default else 'no'}. "
                f"Maps: {', '.join(f'`{m}`' for m in t.maps) or 'none'}.", "", f"    {equation}", "",
                "| parameter | default | range | units | meaning |", "| --- | --- | --- | --- | --- |",
                *parameter_rows(names), "", f"Without it, with it, and the `{layer}` layer:", "",
                f"![{t.name}](images/techniques/{t.name}.png)", ""]
    out += ["## Layers", "", "| layer | what it shows |", "| --- | --- |",
            *[f"| `{layer.name}` | {layer.doc} |" for layer in LAYERS], "",
            "## Presets", "", "| preset | light situation | values it sets |", "| --- | --- | --- |",
            *[f"| `{p.name}` ![{p.name}](images/preset-{p.name}.png) | {p.doc} | "
              f"{', '.join(f'{k}={fmt(v)}' for k, v in p.values.items())} |" for p in PRESETS], "",
            "## The texture-space pipeline (§6)", "",
            "`--pipeline texture-space` lights the diffuse term in UV space at `--ts-size` (automatic from the head's "
            "size on screen), dilates it across UV island borders by continuing the light (no seams), blurs it with a "
            "separable gaussian whose radius is `ts_blur_mm` millimetres on the skin scaled by the mask (sssFactor and "
            "translucency), turned into texels by a stretch map, and shades the final image from it, adding the "
            "specular terms. Skin turned well away from the eye is not lit (it shows black in these layers): it cannot "
            "be seen, and the blur's reach past the silhouette is kept.", "",
            "| stage | layer |", "| --- | --- |",
            "| the UV-space light before the blur | `texture-space-irradiance` ![](images/ts-irradiance.png) |",
            "| after the blur | `texture-space-blurred` ![](images/ts-blurred.png) |",
            "| the blur mask | `sss-mask` ![](images/ts-mask.png) |", "",
            *parameter_rows(["ts_blur_mm", "ts_blur_min"]), "",
            "## Every parameter", "", "| parameter | default | range | units | meaning |", "| --- | --- | --- | --- | --- |",
            *parameter_rows([p.name for p in PARAMETERS]), ""]
    return "\n".join(out)


if __name__ == "__main__":
    missing = {t.name for t in TECHNIQUES} - set(TECHNIQUE_DOCS)
    assert not missing, f"document these techniques: {missing}"
    render_pictures()
    (DOCS / "techniques.md").write_text(techniques_markdown())
    print(f"wrote {DOCS / 'techniques.md'} and pictures in {IMAGES}")
