"""How close each real-time technique comes to the path-traced reference, and at what cost.

Every mode renders the scene the reference was traced from under the same conditions: the same
camera and lights (the reference records both; ``mitsuba_scene.frame_setup`` is also the
renderer's), exposure 0, a black background, and the same light besides the lamps (the
reference's ``environment``: ``none`` gives the renderer a black environment cube and no flat
ambient, ``studio`` the renderer's own environment). The diffuse albedo is the total diffuse
reflectance Rd(alpha') of the reference's medium (recorded in its header; the transport equation
solved, SkinMedium.realtime_albedo, which matches a Monte-Carlo walk) times the colour map's
modulation m(uv), the same m the path tracer filters its boundary with: the colour map itself, up to
its brightest percent, since the medium is inverted from the map (optics.skin_albedo.reference_medium).
The scene's saturated colour map (Eq. 1) is dropped so ``backscatter`` derives it from that albedo, and its
oiliness map (``specular``), since the path tracer's boundary is the same everywhere: the scan's map,
darker than its neutral 0.25, left the physical look's back-lit rim at 0.42 of the path tracer's light.

Per mode: FLIP (HDR-FLIP of the linear images, NVIDIA's ``flip-evaluator``, averaged over the
pixels the reference covers), the relative L1 error in linear light (sum |a - b| / sum |b| over
those pixels), the brightness ratio (sum a / sum b) and milliseconds per frame (median of
``frames`` renders after a warm-up, at ``timing_size``).
"""

from __future__ import annotations

import json
import math
import statistics
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DermisError
from .modes import MODE_NAMES, MODES, Mode, modes_by_name  # noqa: F401  (the harness's public names)
from ..optics.medium import DEFAULT_SKIN, MEDIA
from ..optics.skin_albedo import realtime_albedo_map

REFERENCE_KEY = "dermis_reference"  # the EXR header attribute holding the reference's description
REFERENCE_DIR = Path(__file__).resolve().parent / "stored"  # package data: dermis compare works from a wheel


# the modes: reference.modes (MODES, MODE_NAMES, modes_by_name)


# --- reference files ---------------------------------------------------------------------------
@dataclass
class Reference:
    """A path-traced reference: the image, what it was made with, and its two independent halves."""

    image: np.ndarray  # (H, W, 4) float32, linear RGB on black, alpha = coverage
    meta: dict
    first_half: np.ndarray | None = None  # (H, W, 3): the first meta["spp_first"] samples alone

    @property
    def halves(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(first, second) half, each an independent estimate of the noise-free image; None if not stored."""
        spp, first = int(self.meta.get("spp", 0)), int(self.meta.get("spp_first", 0))
        if self.first_half is None or not 0 < first < spp:
            return None
        second = (self.image[..., :3] * spp - self.first_half * first) / (spp - first)
        return self.first_half, second


def write_reference(path, reference: Reference) -> None:
    """An RGBA half-float EXR (linear light, alpha = coverage) with the first half of the samples as
    the layer ``half1`` and the description as JSON in the header attribute ``dermis_reference``."""
    import OpenEXR

    from ..images import atomic_path

    channels = {"RGBA": np.ascontiguousarray(reference.image[..., :4], np.float16)}
    if reference.first_half is not None:
        channels["half1.RGB"] = np.ascontiguousarray(reference.first_half[..., :3], np.float16)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              REFERENCE_KEY: json.dumps(_finite(reference.meta), sort_keys=True)}
    with atomic_path(path) as tmp:
        OpenEXR.File(header, channels).write(str(tmp))


def read_reference(path, scene_name: str | None = None) -> Reference:
    """A reference EXR; a clear error when it is missing or not an image."""
    import OpenEXR

    path = Path(path)
    hint = f"dermis reference {scene_name} --out {path}" if scene_name else f"dermis reference SCENE --out {path}"
    if not path.is_file():
        raise DermisError(f"{path}: reference image not found; path-trace one with `{hint}`")
    try:
        with OpenEXR.File(str(path)) as exr:
            raw = exr.header().get(REFERENCE_KEY)  # read inside: closing the file empties the header
            channels = exr.channels()
            main = channels.get("RGBA") or channels.get("RGB")
            if main is None:
                raise ValueError("no RGB or RGBA channels")
            image = np.asarray(main.pixels, np.float32)
            half = channels.get("half1.RGB")
            first_half = np.asarray(half.pixels, np.float32) if half is not None else None
    except Exception as exc:  # OpenEXR raises bare Exceptions for unreadable files
        raise DermisError(f"{path}: not a readable reference EXR ({exc})") from None
    if image.shape[2] == 3:
        image = np.concatenate([image, (image.max(axis=2, keepdims=True) > 0).astype(np.float32)], axis=2)
    meta = json.loads(raw) if isinstance(raw, str) else {}
    return Reference(image, meta, first_half)


def stored_reference_path(name: str) -> Path:
    return REFERENCE_DIR / f"{name}.exr"


# --- metrics -------------------------------------------------------------------------------------
def coverage(reference: np.ndarray) -> np.ndarray:
    return reference[..., 3] > 0.5


def relative_l1(test: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None) -> float:
    """sum |test - reference| / sum |reference| over ``mask``'s pixels, RGB, linear light."""
    a, b = test[..., :3].astype(np.float64), reference[..., :3].astype(np.float64)
    if mask is None:
        mask = np.ones(a.shape[:2], bool)
    denominator = float(np.abs(b[mask]).sum())
    if denominator <= 0:
        return float("inf") if float(np.abs(a[mask]).sum()) > 0 else 0.0
    return float(np.abs(a[mask] - b[mask]).sum()) / denominator


def relative_rmse(test: np.ndarray, halves, mask: np.ndarray) -> float:
    """Relative RMS error against the noise-free image, estimated without the reference's noise.

    With two independent, unbiased halves r1, r2 of the reference, E[(t - r1)(t - r2)] = (t - T)^2
    and E[r1 r2] = T^2 for the noise-free T, so sqrt(sum (t - r1)(t - r2) / sum r1 r2) estimates
    ||t - T|| / ||T|| with no noise floor (it can dip to 0 for a test image within the noise).
    """
    r1, r2 = (np.asarray(h[..., :3], np.float64)[mask] for h in halves)
    t = np.asarray(test[..., :3], np.float64)[mask]
    energy = float((r1 * r2).sum())
    if energy <= 0:
        return float("nan")
    return math.sqrt(max(float(((t - r1) * (t - r2)).sum()), 0.0) / energy)


def brightness_ratio(test: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> float:
    b = float(reference[..., :3][mask].sum())
    return float(test[..., :3][mask].sum()) / b if b > 0 else float("nan")


def require_flip():
    try:
        import flip_evaluator
    except ImportError:
        raise DermisError('FLIP needs the flip-evaluator package, which is not installed: pip install "dermis[reference]"') from None
    return flip_evaluator


def flip_map(test: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """HDR-FLIP error per pixel, (H, W) in [0, 1], of linear RGB images (exposures chosen from the reference)."""
    flip = require_flip()
    ref = np.ascontiguousarray(np.maximum(reference[..., :3], 0.0), np.float32)
    tst = np.ascontiguousarray(np.maximum(test[..., :3], 0.0), np.float32)
    if float(ref.max()) <= 0.0 and float(tst.max()) <= 0.0:
        return np.zeros(ref.shape[:2], np.float32)
    error, _, _ = flip.evaluate(ref, tst, "HDR", inputsRGB=False, applyMagma=False, computeMeanError=False)
    error = np.asarray(error, np.float32)
    return error[..., 0] if error.ndim == 3 else error


def flip_mean(test: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None) -> float:
    error = flip_map(test, reference)
    return float(error[mask].mean()) if mask is not None and mask.any() else float(error.mean())


# --- the real-time side ---------------------------------------------------------------------------
def black_environment():
    from ..bake.environment import cubes_from_radiance

    return cubes_from_radiance(np.zeros((6, 8, 8, 3), np.float32), irradiance_size=8, source="black")


def boundary_conditions(roughness: float | None) -> dict:
    """The physical specular as the path tracer's boundary: one lobe at its Beckmann roughness (the dual
    lobe's sharper lobe puts more of the light into a back-lit rim; docs/accuracy.md). Nothing where the
    reference does not record its roughness."""
    if roughness is None:
        return {}
    return {"spec_roughness": float(roughness), "lobe_mix": 1.0, "lobe_roughness_0": 1.0}


def realtime_scene(scene, medium=DEFAULT_SKIN, environment: str = "none", given=None, roughness: float | None = None):
    """The scene as the real-time renderer gets it for the comparison (a copy; ``scene`` is untouched).

    The comparison's conditions (exposure 0, a black background, no flat ambient where the reference
    has no environment, the specular as the reference's boundary of ``roughness``: boundary_conditions)
    join the scene's own values; ``given`` (a dermis.settings.RenderSettings, the
    viewer's flags) layers over them as over any scene. Without it, the scene's parameters are kept
    as they stand and only the conditions set.
    """
    from dataclasses import replace

    from ..settings import layered_params

    maps = dict(scene.maps)
    maps["color"] = realtime_albedo_map(scene.maps.get("color"), medium)
    maps.pop("color-saturated", None)
    maps.pop("specular", None)  # the oiliness map: the reference's boundary is the same everywhere (roughness, strength 1)
    conditions = {"background": (0.0, 0.0, 0.0), "exposure": 0.0, **({"ambient": 0.0} if environment == "none" else {}),
                  **boundary_conditions(roughness)}
    settings = replace(scene.settings, params={**scene.settings.params, **conditions})
    if given is not None:
        params = layered_params(settings, given)
    else:
        params = scene.params.copy()
        for name, value in conditions.items():
            params[name] = value
    return replace(scene, maps=maps, params=params, settings=settings)


def reference_medium_of(meta: dict):
    """The medium a reference was traced in, from the coefficients its header records (per millimetre; a
    reference made before they were recorded: from its per-scene-unit ones); the measured skin of that name
    where they are its own. Headers with neither name the medium only (skin1 where they name none)."""
    from ..optics.medium import SkinMedium

    name = meta.get("medium", DEFAULT_SKIN.name)
    if "sigma_s_prime_per_mm" in meta:
        sigma_s, sigma_a = (np.asarray(meta[k], np.float64) for k in ("sigma_s_prime_per_mm", "sigma_a_per_mm"))
    elif "sigma_s_per_unit" in meta and meta.get("units_per_meter"):
        mm_per_unit = 1000.0 / float(meta["units_per_meter"])
        sigma_s = np.asarray(meta["sigma_s_per_unit"], np.float64) * (1.0 - float(meta.get("anisotropy") or 0.0)) / mm_per_unit
        sigma_a = np.asarray(meta["sigma_a_per_unit"], np.float64) / mm_per_unit
    else:
        return MEDIA.get(name, DEFAULT_SKIN)
    known = MEDIA.get(name)
    if known is not None and np.allclose(known.sigma_s_prime_per_mm, sigma_s, rtol=1e-6) \
            and np.allclose(known.sigma_a_per_mm, sigma_a, rtol=1e-6):
        return known
    return SkinMedium(str(name), tuple(float(v) for v in sigma_s), tuple(float(v) for v in sigma_a),
                      float(meta.get("eta", DEFAULT_SKIN.eta)), source=str(meta.get("medium_source", "a reference's header")))


def realtime_side(scene, meta: dict, given=None):
    """(scene, environment, medium) of the real-time side against a reference made with ``meta``: the
    scene as :func:`realtime_scene` gives it, and a black environment where the reference has none."""
    medium = reference_medium_of(meta)
    environment = meta.get("environment", "none")
    return (realtime_scene(scene, medium, environment, given, meta.get("roughness")),
            black_environment() if environment == "none" else None, medium)


@dataclass
class ModeResult:
    mode: str
    doc: str
    flip: float
    rel_l1: float
    rel_rmse: float
    ratio: float
    ms_per_frame: float
    image: np.ndarray = field(repr=False, default=None)
    flip_map: np.ndarray = field(repr=False, default=None)
    edge_error: list | None = None  # the edge scene only: energy-weighted error of its edge response, R G B
    edge_response: np.ndarray = field(repr=False, default=None)

    def row(self) -> dict:
        return {k: v for k, v in asdict(self).items() if k not in ("image", "flip_map", "edge_response")}


@dataclass
class Comparison:
    scene: str
    reference_meta: dict
    renderer: str
    size: tuple[int, int]
    timing_size: tuple[int, int]
    results: list[ModeResult]
    reference: np.ndarray = field(repr=False, default=None)
    edge: dict | None = None  # the edge scene only: x_mm, the reference's response, its noise, the profile's

    def best_by(self, metric: str = "flip") -> ModeResult:
        """The mode closest to the reference by ``metric`` (flip, rel_l1 or rel_rmse)."""
        def key(r):
            value = getattr(r, metric)
            return (value if math.isfinite(value) else float("inf"), r.flip)

        return min(self.results, key=key)

    @property
    def best(self) -> ModeResult:
        return self.best_by("flip")

    def to_json(self) -> dict:
        meta = self.reference_meta
        return {
            "scene": self.scene,
            "size": list(self.size),
            "renderer": self.renderer,
            "timing_size": list(self.timing_size),
            "reference": {k: meta.get(k) for k in ("scene", "spp", "seconds", "noise_rel_l1", "noise_flip", "medium",
                                                   "environment", "roughness", "anisotropy", "variant")},
            "modes": [_finite(r.row()) for r in self.results],
            "best": self.best.mode,
            "best_by": {metric: self.best_by(metric).mode for metric in ("flip", "rel_l1", "rel_rmse")},
            **({"edge": {**{k: np.asarray(v).tolist() for k, v in self.edge.items()},
                         "modes": {r.mode: np.asarray(r.edge_response).tolist() for r in self.results}}}
               if self.edge is not None else {}),
        }


def _finite(row: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}


def _mode_list(modes) -> list[Mode]:
    if modes is None or all(isinstance(m, str) for m in modes):
        return modes_by_name(modes)
    return list(modes)


def _time_frames(renderer, params, pipeline, frames: int) -> float:
    renderer.render(params, encoding="linear", pipeline=pipeline)  # compile and allocate outside the timing
    times = []
    for _ in range(max(1, frames)):
        start = time.perf_counter()
        renderer.render(params, encoding="linear", pipeline=pipeline)
        times.append((time.perf_counter() - start) * 1000.0)
    return statistics.median(times)


def compare(scene, reference, modes=None, *, frames: int = 5, timing_size=None, name: str | None = None,
            edge: bool = False, shadow_size: int = 1024) -> Comparison:
    """Render every mode of ``modes`` (default: all) against ``reference`` and measure each.

    ``reference`` is a :class:`Reference` (or an (H, W, 4) linear RGBA array: then no noise-free
    RMS error). Renders are at the reference's size; timings at ``timing_size`` (default the same).
    ``edge``: the scene is the edge scene (reference.edge_scene); each mode's edge response is
    measured against the reference's too. ``shadow_size``: the real-time shadow maps' (the canonical
    scene's ``shadow_size``).
    """
    from ..render.context import renderer_name
    from ..render.renderer import Renderer

    if not isinstance(reference, Reference):
        reference = Reference(np.asarray(reference, np.float32), {})
    meta = dict(reference.meta)
    target = reference.image
    h, w = target.shape[:2]
    rt, env, medium = realtime_side(scene, meta)
    mask = coverage(target)
    halves = reference.halves
    timing_size = tuple(int(v) for v in (timing_size or (w, h)))
    results, edge_data = [], None
    with Renderer(rt, size=(w, h), environment=env, shadow_size=shadow_size) as renderer:
        gl_name = renderer_name(renderer.ctx)
        if edge:
            from . import edge_scene

            camera = renderer.camera()
            x_mm, reference_response = edge_scene.edge_response(target, camera, (w, h))
            edge_data = {"x_mm": x_mm, "reference": reference_response,
                         "profile": edge_scene.theoretical_response(x_mm, medium)}
            if halves is not None:  # each half against the other: twice the average's noise, about
                first, second = (edge_scene.edge_response(half, camera, (w, h))[1] for half in halves)
                edge_data["reference_noise"] = edge_scene.edge_error(first, second) / 2.0
        timer = (Renderer(rt, size=timing_size, ctx=renderer.ctx, environment=env, shadow_size=shadow_size)
                 if timing_size != (w, h) else renderer)
        try:
            for mode in _mode_list(modes):
                params = mode.params(rt.params)
                image = renderer.render(params, encoding="linear", pipeline=mode.pipeline)
                ms = _time_frames(timer, params, mode.pipeline, frames) if frames > 0 else float("nan")
                error = flip_map(image, target)
                results.append(ModeResult(
                    mode.name, mode.doc,
                    flip=float(error[mask].mean()) if mask.any() else float(error.mean()),
                    rel_l1=relative_l1(image, target, mask),
                    rel_rmse=relative_rmse(image, halves, mask) if halves is not None else float("nan"),
                    ratio=brightness_ratio(image, target, mask), ms_per_frame=ms, image=image, flip_map=error))
                if edge_data is not None:
                    response = edge_scene.edge_response(image, camera, (w, h))[1]
                    results[-1].edge_response = response
                    results[-1].edge_error = [float(v) for v in edge_scene.edge_error(response, edge_data["reference"])]
        finally:
            if timer is not renderer:
                timer.release()
    return Comparison(name or meta.get("scene", getattr(scene, "source", "scene")), meta, gl_name, (w, h),
                      timing_size, results, target, edge_data)


# --- pictures --------------------------------------------------------------------------------------
def display_scale(reference: np.ndarray) -> float:
    """One exposure for every picture of a comparison: the reference's 99.5th percentile of covered pixels to 1."""
    mask = coverage(reference)
    values = reference[..., :3][mask] if mask.any() else reference[..., :3].reshape(-1, 3)
    top = float(np.percentile(values.max(axis=-1), 99.5)) if values.size else 0.0
    return 1.0 / top if top > 0 else 1.0


def to_png_pixels(linear: np.ndarray, scale: float) -> np.ndarray:
    """Linear RGB times ``scale`` through the sRGB curve, as uint8 (H, W, 3)."""
    from ..images import linear_to_srgb

    return np.clip(np.rint(linear_to_srgb(linear[..., :3] * scale) * 255.0), 0, 255).astype(np.uint8)


def magma(error: np.ndarray) -> np.ndarray:
    """A FLIP map in the magma colour map (as FLIP's own tool shows it), uint8 (H, W, 3)."""
    from matplotlib import colormaps

    return np.clip(np.rint(colormaps["magma"](np.clip(error, 0.0, 1.0))[..., :3] * 255.0), 0, 255).astype(np.uint8)


def write_pictures(comparison: Comparison, out_dir: Path, zoom: int = 2) -> list[Path]:
    """reference.png, one render and one FLIP map per mode, and error-vs-cost.png in ``out_dir``."""
    from ..images import write_png

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scale = display_scale(comparison.reference)

    def big(pixels):
        return np.repeat(np.repeat(pixels, zoom, axis=0), zoom, axis=1)

    written = []
    path = out_dir / "reference.png"
    write_png(path, big(to_png_pixels(comparison.reference, scale)))
    written.append(path)
    for r in comparison.results:
        for kind, pixels in (("render", to_png_pixels(r.image, scale)), ("flip", magma(r.flip_map))):
            path = out_dir / f"{kind}-{r.mode}.png"
            write_png(path, big(pixels))
            written.append(path)
    path = out_dir / "error-vs-cost.png"
    plot_error_vs_cost({comparison.scene: comparison.results}, path)
    written.append(path)
    return written


def montage(comparison: Comparison, zoom: int = 2) -> np.ndarray:
    """Reference and each mode's render on the top row, each mode's FLIP map below (uint8 RGB)."""
    scale = display_scale(comparison.reference)
    h, w = comparison.reference.shape[:2]
    gap = 2
    columns = 1 + len(comparison.results)
    out = np.full((2 * h + gap, columns * (w + gap) - gap, 3), 255, np.uint8)
    out[:h, :w] = to_png_pixels(comparison.reference, scale)
    for i, r in enumerate(comparison.results, start=1):
        x = i * (w + gap)
        out[:h, x:x + w] = to_png_pixels(r.image, scale)
        out[h + gap:, x:x + w] = magma(r.flip_map)
    return np.repeat(np.repeat(out, zoom, axis=0), zoom, axis=1)


def pareto_front(results) -> list:
    """The results no other one beats on both cost and error (ms_per_frame and FLIP, lower is better),
    cheapest first: the modes worth their cost."""
    finite = [r for r in results if math.isfinite(r.ms_per_frame) and math.isfinite(r.flip)]
    front = [r for r in finite
             if not any(o.ms_per_frame <= r.ms_per_frame and o.flip <= r.flip
                        and (o.ms_per_frame < r.ms_per_frame or o.flip < r.flip) for o in finite)]
    return sorted(front, key=lambda r: r.ms_per_frame)


def plot_error_vs_cost(series: dict, path, title: str | None = None) -> None:
    """FLIP against milliseconds per frame (log scale): one marker shape per mode, one colour per series;
    each series' Pareto front (:func:`pareto_front`) joined by a line, its modes ringed in black."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from ..images import atomic_path

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=100)
    markers = dict(zip(MODE_NAMES, "osv^D*PXh<>p8"))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    seen_modes = []
    for i, (label, results) in enumerate(series.items()):
        colour = colours[i % len(colours)]
        front = pareto_front(results)
        ax.plot([r.ms_per_frame for r in front], [r.flip for r in front], color=colour, linewidth=1.0, alpha=0.6)
        for r in results:
            if not (math.isfinite(r.ms_per_frame) and math.isfinite(r.flip)):
                continue
            ax.plot(r.ms_per_frame, r.flip, marker=markers.get(r.mode, "o"), color=colour, linestyle="",
                    markersize=7, alpha=0.85, markeredgecolor="black" if r in front else colour,
                    markeredgewidth=1.2 if r in front else 0.5)
            if len(series) == 1:
                ax.annotate(r.mode, (r.ms_per_frame, r.flip), fontsize=7, xytext=(4, 3), textcoords="offset points")
            if r.mode not in seen_modes:
                seen_modes.append(r.mode)
    ax.set_xscale("log")
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())  # decades only: minor labels collide on a short range
    ax.set_xlabel("milliseconds per frame (log scale)")
    ax.set_ylabel("FLIP against the path-traced reference")
    ax.set_title((title or "error against cost (lower is closer)") + "\nlines: Pareto fronts (ringed modes)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    handles = [Line2D([], [], marker=markers.get(m, "o"), color="0.3", linestyle="", label=m) for m in seen_modes]
    if len(series) > 1:
        handles += [Line2D([], [], marker="s", color=colours[i % len(colours)], linestyle="", label=label)
                    for i, label in enumerate(series)]
    ax.legend(handles=handles, fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
