"""``dermis reference`` and ``dermis compare``: a path-traced skin, and how close each real-time
technique comes to it, at what cost. Registered on the main app by cli.py.

SCENE is a canonical scene (``sphere-front`` ... ``lee-perry-smith-back``, and ``edge``, see
dermis.reference.scenes) or a mesh or scene file as ``dermis render`` takes it.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import err, fail, notice, out, parse_size
from ..errors import DermisError

SceneName = Annotated[str, typer.Argument(metavar="SCENE", 
    help="a canonical scene (sphere|slab|head|lee-perry-smith - front|side|back, e.g. head-back; or edge) or a mesh/scene file")]


def _load(name: str, preset: str | None = None, view: str | None = None):
    """(scene, canonical scene or None) for SCENE, with --preset/--view applied."""
    from dataclasses import replace

    from ..reference import scenes
    from ..scene.camera import check_view

    if scenes.is_canonical(name):
        canonical = scenes.build(name)
        scene = canonical.scene
        if preset is not None:  # layered as for any scene: under the scene's own values
            from ..settings import RenderSettings, layered_params, preset_lights

            scene = replace(scene, params=layered_params(scene.settings, RenderSettings(preset=preset)),
                            lights=preset_lights(preset, scene.lights))
        if view is not None:
            scene = replace(scene, camera=replace(scene.camera, view=check_view(view)))
        return scene, canonical
    path = Path(name)
    if not path.exists():
        raise DermisError(f"{name}: neither a canonical scene ({', '.join(scenes.all_names())}) nor a file")
    from ..scene.scene import load_scene

    return load_scene(path, preset=preset, view=view), None


def reference(
    scene_name: SceneName,
    out_path: Annotated[Path, typer.Option("--out", "-o", help="the reference image: an .exr (linear RGBA, half float)")],
    size: Annotated[Optional[str], typer.Option("--size", help="WIDTHxHEIGHT; default: the canonical scene's, else 64x64")] = None,
    spp: Annotated[Optional[int], typer.Option("--spp", help="samples per pixel; default: the canonical scene's, else 1024")] = None,
    preset: Annotated[Optional[str], typer.Option("--preset", help="light situation instead of the scene's: three-point | outdoor | front | backlit")] = None,
    view: Annotated[Optional[str], typer.Option("--view", help="front | left | right | back")] = None,
    environment: Annotated[Optional[str], typer.Option("--environment", help="light besides the lamps: none (black) or studio (the real-time environment); default: none for canonical scenes, else studio")] = None,
    medium: Annotated[Optional[str], typer.Option("--medium", help="the measured skin (Jensen et al. 2001: skin1 | skin2) whose sigma_t' the medium takes; its albedo comes from the colour map. Default: the scene's [skin]")] = None,
    roughness: Annotated[float, typer.Option("--roughness", help="Beckmann roughness of the skin's surface")] = 0.3,
    anisotropy: Annotated[float, typer.Option("--anisotropy", help="Henyey-Greenstein g (sigma_s = sigma_s'/(1-g)); 0: isotropic")] = 0.0,
    seed: Annotated[int, typer.Option("--seed", help="random seed; the same seed gives the same image")] = 0,
):
    """Path-trace SCENE with real subsurface scattering (Mitsuba 3) into a reference EXR."""
    try:
        from ..reference.compare import Reference, write_reference
        from ..optics.skin_albedo import reference_medium
        from ..reference.mitsuba_scene import check_environment, medium_notes, render_reference, require_mitsuba
        from ..optics.medium import skin_medium

        if out_path.suffix.lower() != ".exr":
            raise DermisError(f"{out_path}: a reference is linear light: give an .exr file name")
        if not out_path.parent.exists():
            raise DermisError(f"{out_path}: the folder {out_path.parent} does not exist; create it first")
        skin = skin_medium(medium) if medium is not None else None
        if environment is not None:
            check_environment(environment)
        if not 0.0 < roughness <= 1.0:
            raise DermisError(f"--roughness {roughness} is out of range (0, 1]")
        require_mitsuba()
        scene, canonical = _load(scene_name, preset, view)
        dims = parse_size(size) if size else (canonical.size if canonical else (64, 64))
        samples = spp if spp is not None else (canonical.spp if canonical else 1024)
        env = environment or (canonical.environment if canonical else "studio")
        for line in scene.notices + medium_notes(reference_medium(scene.maps.get("color"), skin or scene.skin)):
            notice(line)
        start = time.perf_counter()
        result = render_reference(scene, dims, samples, medium=skin, environment=env, roughness=roughness,
                                  anisotropy=anisotropy, seed=seed, name=scene_name)
        result.meta.update({"preset": preset, "view": view, "canonical": canonical is not None})
        write_reference(out_path, Reference(result.image, result.meta, result.first_half))
        noise = result.meta["noise_rel_l1"]
        err.print(f"wrote {out_path} ({dims[0]}x{dims[1]}, {samples} spp, {result.meta['variant']}, "
                      f"{time.perf_counter() - start:.1f} s; noise ~{noise * 100:.1f} % relative L1)", soft_wrap=True)
    except DermisError as exc:
        raise fail(str(exc)) from None


def _fmt(value: float, digits: int = 3) -> str:
    return "-" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.{digits}f}"


def compare(
    scene_name: SceneName,
    reference_path: Annotated[Optional[Path], typer.Option("--reference", help="the reference EXR; default: the stored one of a canonical scene (shipped with dermis: dermis/reference/stored/SCENE.exr)")] = None,
    modes: Annotated[Optional[list[str]], typer.Option("--modes", help="modes to run, comma-separated or repeated; default: all")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False,
    out_dir: Annotated[Optional[Path], typer.Option("--out-dir", help="write each mode's render and FLIP map and the error-vs-cost plot here")] = None,
    frames: Annotated[int, typer.Option("--frames", help="timed frames per mode (median); 0: no timing")] = 5,
    timing_size: Annotated[Optional[str], typer.Option("--timing-size", help="WIDTHxHEIGHT of the timed frames; default: the reference's size")] = None,
):
    """Render each real-time mode of SCENE and measure it against a path-traced reference: FLIP,
    relative L1 in linear light, and milliseconds per frame."""
    try:
        from ..reference import compare as cmp
        from ..reference import scenes

        if reference_path is None:
            if not scenes.is_canonical(scene_name):
                raise DermisError(f"{scene_name}: give the reference image with --reference PATH.exr "
                                  f"(make one with `dermis reference {scene_name} --out PATH.exr`)")
            reference_path = cmp.stored_reference_path(scene_name)
        ref = cmp.read_reference(reference_path, scene_name)
        chosen = cmp.modes_by_name(modes)
        if frames < 0:
            raise DermisError(f"--frames {frames}: give 0 (no timing) or more")
        timing = parse_size(timing_size) if timing_size else None
        cmp.require_flip()
        made_for = ref.meta.get("scene")
        if made_for and made_for != scene_name:
            notice(f"{reference_path} was made for '{made_for}', not '{scene_name}'")
        scene, canonical = _load(scene_name, ref.meta.get("preset"), ref.meta.get("view"))
        result = cmp.compare(scene, ref, chosen, frames=frames, timing_size=timing, name=scene_name,
                             edge=scene_name == scenes.EDGE, shadow_size=canonical.shadow_size if canonical else 1024)
        written = cmp.write_pictures(result, out_dir) if out_dir is not None else []
    except DermisError as exc:
        raise fail(str(exc)) from None
    if as_json:
        data = result.to_json()
        data["pictures"] = [str(p) for p in written]
        out.print(json.dumps(data, indent=2), soft_wrap=True, markup=False)
        return
    from rich.table import Table

    meta = ref.meta
    title = (f"{scene_name} against {reference_path} ({result.size[0]}x{result.size[1]}, {meta.get('spp', '?')} spp, "
             f"reference noise ~{_fmt(meta.get('noise_rel_l1'), 3)} rel. L1 / FLIP {_fmt(meta.get('noise_flip'), 3)} between its halves)")
    table = Table(title=title, title_justify="left")
    columns = ["mode", "FLIP", "rel. L1", "rel. RMSE*", "brightness", f"ms/frame @{result.timing_size[0]}x{result.timing_size[1]}"]
    if result.edge is not None:
        columns.append("edge error R / G / B")
    for column in columns:
        table.add_column(column, justify="left" if column == "mode" else "right")
    best = result.best.mode
    for r in result.results:
        style = "bold green" if r.mode == best else None
        cells = [r.mode, _fmt(r.flip), _fmt(r.rel_l1), _fmt(r.rel_rmse), _fmt(r.ratio, 2), _fmt(r.ms_per_frame, 1)]
        if result.edge is not None:
            cells.append(" / ".join(f"{v * 100:.1f} %" for v in r.edge_error))
        table.add_row(*cells, style=style)
    out.print(table)
    if result.edge is not None:
        noise = result.edge.get("reference_noise")
        out.print("edge error: the energy-weighted difference of each mode's edge response (the picture across the "
                  "blade's shadow edge, averaged along it, over its lit plateau) from the path tracer's, within "
                  f"10 mm either side{'' if noise is None else '; the reference its own noise: ' + ' / '.join(f'{v * 100:.1f} %' for v in noise)}.",
                  soft_wrap=True)
    by_rmse = result.best_by("rel_rmse").mode
    out.print(f"closest by FLIP: {best}; by the noise-free RMS error: {by_rmse}. "
                  "FLIP: HDR-FLIP over covered pixels; rel. L1 = sum|a-b|/sum|b| in linear light; "
                  "*noise-free estimate from the reference's two halves; brightness = sum a / sum b; "
                  f"timed on {result.renderer}.", soft_wrap=True)
    for path in written:
        err.print(f"wrote {path}", soft_wrap=True)
