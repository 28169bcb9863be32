"""``dermis bake ...``: every map the skin shader needs, from what an artist has.

Each command is a thin shell over a function of ``dermis.bake``; results are written
atomically and cached by content hash (disk_cache.py), so running a bake again for the
same inputs is instant.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer

if TYPE_CHECKING:
    import numpy as np

from .common import err, guarded, notice
from ..user_paths import input_file, output_dir, output_file
from ..errors import DermisError

bake_app = typer.Typer(no_args_is_help=True, help="Make the maps the skin shader needs (AO, masks, blurred normals, ...).")

OutOpt = Annotated[Path, typer.Option("--out", "-o", help="output image (.png, or .exr for float data)")]
OutDirOpt = Annotated[Path, typer.Option("--out-dir", help="output folder (created if missing)")]
# the ranges live in the option types, so every bake checks them the same way (a usage error line)
SizeOpt = Annotated[int, typer.Option("--size", min=16, max=8192, help="map size in texels (square), 16-8192")]
RaysOpt = Annotated[int, typer.Option("--rays", min=1, max=4096, help="rays per texel, 1-4096")]
SeedOpt = Annotated[int, typer.Option("--seed", min=0, max=2**32 - 1, help="random seed, 0 to 2^32-1; the same seed gives the same map")]
UvOpt = Annotated[Optional[str], typer.Option("--uv-origin", help="top-left (glTF) or bottom-left (OBJ/OpenGL)")]
UnitsOpt = Annotated[Optional[float], typer.Option("--units-per-meter", help="mesh units in one metre; default: estimated from the head's size (and announced)")]


def _check_range(name: str, value, lo, hi) -> None:
    if not (lo <= value <= hi):
        raise DermisError(f"{name} {value} is out of range [{lo}, {hi}]")


def _out_file(path: Path, suffixes=(".png",)) -> Path:
    if path.suffix.lower() not in suffixes:
        raise DermisError(f"{path}: write bakes as {' or '.join(suffixes)}")
    return output_file(path, "bake output")


def _out_dir(path: Path) -> Path:
    return output_dir(path, "output folder")


def _units(units_per_meter: float | None, mesh, source) -> float:
    """The given units, checked, or the head's estimated ones, announced."""
    from ..scene.units import check_units, estimate_units_per_meter, units_notice

    if units_per_meter is not None:
        return check_units(units_per_meter, "--units-per-meter")
    units = estimate_units_per_meter(mesh.positions)
    notice(units_notice(str(source), units))
    return units


def _grey_png(path: Path, values: np.ndarray) -> None:
    import numpy as np

    from ..images import write_png

    write_png(path, np.clip(np.rint(np.asarray(values) * 255.0), 0, 255).astype(np.uint8)[..., None])


def _read_rgb(path: Path) -> np.ndarray:
    import numpy as np

    from ..images import read_image

    data = read_image(path)
    if data.dtype != np.uint8:
        from ..images import to_unit_float

        data = np.clip(np.rint(to_unit_float(data) * 255), 0, 255).astype(np.uint8)
    return data[..., :3] if data.shape[2] >= 3 else np.repeat(data[..., :1], 3, axis=2)


def _done(what: str, path, start: float) -> None:
    err.print(f"wrote {what} {path} ({time.perf_counter() - start:.1f} s)", soft_wrap=True)


@contextmanager
def _progress(label: str):
    """A rich progress bar driven by a fraction-done callback (bakes longer than a second)."""
    from rich.progress import BarColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

    with Progress("[progress.description]{task.description}", BarColumn(), "{task.percentage:>3.0f}%",
                  TimeElapsedColumn(), TimeRemainingColumn(), console=err, transient=True) as bar:
        task = bar.add_task(label, total=1.0)
        yield lambda fraction: bar.update(task, completed=min(max(fraction, 0.0), 1.0))


def _load_mesh(path: Path, uv_origin):
    from ..scene.loaders import load_mesh

    mesh, _ = load_mesh(path, uv_origin)
    return mesh


@bake_app.command("normal-from-height")
@guarded
def normal_from_height_cmd(
    height: Annotated[Path, typer.Argument(help="grey height map, 8 or 16 bit")],
    out: OutOpt,
    strength: Annotated[float, typer.Option("--strength", help="slope per height step of one texel")] = 12.0,
    green_up: Annotated[bool, typer.Option("--green-up/--green-down", help="OpenGL (+Y up) or DirectX convention")] = True,
):
    """Tangent-space normal map from a grey height map."""
    from ..bake.normals import normal_from_height
    from ..images import read_image, to_unit_float, write_png

    _out_file(out)
    _check_range("--strength", strength, 0.0, 10000.0)
    start = time.perf_counter()
    write_png(out, normal_from_height(to_unit_float(read_image(height))[..., 0], strength, green_up))
    _done("normal map", out, start)


@bake_app.command("combine-normals")
@guarded
def combine_normals_cmd(
    detail: Annotated[Path, typer.Argument(help="detail normal map")],
    bump: Annotated[Path, typer.Argument(help="bump normal map (e.g. from normal-from-height)")],
    out: OutOpt,
):
    """One normal map from the detail normals and the bump normals (reoriented normal mapping)."""
    from ..bake.normals import combine_normals
    from ..images import write_png

    _out_file(out)
    start = time.perf_counter()
    write_png(out, combine_normals(_read_rgb(detail), _read_rgb(bump)))
    _done("normal map", out, start)


@bake_app.command("blur-normals")
@guarded
def blur_normals_cmd(
    normal: Annotated[Path, typer.Argument(help="normal map")],
    out: OutOpt,
    radius: Annotated[float, typer.Option("--radius", help="gaussian sigma in texels")] = 8.0,
):
    """The less detailed second normal map of Eq. 1, renormalised."""
    from ..bake.normals import blur_normals
    from ..images import write_png

    _out_file(out)
    _check_range("--radius", radius, 0.0, 1024.0)
    start = time.perf_counter()
    write_png(out, blur_normals(_read_rgb(normal), radius))
    _done("blurred normal map", out, start)


@bake_app.command("saturate-color")
@guarded
def saturate_color_cmd(
    color: Annotated[Path, typer.Argument(help="sRGB colour map")],
    out: OutOpt,
    amount: Annotated[float, typer.Option("--amount", help="0 unchanged; 0.6 the shader's own stand-in")] = 0.6,
):
    """The second, more saturated and reddish colour map of Eq. 1."""
    from ..bake.color import saturate_color
    from ..images import write_png

    _out_file(out)
    _check_range("--amount", amount, 0.0, 4.0)
    start = time.perf_counter()
    write_png(out, saturate_color(_read_rgb(color), amount))
    _done("saturated colour map", out, start)


@bake_app.command("perspiration")
@guarded
def perspiration_cmd(out: OutOpt, size: SizeOpt = 512, seed: SeedOpt = 0):
    """The perspiration noise map with beads (§4)."""
    from ..bake.perspiration import perspiration_map

    _out_file(out)
    start = time.perf_counter()
    _grey_png(out, perspiration_map(size, seed))
    _done("perspiration map", out, start)


def ao_map(mesh_path: Path, uv_origin, size: int, rays: int, seed: int) -> np.ndarray:
    """AO of a mesh file, cached by content."""
    mesh = _load_mesh(mesh_path, uv_origin)
    from ..bake.ao import bake_ao
    from ..disk_cache import cached

    params = {"size": size, "rays": rays, "seed": seed, "uv": uv_origin}
    with _progress(f"ambient occlusion {size}x{size}, {rays} rays") as progress:
        result, _ = cached("ao", params, [mesh.positions, mesh.uvs, mesh.indices],
                           lambda: bake_ao(mesh, size=size, rays=rays, seed=seed, progress=progress))
    return result


def mask_maps(mesh_path: Path, uv_origin, units_per_meter: float | None, size: int, rays: int, seed: int) -> dict:
    import numpy as np

    mesh = _load_mesh(mesh_path, uv_origin)
    units_per_meter = _units(units_per_meter, mesh, mesh_path)
    from ..disk_cache import cached
    from ..bake.masks import bake_masks

    params = {"size": size, "rays": rays, "seed": seed, "uv": uv_origin, "units": units_per_meter}
    with _progress(f"ear and nose masks {size}x{size}") as progress:
        stacked, _ = cached("masks", params, [mesh.positions, mesh.uvs, mesh.indices], lambda: np.stack(
            [m for _, m in sorted(bake_masks(mesh, units_per_meter, size=size, rays=rays, seed=seed,
                                             progress=progress).items())]))
    from ..bake.masks import EMPTY_MASK, empty_mask_notice

    masks = dict(zip(("ear-mask", "nose-mask"), stacked))
    empty = [kind for kind, mask in masks.items() if not mask.max() >= EMPTY_MASK]
    if len(empty) == len(masks):
        raise DermisError(f"{mesh_path}: both masks came out empty at {units_per_meter:.4g} units per metre; "
                          "check --units-per-meter, and that the head is +Y up facing +Z")
    for kind in empty:
        notice(empty_mask_notice(kind, units_per_meter))
    return {kind: mask for kind, mask in masks.items() if kind not in empty}


@bake_app.command("ao")
@guarded
def ao_cmd(mesh: Annotated[Path, typer.Argument(help="mesh with UVs")], out: OutOpt, size: SizeOpt = 1024,
           rays: RaysOpt = 64, seed: SeedOpt = 0, uv_origin: UvOpt = None):
    """Ambient occlusion per texel in UV space (1 = unoccluded), by ray casting with Embree."""
    _out_file(out)
    start = time.perf_counter()
    _grey_png(out, ao_map(mesh, uv_origin, size, rays, seed))
    _done("AO map", out, start)


@bake_app.command("curvature")
@guarded
def curvature_cmd(mesh: Annotated[Path, typer.Argument(help="mesh with UVs")], out: OutOpt, size: SizeOpt = 1024,
                  uv_origin: UvOpt = None, units_per_meter: UnitsOpt = None):
    """Surface curvature per texel for the pre-integrated diffuse: 1/mm divided by 1/mm (the table's range)."""
    from ..disk_cache import cached
    from ..bake.curvature import bake_curvature

    _out_file(out)
    start = time.perf_counter()
    m = _load_mesh(mesh, uv_origin)
    units = _units(units_per_meter, m, mesh)
    curvature, _ = cached("curvature", {"size": size, "units": units}, [m.positions, m.normals, m.uvs, m.indices],
                          lambda: bake_curvature(m, units, size=size))
    _grey_png(out, curvature)
    _done("curvature map", out, start)


@bake_app.command("thickness")
@guarded
def thickness_cmd(mesh: Annotated[Path, typer.Argument(help="mesh with UVs")], out: OutOpt, size: SizeOpt = 1024,
                  rays: RaysOpt = 16, seed: SeedOpt = 0, uv_origin: UvOpt = None, units_per_meter: UnitsOpt = None):
    """Thickness from inward rays: .exr in millimetres, or .png with 255 = 50 mm."""
    from ..disk_cache import cached
    from ..bake.thickness import bake_thickness
    from ..images import write_exr

    _out_file(out, (".png", ".exr"))
    start = time.perf_counter()
    m = _load_mesh(mesh, uv_origin)
    params = {"size": size, "rays": rays, "seed": seed, "uv": uv_origin}
    with _progress(f"thickness {size}x{size}") as progress:
        units, _ = cached("thickness", params, [m.positions, m.uvs, m.indices],
                          lambda: bake_thickness(m, size=size, rays=rays, seed=seed, progress=progress))
    millimetres = units / _units(units_per_meter, m, mesh) * 1000.0
    if out.suffix.lower() == ".exr":
        write_exr(out, millimetres[..., None].astype("float32"), half=False)
    else:
        _grey_png(out, millimetres / 50.0)
    _done("thickness map", out, start)


@bake_app.command("masks")
@guarded
def masks_cmd(mesh: Annotated[Path, typer.Argument(help="mesh with UVs (+Y up, facing +Z)")], out_dir: OutDirOpt,
              size: SizeOpt = 1024, rays: RaysOpt = 16, seed: SeedOpt = 0, uv_origin: UvOpt = None,
              units_per_meter: UnitsOpt = None):
    """Ear and nose translucency masks (ear-mask.png, nose-mask.png) from thickness and shape."""
    start = time.perf_counter()
    out_dir = _out_dir(out_dir)
    for kind, mask in mask_maps(mesh, uv_origin, units_per_meter, size, rays, seed).items():
        _grey_png(out_dir / f"{kind}.png", mask)
    _done("ear and nose masks in", out_dir, start)


@bake_app.command("environment")
@guarded
def environment_cmd(
    hdr: Annotated[Optional[Path], typer.Argument(help="equirectangular .hdr or .exr; none: the procedural studio")] = None,
    out_dir: OutDirOpt = Path("environment"),
):
    """The diffuse irradiance cube and the blurred, mip-mapped reflection cube."""
    from ..bake.environment import default_environment, environment_from_image, save_environment

    start = time.perf_counter()
    cubes = environment_from_image(hdr) if hdr is not None else default_environment()
    save_environment(cubes, _out_dir(out_dir))
    _done("environment cubes in", out_dir, start)


@bake_app.command("scene")
@guarded
def scene_cmd(
    mesh: Annotated[Path, typer.Argument(help="mesh with UVs (.glb/.gltf/.obj), +Y up, facing +Z")],
    out_dir: OutDirOpt,
    maps: Annotated[Optional[list[str]], typer.Option("--map", help="KIND[@srgb|@linear]=PATH, repeatable")] = None,
    uv_origin: UvOpt = None,
    units_per_meter: UnitsOpt = None,
    size: SizeOpt = 1024,
    rays: RaysOpt = 64,
    seed: SeedOpt = 0,
    environment: Annotated[Optional[Path], typer.Option("--environment", help="an HDR to bake the cubes from")] = None,
):
    """Run every bake a mesh needs and write DIR/scene.toml beside the maps."""
    from ..bake.scene_bake import bake_scene
    from ..scene.loaders import check_uv_origin
    from ..scene.maps import load_map
    from ..scene.scene import MapRequest

    if uv_origin is not None:
        check_uv_origin(uv_origin)
    if units_per_meter is not None:
        _units(units_per_meter, None, mesh)
    input_file(mesh, "mesh file")
    out_dir = _out_dir(out_dir)
    loaded = {}
    for text in maps or []:
        request = MapRequest.parse(text)
        loaded[request.kind] = load_map(request.kind, request.path, request.color_space)
    start = time.perf_counter()
    from rich.progress import BarColumn, Progress, TimeElapsedColumn

    with Progress("[progress.description]{task.description}", BarColumn(), "{task.percentage:>3.0f}%",
                  TimeElapsedColumn(), console=err, transient=True) as bar:
        def tick(label):
            task = bar.add_task(label, total=1.0)
            return lambda fraction: bar.update(task, completed=min(max(fraction, 0.0), 1.0))

        result = bake_scene(mesh, out_dir, loaded, uv_origin=uv_origin, units_per_meter=units_per_meter,
                            size=size, rays=rays, seed=seed, environment=environment, progress=tick)
    for line in result.notices:
        notice(line)
    for label, seconds in result.timings.items():
        err.print(f"  {label}: {seconds:.1f} s")
    _done("scene", result.scene_file, start)
