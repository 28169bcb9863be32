"""``dermis bake scene``: every bake a mesh needs, and a ready scene file beside the maps.

From a mesh and whatever maps the artist has, it writes into one folder:
    normal.png           detail normals combined with the height map's bump normals (§2)
    normal-blurred.png   the second, less detailed normal map of Eq. 1
    color-saturated.png  the second, saturated colour map of Eq. 1
    ao.png               ambient occlusion (§3.3)
    ear-mask.png, nose-mask.png   translucency masks from thickness and shape (§5.2)
    perspiration.png     the sweat-bead noise map (§4)
    environment/         (with an HDR) the diffuse and reflection cubes (§3.2, §4)
    scene.toml           mesh, maps (with colour spaces), units, uv origin; `bump` switched off,
                         since the bump is baked into normal.png ("combined in one normal map", §2)
Results are cached by content hash, so a second run is instant.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..images import to_unit_float, write_png
from ..scene.maps import MAP_KINDS, MapImage


@dataclass
class SceneBake:
    out_dir: Path
    scene_file: Path
    timings: dict[str, float] = field(default_factory=dict)
    notices: list[str] = field(default_factory=list)  # what the user must hear (estimated units, empty masks)


def _rgb8(image: MapImage) -> np.ndarray:
    data = image.data
    if data.dtype != np.uint8:
        data = np.clip(np.rint(to_unit_float(data) * 255), 0, 255).astype(np.uint8)
    return data[..., :3] if data.shape[2] >= 3 else np.repeat(data[..., :1], 3, axis=2)


def _grey8(values: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(values * 255.0), 0, 255).astype(np.uint8)[..., None]


def _toml_path(path: Path, base: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), base.resolve())).as_posix()


def _toml_str(text: str) -> str:
    """A quoted TOML basic string (JSON's escapes are TOML's), whatever the path holds."""
    return json.dumps(text)


def bake_scene(mesh_path: Path, out_dir: Path, maps: dict[str, MapImage], *, uv_origin: str | None,
               units_per_meter: float | None, size: int = 1024, rays: int = 64, seed: int = 0,
               environment: Path | None = None, progress: Callable[[str], Callable[[float], None]] | None = None,
               ) -> SceneBake:
    """Run every bake; ``maps`` are the artist's maps by kind (loaded, with colour spaces).

    ``units_per_meter`` None: estimated from the head (scene.units), written into the scene file, and
    announced in the result's notices, as is a mask that comes out empty (it is then not written).
    """
    from ..scene.loaders import load_mesh
    from .ao import bake_ao
    from ..disk_cache import cached
    from .masks import bake_masks
    from .normals import blur_normals, combine_normals, normal_from_height
    from .color import saturate_color
    from .perspiration import perspiration_map

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = SceneBake(out_dir, out_dir / "scene.toml")
    mesh, embedded = load_mesh(mesh_path, uv_origin, result.notices)
    maps = {**embedded, **maps}
    if units_per_meter is None:
        from ..scene.units import estimate_units_per_meter, units_notice

        units_per_meter = estimate_units_per_meter(mesh.positions)
        result.notices.append(units_notice(str(mesh_path), units_per_meter))
    geometry = [mesh.positions, mesh.uvs, mesh.indices]
    written: dict[str, tuple[str, str]] = {}  # kind -> (path in the toml, colour space)
    tick = progress or (lambda label: (lambda fraction: None))

    def timed(label, fn):
        start = time.perf_counter()
        value = fn()
        result.timings[label] = time.perf_counter() - start
        return value

    # the artist's own maps that need no bake are referenced where they are
    for kind, image in maps.items():
        if kind in MAP_KINDS and not Path(image.source).is_file():
            # embedded (glTF) textures: write them out so the scene file can name them
            target = out_dir / f"{kind}.png"
            write_png(target, image.data)
            written[kind] = (target.name, image.color_space)
        elif kind in MAP_KINDS:
            written[kind] = (_toml_path(Path(image.source), out_dir), image.color_space)

    # §2: detail normals combined with the bump normals of the height map, in one map
    if "height" in maps or "normal" in maps:
        def normals():
            detail = _rgb8(maps["normal"]) if "normal" in maps else None
            if "height" not in maps:
                return detail
            height = to_unit_float(maps["height"].data)[..., 0]
            if detail is not None and height.shape != detail.shape[:2]:
                from PIL import Image

                height = np.asarray(Image.fromarray(height).resize((detail.shape[1], detail.shape[0]),
                                                                   Image.Resampling.BILINEAR))
            bump = normal_from_height(height, strength=12.0)
            return bump if detail is None else combine_normals(detail, bump)
        combined, _ = timed("normal", lambda: cached("normal", {}, [maps[k].data for k in ("normal", "height") if k in maps],
                                                     normals))
        write_png(out_dir / "normal.png", combined)
        written["normal"] = ("normal.png", "linear")
        radius = max(combined.shape[0] / 128.0, 1.0)
        blurred, _ = timed("normal-blurred", lambda: cached("blur-normals", {"r": radius}, [combined],
                                                            lambda: blur_normals(combined, radius)))
        write_png(out_dir / "normal-blurred.png", blurred)
        written["normal-blurred"] = ("normal-blurred.png", "linear")
    if "color" in maps:
        color = _rgb8(maps["color"])
        saturated, _ = timed("color-saturated", lambda: cached("saturate", {"a": 0.6}, [color],
                                                               lambda: saturate_color(color, 0.6)))
        write_png(out_dir / "color-saturated.png", saturated)
        written["color-saturated"] = ("color-saturated.png", "srgb")

    ao, _ = timed("ao", lambda: cached("ao", {"size": size, "rays": rays, "seed": seed}, geometry,
                                       lambda: bake_ao(mesh, size=size, rays=rays, seed=seed, progress=tick("ambient occlusion"))))
    write_png(out_dir / "ao.png", _grey8(ao))
    written["ao"] = ("ao.png", "linear")
    masks, _ = timed("masks", lambda: cached(
        "masks", {"size": size, "rays": max(rays // 4, 8), "seed": seed, "units": units_per_meter}, geometry,
        lambda: np.stack([m for _, m in sorted(bake_masks(mesh, units_per_meter, size=size, rays=max(rays // 4, 8),
                                                           seed=seed, progress=tick("ear and nose masks")).items())])))
    from .masks import EMPTY_MASK, empty_mask_notice

    for kind, mask in zip(("ear-mask", "nose-mask"), masks):
        if not mask.max() >= EMPTY_MASK:
            result.notices.append(empty_mask_notice(kind, units_per_meter))
            continue
        write_png(out_dir / f"{kind}.png", _grey8(mask))
        written[kind] = (f"{kind}.png", "linear")
    from .curvature import bake_curvature

    curvature, _ = timed("curvature", lambda: cached("curvature", {"size": size, "units": units_per_meter},
                                                     [mesh.positions, mesh.normals, mesh.uvs, mesh.indices],
                                                     lambda: bake_curvature(mesh, units_per_meter, size=size)))
    write_png(out_dir / "curvature.png", _grey8(curvature))
    written["curvature"] = ("curvature.png", "linear")
    if "perspiration" not in maps:
        noise = timed("perspiration", lambda: perspiration_map(max(size // 2, 64), seed))
        write_png(out_dir / "perspiration.png", _grey8(noise))
        written["perspiration"] = ("perspiration.png", "linear")

    env_line = ""
    if environment is not None:
        from .environment import environment_from_image, save_environment

        cubes = timed("environment", lambda: environment_from_image(environment))
        save_environment(cubes, out_dir / "environment")
        env_line = 'environment = "environment"\n'

    lines = [
        "# Made by `dermis bake scene`; render it with `dermis render` on this file.",
        f'mesh = {_toml_str(_toml_path(mesh_path, out_dir))}',
        f'uv_origin = "{uv_origin or ("bottom-left" if Path(mesh_path).suffix.lower() == ".obj" else "top-left")}"',
        f"units_per_meter = {units_per_meter:g}",
        env_line.rstrip(),
        "",
        "[maps]",
        *[f'{kind} = {{ path = {_toml_str(path)}, color_space = "{space}" }}' for kind, (path, space) in sorted(written.items())],
        "",
        *(["[techniques]", "bump = false  # the height map's bump is baked into normal.png", ""] if "height" in maps else []),
    ]
    text = "\n".join(line for line in lines if line is not None)
    from ..images import atomic_path

    with atomic_path(result.scene_file) as tmp:
        tmp.write_text(text)
    return result
