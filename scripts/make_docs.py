"""Regenerate the docs: docs/techniques.md and the README/docs pictures from the one parameter table, and every
number the docs quote about accuracy and cost from the stored measurements.

    python scripts/make_docs.py            # everything (needs ../shared for the real-head pictures; skipped without)
    python scripts/make_docs.py --numbers  # only the measured numbers: seconds, no rendering
    python scripts/make_docs.py --check    # exit 1 if a doc is not what the measurements generate

Every table row comes from dermis.params; every picture is rendered by dermis itself. docs/accuracy.md,
docs/performance.md and the README's "Accuracy against a path tracer" and "Speed" sections are generated
from their templates in docs/templates/ and the measurement files: docs/images/accuracy/results.json
(``scripts/make_references.py --report``) and docs/measurements/*.json (each record names, in its
``source``, the command that measured it; the benchmarks write theirs with ``--record``). Edit a template,
or measure again, then run this; tests/test_docs.py fails where a doc and its measurements disagree.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import sys
import textwrap
from pathlib import Path

from dermis.params import LAYERS, PARAMETERS, PRESETS, TECHNIQUES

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
    "specular-physical": ("physical", "f = rho_s D(h) F(V.H) G1(L) G1(V) / (4 N.V) E, D Beckmann of slope m, G1 Smith's (Walter's "
                          "rational fit), F Schlick with F0 [Walter et al. 2007]; two lobes at m s0 and m s1 mixed by lobe_mix "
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
    "skin-albedo": ("physical", "A = colourMap (linear): the skin's multiple-scattering albedo; d = l / s(A), "
                    "s(A) = 1.85 - A + 7 |A - 0.8|^3 per texel and channel [Christensen & Burley 2015, Eq. 5], l the "
                    "mean free path; d drives the pre-integrated diffuse and the transmittance",
                    ["mean_free_path_mm"], "diffuse"),
    "post-scatter": ("diffusion", "exit = A instead of sqrt(A): the light blurred unfiltered, times the whole colour "
                     "map after the blur [Unity HDRP's texturing modes]", [], "diffuse-blurred"),
    "transmittance": ("physical", "s = |p_in - firstSurface(shadowMap)| in mm (the depth read bilinearly); T(s) = P e^(-s/3d) "
                      "(1 - e^(-s/S)), S = k mean(l): the light that scattered on its way through, P and k fitted to "
                      "a Monte-Carlo walk through slabs of skin (optics/transmittance.py); light = E T(s) "
                      "saturate(-N.L) / pi, the far face's cosine (Jimenez et al. 2010 wrap it: saturate(0.3 - N.L))", ["transmittance_intensity"], "translucency"),
    # the face in motion (beyond the paper): shown posed, see TECHNIQUE_POSES
    "wrinkles": ("expression", "a = saturate(wrinkleMask . w) strength, w_r = saturate(sum_e weight_e wrinkles_e,r); "
                 "n = RNM(tilt(n_wrinkle, a), n_detail): the folds the base the fine detail rides on "
                 "[Jimenez et al. 2011]", ["wrinkle_strength"], "normals"),
    "blood-flow": ("expression", "dH = (bloodMask . b) blood_flow, b_r = sum_e weight_e blood_e,r; "
                   "A' = saturate(A exp(-0.8 dH sigma_Hb)), sigma_Hb = (0.033, 1, 0.84) the HbO2 absorbance at the "
                   "sRGB primaries relative to green (optics/blood_flow.py) [Jimenez et al. 2010]", ["blood_flow"],
                   "albedo"),
}
# techniques that show only on a moving face: their pictures are of the default head with these weights
TECHNIQUE_POSES = {"wrinkles": {"brow_raise": 1.0, "smile": 1.0}, "blood-flow": {"smile": 1.0, "jaw_open": 0.6}}


def fmt(value) -> str:
    return ", ".join(f"{v:g}" for v in value) if isinstance(value, tuple) else f"{value:g}"


def parameter_rows(names) -> list[str]:
    by_name = {p.name: p for p in PARAMETERS}
    return [f"| `{n}` | {fmt(by_name[n].default)} | {by_name[n].min:g} to {by_name[n].max:g} | {by_name[n].units} | "
            f"{by_name[n].doc} |" for n in names]


def render_pictures(ctx=None) -> None:
    import numpy as np

    from dermis.animation.pose import evaluate_pose

    from dermis.images import write_png
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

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
            if t.through:  # it changes another technique's input: shown with that one on
                on.set_technique(t.through, True)
                off.set_technique(t.through, True)
            on.set_technique(t.name, True)
            off.set_technique(t.name, False)
            # the sum of Gaussians replaces the texture-space pipeline's blur: shown there, on and off
            pipeline = "texture-space" if t.name == "sum-of-gaussians" else "single-pass"
            renderer.set_pose(evaluate_pose(scene.rig, morphs=TECHNIQUE_POSES[t.name]) if t.name in TECHNIQUE_POSES
                              else None)
            tiles = [renderer.render(p, size=(240, 240), pipeline=pipeline)[..., :3] for p in (off, on)]
            tiles.append(renderer.render(on, layer=TECHNIQUE_DOCS[t.name][3], size=(240, 240), pipeline=pipeline)[..., :3])
            write_png(IMAGES / "techniques" / f"{t.name}.png", np.concatenate(tiles, axis=1))
        renderer.set_pose(None)
    with Renderer(load_scene(), size=(320, 320)) as renderer:
        for layer, name in (("texture-space-irradiance", "ts-irradiance"), ("texture-space-blurred", "ts-blurred"),
                            ("sss-mask", "ts-mask")):
            write_png(IMAGES / f"{name}.png", renderer.render(layer=layer, pipeline="texture-space", ts_size=512)[..., :3])
    render_looks()
    render_expressions()
    render_skin_tones()
    render_beside_path_tracer()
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


def render_expressions() -> None:
    """docs/animation.md: each of the default head's expressions at weight 1, front and three-quarter, without
    and with the wrinkles and the blood flow (the neutral face first)."""
    import numpy as np

    from dermis.animation.pose import evaluate_pose
    from dermis.images import write_png
    from dermis.render.renderer import Renderer
    from dermis.scene.orbit import orbit_camera
    from dermis.scene.scene import load_scene

    scene = load_scene()
    bare = scene.params.copy()
    bare.set_technique("wrinkles", False)
    bare.set_technique("blood-flow", False)
    rows = []
    with Renderer(scene, size=(300, 300)) as renderer:
        front = scene.camera
        for name in ("neutral", *scene.rig.morph_names):
            renderer.set_pose(None if name == "neutral" else evaluate_pose(scene.rig, morphs={name: 1.0}))
            tiles = []
            for turn in (0.0, 35.0):
                scene.camera = orbit_camera(renderer.camera(), front, turn, 0.0) if turn else front
                tiles += [renderer.render(p)[20:280, 20:280, :3] for p in (bare, scene.params)]
                scene.camera = front
            rows.append(np.concatenate(tiles, axis=1))
    write_png(IMAGES / "expressions.png", np.concatenate(rows, axis=0))


def render_looks() -> None:
    """README: the paper's look beside the physical one under back light, on both heads (no masks baked)."""
    import numpy as np

    from dermis.images import write_png
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    tiles = []
    sources = [None] + ([LPS_SCENE] if LPS_SCENE.exists() else [])
    for source in sources:
        for shading in ("paper", "physical"):
            with Renderer(load_scene(source, preset="backlit", shading=shading), size=(320, 320)) as renderer:
                tiles.append(renderer.render()[..., :3])
    write_png(IMAGES / "looks-backlit.png", np.concatenate(tiles, axis=1))


def render_skin_tones() -> None:
    """README and docs: the physical look on three skin tones made from the scan's map (the default head's
    without the scan), three-point light: the colour map is the skin's albedo, whatever the person."""
    import numpy as np
    from dataclasses import replace

    from dermis.images import write_png
    from dermis.optics.skin_albedo import skin_tones
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    scene = load_scene(LPS_SCENE if LPS_SCENE.exists() else None, preset="three-point", shading="physical")
    tiles = []
    for toned in skin_tones(scene.maps["color"]).values():
        with Renderer(replace(scene, maps={**scene.maps, "color": toned}), size=(320, 320)) as renderer:
            tiles.append(renderer.render()[..., :3])
    write_png(IMAGES / "skin-tones.png", np.concatenate(tiles, axis=1))


def render_beside_path_tracer() -> None:
    """README and docs/accuracy.md: the paper's look, the physical look and the path tracer side by side, in front
    and back light: the scan's canonical scenes (the default head's without it) against their stored references,
    the real-time side as the comparison renders it, one exposure per row (the reference's)."""
    import numpy as np

    from dermis.images import write_png
    from dermis.reference import compare as cmp
    from dermis.reference import scenes

    shape = "lee-perry-smith" if scenes.lps_available() else "head"
    rows = []
    for lighting in ("front", "back"):
        name = f"{shape}-{lighting}"
        reference = cmp.read_reference(cmp.stored_reference_path(name), name)
        canonical = scenes.build(name)
        result = cmp.compare(canonical.scene, reference, ["single-pass", "physical"], frames=0, name=name,
                             shadow_size=canonical.shadow_size)
        scale = cmp.display_scale(reference.image)
        tiles = [cmp.to_png_pixels(r.image, scale) for r in result.results] + [cmp.to_png_pixels(reference.image, scale)]
        rows.append(np.concatenate(tiles, axis=1))
    picture = np.concatenate(rows, axis=0)
    write_png(IMAGES / "looks-beside-path-tracer.png", picture.repeat(2, axis=0).repeat(2, axis=1))


def render_viewer_pictures() -> None:
    """README: the viewer on the scan, and its compare mode (paper against physical under back light; the
    default head's path-traced reference beside its real-time image), each with the panel, 1280x720."""
    from dermis.images import write_png
    from dermis.scene.scene import load_scene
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

    import numpy as np

    from dermis.bake.scene_bake import bake_scene
    from dermis.images import write_png
    from dermis.render.renderer import Renderer
    from dermis.scene.maps import load_map
    from dermis.scene.scene import load_scene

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


# --- the accuracy page's tables (scripts/make_references.py --report prints them too) ----------------------
def edge_table(data: dict) -> str:
    """The edge scene: each mode's edge-response error per channel, FLIP and cost."""
    noise = data["edge"].get("reference_noise")
    out = ["**edge**: energy-weighted error of the edge response against the path tracer's, within 10 mm of the "
           "shadow's edge, R / G / B" + ("" if noise is None else
                                          f" (the reference's own noise: {' / '.join(f'{v * 100:.1f}' for v in noise)} %)"),
           "", "| mode | edge error R / G / B | FLIP | rel. RMSE* | ms/frame |", "| --- | --- | --- | --- | --- |"]
    for r in data["modes"]:
        out.append(f"| {r['mode']} | {' / '.join(f'{v * 100:.1f} %' for v in r['edge_error'])} | {r['flip']:.2f} | "
                   f"{r['rel_rmse']:.2f} | {r['ms_per_frame']:.0f} |")
    return "\n".join(out)


def markdown_table(all_results: dict) -> str:
    """One table per light: a row per mode, a column per shape, each cell FLIP / rel. RMSE* / brightness;
    then the cost of each mode."""
    from dermis.reference import scenes
    from dermis.reference.compare import MODE_NAMES

    def f(v, d=2):
        return "-" if v is None else f"{v:.{d}f}"

    out = []
    for lighting in scenes.LIGHTINGS:
        shapes = [s for s in scenes.SHAPES if f"{s}-{lighting}" in all_results]
        if not shapes:
            continue
        out.append(f"**{lighting} light**: FLIP / rel. RMSE* / brightness (sum test / sum reference); "
                   "**bold**: closest by FLIP\n")
        out.append("| mode | " + " | ".join(shapes) + " |")
        out.append("| --- |" + " --- |" * len(shapes))
        for mode in MODE_NAMES:
            cells = []
            for shape in shapes:
                data = all_results[f"{shape}-{lighting}"]
                row = next(r for r in data["modes"] if r["mode"] == mode)
                cell = f"{f(row['flip'])} / {f(row['rel_rmse'])} / {f(row['ratio'])}"
                cells.append(f"**{cell}**" if data["best"] == mode else cell)
            out.append(f"| {mode} | " + " | ".join(cells) + " |")
        noise = [all_results[f"{s}-{lighting}"]["reference"] for s in shapes]
        out.append("| *reference noise* | " + " | ".join(
            f"*FLIP {f(n['noise_flip'])}, L1 {f(n['noise_rel_l1'])}*" for n in noise) + " |")
        out.append("")
    any_result = next(iter(all_results.values()))
    w, h = any_result["timing_size"]
    out.append(f"**cost**: milliseconds per frame at {w}x{h} on {any_result['renderer']} "
               f"(median of 5 frames; median and range over the {len(all_results)} scenes)\n")
    out.append("| mode | median | range |")
    out.append("| --- | --- | --- |")
    for mode in MODE_NAMES:
        values = sorted(next(r for r in d["modes"] if r["mode"] == mode)["ms_per_frame"] for d in all_results.values())
        median = values[len(values) // 2] if len(values) % 2 else 0.5 * (values[len(values) // 2 - 1] + values[len(values) // 2])
        out.append(f"| {mode} | {median:.0f} | {values[0]:.0f}-{values[-1]:.0f} |")
    return "\n".join(out)



# --- the numbers: every figure the docs quote about accuracy and cost, from the stored measurements ---------
TEMPLATES = DOCS / "templates"
MEASUREMENTS = DOCS / "measurements"
ACCURACY_RESULTS = IMAGES / "accuracy" / "results.json"  # scripts/make_references.py --report
REFERENCES = ROOT / "src" / "dermis" / "reference" / "stored"

# What is generated from a template in docs/templates/: a whole file, or one README section (from its
# heading line to the next "## " heading; the rest of the README is left as it is).
GENERATED = (
    ("docs/accuracy.md", None, "accuracy.md"),
    ("docs/performance.md", None, "performance.md"),
    ("docs/datasets.md", None, "datasets.md"),
    ("docs/animation.md", None, "animation.md"),
    ("README.md", "## Accuracy against a path tracer", "README-accuracy.md"),
    ("README.md", "## Speed", "README-speed.md"),
)

# Numbers quoted elsewhere, in prose this script does not own (other README sections, a comment in the code):
# each phrase, filled in, must occur in its file as it is (on one line); --numbers rewrites the numbers in
# the phrase where the words around them still match.
QUOTES = (
    ("src/dermis/params.py",
     "costs the physical pass {{ ratios([(r.physical_penumbra_ms, r.paper_ms) for r in M.bench.penumbra.runs]) }}x the "
     "paper's where the look without it costs {{ ratios([(r.physical_ms, r.paper_ms) for r in M.bench.penumbra.runs]) }}x"),
    ("README.md", "costs {{ num(M.animation.latest.frame.ratio_to_still_turning, 'x') }} the still head's frame whose view moves"),
    ("README.md", "and {{ num(M.animation.latest.frame.ratio_to_still, 'x') }} the same still frame repeated"),
)

_SPEC = re.compile(r"^(?P<expr>.*?)\s*:\s*(?P<spec>[<>=^]?[+ -]?#?0?\d*[,_]?(?:\.\d+)?[eEfFgGdn%]?)\s*$", re.S)
_BUILTINS = {f.__name__: f for f in (abs, all, any, enumerate, float, int, iter, len, list, max, min, next, range, round,
                                     sorted, str, sum, tuple, zip)}


class Record(dict):
    """A measurement record: its fields read as attributes too (``M.bench.penumbra.runs``)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"no field '{name}' (fields: {', '.join(self)})") from None


def _records(value):
    if isinstance(value, dict):
        return Record({k: _records(v) for k, v in value.items()})
    if isinstance(value, list):
        return [_records(v) for v in value]
    return value


def load_measurements() -> Record:
    """docs/measurements/*.json by file name (without .json)."""
    return Record({p.stem: _records(json.loads(p.read_text())) for p in sorted(MEASUREMENTS.glob("*.json"))})


def load_accuracy() -> Record:
    return _records(json.loads(ACCURACY_RESULTS.read_text()))


# --- what templates can call -------------------------------------------------------------------------------
def num(value, spec: str = ".2f") -> str:
    """One number as the docs print it; ``spec`` a format spec, or "x" for a ratio (``1.31x``)."""
    return f"{value:.2f}x" if spec == "x" else format(value, spec)


def span(values, spec: str = ".2f", unit: str = "") -> str:
    """The range of ``values`` as printed: ``0.49-0.66`` (one number where both ends print alike)."""
    values = [v for v in values if v is not None and math.isfinite(v)]
    lo, hi = num(min(values), spec), num(max(values), spec)
    return f"{lo}{unit}" if lo == hi else f"{lo}-{hi}{unit}"


def rmse_span(values, spec: str = ".2f") -> str:
    """The range of rel. RMSE* values; an estimate of 0 is an error within its reference's noise
    (compare.relative_rmse), said in words instead of printed as none."""
    values = [v for v in values if v is not None and math.isfinite(v)]
    measured = [v for v in values if v > 0]
    within = len(values) - len(measured)
    if not within:
        return span(measured, spec)
    words = f"{within} within {'its reference' if within == 1 else 'their references'}' noise"
    return f"{span(measured, spec)}; {words}" if measured else words


def rm(value, spec: str = ".2f") -> str:
    """One rel. RMSE* as printed: an estimate of 0 is "within noise" (rmse_span)."""
    return "within noise" if value == 0 else format(value, spec)


def pct(value, spec: str = ".0f") -> str:
    """A fraction as per cent: ``pct(0.291)`` is ``29``."""
    return format(value * 100.0, spec)


def ratios(pairs, spec: str = ".2f") -> str:
    """The range of a / b over (a, b) pairs: ``1.16-1.17``."""
    return span([a / b for a, b in pairs], spec)


def _names(value) -> list[str]:
    return [value] if isinstance(value, str) else list(value)


def _accuracy_helpers(A: Record) -> dict:
    def row(scene: str, mode: str) -> Record:
        """A mode's measured row of one scene (flip, rel_l1, rel_rmse, ratio, ms_per_frame, edge_error)."""
        return next(r for r in A[scene]["modes"] if r["mode"] == mode)

    def vals(metric: str, scenes, modes) -> list[float]:
        """``metric`` of every (scene, mode) of the given scenes and modes."""
        return [row(s, m)[metric] for s in _names(scenes) for m in _names(modes)]

    def best(metric: str, scene: str, modes) -> float:
        """The smallest ``metric`` among ``modes`` on ``scene``."""
        return min(vals(metric, scene, modes))

    def cost(mode: str) -> float:
        """The median milliseconds per frame of ``mode`` over the measured scenes (the cost table's median)."""
        return statistics.median(row(s, mode)["ms_per_frame"] for s in A)

    def edge(mode: str) -> str:
        """The edge scene's error of ``mode`` per channel, ``19.1 / 9.2 / 5.2``."""
        return " / ".join(f"{v * 100:.1f}" for v in row("edge", mode)["edge_error"])

    def edge_profile_error() -> list[float]:
        """The profile's own edge response against the path tracer's, per channel (the edge scene's metric)."""
        import numpy as np

        from dermis.reference.edge_scene import edge_error

        data = A["edge"]["edge"]
        return [float(v) for v in edge_error(np.asarray(data["profile"]), np.asarray(data["reference"]))]

    def edge_half_way_mm() -> list[float]:
        """Per channel, how far right of the profile's the path tracer's edge response reaches half its plateau, mm."""
        import numpy as np

        data = A["edge"]["edge"]
        x = np.asarray(data["x_mm"])

        def half_way(response):
            i = int(np.argmax(response >= 0.5))
            return x[i - 1] + (0.5 - response[i - 1]) * (x[i] - x[i - 1]) / (response[i] - response[i - 1])

        reference, profile = np.asarray(data["reference"]), np.asarray(data["profile"])
        return [float(half_way(reference[:, c]) - half_way(profile[:, c])) for c in range(3)]

    return {"row": row, "vals": vals, "best": best, "cost": cost, "edge": edge, "edge_profile_error": edge_profile_error,
            "edge_half_way_mm": edge_half_way_mm}


def reference_table(A: Record) -> str:
    """The stored references: size, samples, path-tracing time and the noise left, per scene."""
    out = ["| scene | size | spp | seconds | noise (rel. L1) | FLIP between the halves |", "| --- | --- | --- | --- | --- | --- |"]
    for name, data in A.items():
        ref = data["reference"]
        w, h = data["size"]
        out.append(f"| {name} | {w}x{h} | {ref['spp']} | {ref['seconds']:.0f} | {ref['noise_rel_l1']:.3f} | "
                   f"{ref['noise_flip']:.3f} |")
    return "\n".join(out)


def references_kb() -> float:
    return sum(p.stat().st_size for p in REFERENCES.glob("*.exr")) / 1000.0


def optics_numbers() -> Record:
    """The skin's total diffuse reflectance per channel: the transport equation's (the real-time albedo), the
    dipole's, and the stored Monte-Carlo walks' (src/dermis/optics/data), for the accuracy page."""
    from dermis.optics.medium import SKIN1, SKIN2
    from dermis.optics.random_walk import stored_walk

    out = {}
    for medium in (SKIN1, SKIN2):
        walk = [float(v) for v in stored_walk(medium.name).reflectance]
        out[medium.name] = {"transport": [float(v) for v in medium.realtime_albedo],
                            "dipole": [float(v) for v in medium.dipole_albedo], "walk": walk}
    worst = max(abs(t / w - 1.0) for m in out.values() for t, w in zip(m["transport"], m["walk"]))
    # light crossing 1 mm of skin1 unscattered, red: with the reduced coefficients (sigma_s = sigma_s', as the
    # reference traces it) and with real skin's forward scattering (g = 0.8, sigma_s = sigma_s' / (1 - g))
    s, a = float(SKIN1.sigma_s_prime_per_mm[0]), float(SKIN1.sigma_a_per_mm[0])
    return _records({**out, "transport_worst": worst, "unscattered_1mm_red": math.exp(-(s + a)),
                     "unscattered_1mm_red_g08": math.exp(-(s / (1.0 - 0.8) + a))})


def namespace() -> dict:
    """Everything a template's ``{{ expression }}`` sees."""
    from dermis.animation.expressions import BLOOD_REGIONS, WRINKLE_REGIONS
    from dermis.reference import compare, scenes
    from dermis.scene import face_labels
    from dermis.scene.default_head_expression_table import DEFAULT_EXPRESSIONS
    from dermis.scene.default_head_landmarks import default_head_landmarks
    from dermis.viewer.adaptive import DEFAULT_TARGET_FPS

    A = load_accuracy()
    ns = {"A": A, "M": load_measurements(), "O": optics_numbers(), "num": num, "span": span, "rmse_span": rmse_span, "rm": rm, "pct": pct,
          "ratios": ratios, "median": statistics.median, "references_kb": references_kb,
          "DEFAULT_TARGET_FPS": DEFAULT_TARGET_FPS,
          "LABELS": face_labels.LABELS, "DEFAULT_LANDMARKS": [lm.name for lm in default_head_landmarks()],
          "EXPRESSIONS": DEFAULT_EXPRESSIONS, "WRINKLE_REGIONS": WRINKLE_REGIONS, "BLOOD_REGIONS": BLOOD_REGIONS,
          "SHAPES": scenes.SHAPES, "LIGHTINGS": scenes.LIGHTINGS, "MODES": compare.MODE_NAMES,
          # the paper's modes, and the skin's own optics term by term, the diffusion passes and the look whole
          "PAPER_MODES": compare.MODE_NAMES[:compare.MODE_NAMES.index("texture-space") + 1],
          "PHYSICAL_MODES": compare.MODE_NAMES[compare.MODE_NAMES.index("lambert+fresnel-specular"):],
          "accuracy_tables": lambda: markdown_table(A), "edge_table": lambda: edge_table(A["edge"]),
          "reference_table": lambda: reference_table(A)}
    ns.update(_accuracy_helpers(A))
    return ns


TOKEN = re.compile(r"\{%(?P<definitions>.*?)%\}\n?|\{\{(?P<expression>.*?)\}\}", re.S)


def fill(text: str, ns: dict, where: str = "template") -> str:
    """``text`` with each ``{{ expression }}`` (or ``{{ expression :spec }}``) replaced by its value.

    A ``{% name = expression %}`` block (Python statements) defines names for what follows it and leaves
    nothing in the output. Floats need a format spec; strings and integers print as they are."""
    scope = {**ns, "__builtins__": _BUILTINS}

    def replace(match):
        line = text.count("\n", 0, match.start()) + 1
        if match["definitions"] is not None:
            try:
                exec(textwrap.dedent(match["definitions"]).strip(), scope)  # noqa: S102 (the project's own templates)
            except Exception as exc:
                raise SystemExit(f"{where}:{line}: {{% ... %}}: {type(exc).__name__}: {exc}") from None
            return ""
        expr, spec = match["expression"].strip(), None
        formatted = _SPEC.match(expr)
        if formatted and formatted["spec"]:
            expr, spec = formatted["expr"], formatted["spec"]
        try:
            result = eval(expr, scope)  # noqa: S307 (the project's own templates)
        except Exception as exc:
            raise SystemExit(f"{where}:{line}: {{{{ {expr} }}}}: {type(exc).__name__}: {exc}") from None
        if spec is not None:
            return format(result, spec)
        if isinstance(result, float):
            raise SystemExit(f"{where}:{line}: {{{{ {expr} }}}} is a float: give it a format ({{{{ {expr} :.2f }}}})")
        return str(result)

    return TOKEN.sub(replace, text)


def _section(text: str, heading: str) -> tuple[int, int]:
    """Where a README section lies: from its heading line to the next heading of its level (or the end)."""
    start = text.index(f"\n{heading}\n") + 1
    level = heading.split(" ")[0] + " "
    following = re.search(rf"^{re.escape(level)}", text[start + len(heading):], re.M)
    return start, (start + len(heading) + following.start()) if following else len(text)


def generated_docs(ns: dict | None = None) -> dict[Path, str]:
    """Each generated file as the templates and the measurements make it (README: with its sections replaced)."""
    ns = namespace() if ns is None else ns
    out: dict[Path, str] = {}
    for target, heading, template in GENERATED:
        path = ROOT / target
        filled = fill((TEMPLATES / template).read_text(), ns, f"docs/templates/{template}")
        if heading is None:
            out[path] = filled
            continue
        current = out.get(path, path.read_text())
        if not filled.startswith(heading + "\n"):
            raise SystemExit(f"docs/templates/{template} must begin with its heading, {heading!r}")
        start, end = _section(current, heading)
        out[path] = current[:start] + filled + current[end:]
    return out


def _quote_pattern(phrase: str) -> re.Pattern:
    """The phrase with each placeholder as any number (so the numbers can be found and replaced)."""
    parts = re.split(r"\{\{.*?\}\}", phrase, flags=re.S)
    return re.compile(r"[-+0-9.,x%]+?".join(re.escape(p) for p in parts) + r"(?![0-9])")


def quoted(ns: dict | None = None) -> list[tuple[Path, str, re.Pattern]]:
    """(file, the phrase as the measurements fill it, the pattern that finds the phrase with any numbers)."""
    ns = namespace() if ns is None else ns
    return [(ROOT / path, fill(phrase, ns, f"QUOTES ({path})"), _quote_pattern(phrase)) for path, phrase in QUOTES]


def stale(ns: dict | None = None) -> list[str]:
    """What disagrees with the measurements: the generated docs as committed, and the quoted phrases."""
    ns = namespace() if ns is None else ns
    problems = [str(p.relative_to(ROOT)) for p, text in generated_docs(ns).items() if p.read_text() != text]
    for path, phrase, _ in quoted(ns):
        if phrase not in path.read_text():
            problems.append(f"{path.relative_to(ROOT)}: does not say \"{phrase}\"")
    return problems


def write_numbers() -> list[Path]:
    """Write the generated docs and the quoted numbers; returns the files that changed."""
    ns = namespace()
    changed = []
    for path, text in generated_docs(ns).items():
        if path.read_text() != text:
            path.write_text(text)
            changed.append(path)
    for path, phrase, pattern in quoted(ns):
        text = path.read_text()
        if phrase in text:
            continue
        found = pattern.findall(text)
        if len(found) != 1:
            raise SystemExit(f"{path.relative_to(ROOT)}: the words around \"{phrase}\" are not there once "
                             f"({len(found)} times): edit QUOTES in scripts/make_docs.py or the file")
        path.write_text(text.replace(found[0], phrase))
        changed.append(path)
    return changed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--numbers", action="store_true", help="only the docs made from the measurements (no rendering)")
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 where a doc is stale")
    args = parser.parse_args()
    if args.check:
        problems = stale()
        for problem in problems:
            print(f"stale: {problem}", file=sys.stderr)
        raise SystemExit(1 if problems else 0)
    if not args.numbers:
        missing = {t.name for t in TECHNIQUES} - set(TECHNIQUE_DOCS)
        assert not missing, f"document these techniques: {missing}"
        render_pictures()
        (DOCS / "techniques.md").write_text(techniques_markdown())
        print(f"wrote {DOCS / 'techniques.md'} and pictures in {IMAGES}")
    for path in write_numbers():
        print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
