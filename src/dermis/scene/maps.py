"""Map kinds: every texture the skin shader can read, with its colour space.

This table is the one place a kind is named; the scene loader, the renderer's
texture units and ``dermis info`` all read it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import DermisError
from ..user_paths import kind_of

if TYPE_CHECKING:  # numpy waits for the first map read: `dermis info` lists the kinds without it
    import numpy as np

SRGB = "srgb"
LINEAR = "linear"
COLOR_SPACES = (SRGB, LINEAR)


@dataclass(frozen=True)
class MapKind:
    name: str
    color_space: str  # default colour space of files of this kind
    neutral: tuple[float, ...]  # value used when the scene has no such map (in linear light)
    doc: str


MAP_KINDS: dict[str, MapKind] = {
    k.name: k
    for k in (
        MapKind("color", SRGB, (0.56, 0.38, 0.30), "unshaded skin colour (albedo), paper §3.1"),
        MapKind("normal", LINEAR, (0.5, 0.5, 1.0), "tangent-space detail normal map, +Y (green) up, paper §2"),
        MapKind("height", LINEAR, (0.5,), "grey height map for bump mapping and parallax, paper §2"),
        MapKind("specular", LINEAR, (0.25,), "oiliness: scales the specular term, paper §4"),
        MapKind("roughness", LINEAR, (0.5,), "the paper's diffuse map: diffuse roughness, paper §3.1"),
        MapKind("ao", LINEAR, (1.0,), "ambient occlusion, 1 = unoccluded, paper §3.3"),
        MapKind("sss", SRGB, (0.80, 0.25, 0.15), "subsurface-scattering colour, paper §5.1"),
        MapKind("ear-mask", LINEAR, (0.0,), "where the ears are thin enough to glow, paper §5.2"),
        MapKind("nose-mask", LINEAR, (0.0,), "where the nose is thin enough to glow, paper §5.2"),
        MapKind("normal-blurred", LINEAR, (0.5, 0.5, 1.0), "second, less detailed normal map for Eq. 1, paper §3.2"),
        MapKind("color-saturated", SRGB, (0.60, 0.30, 0.22), "second, saturated colour map for Eq. 1, paper §3.2"),
        MapKind("perspiration", LINEAR, (0.0,), "noise map of sweat beads, paper §4"),
        MapKind("curvature", LINEAR, (0.0,), "surface curvature / 1 per mm (dermis bake curvature), for the "
                "pre-integrated diffuse; without it, curvature comes from screen derivatives"),
        MapKind("wrinkles", LINEAR, (0.5, 0.5, 1.0), "tangent-space normal map of the expressions' folds along "
                "Langer's lines (as `normal`), shown where the wrinkle mask times the expressions' weights is"),
        MapKind("wrinkle-mask", LINEAR, (0.0, 0.0, 0.0, 0.0), "RGBA: where the folds of each wrinkle region are "
                "(dermis.animation.expressions.WRINKLE_REGIONS: forehead, glabella, crow's feet, nasolabial)"),
        MapKind("blood-mask", LINEAR, (0.0, 0.0, 0.0, 0.0), "RGBA: where each blood region's haemoglobin changes "
                "with the expressions (dermis.animation.expressions.BLOOD_REGIONS), Jimenez et al. 2010"),
    )
}


@dataclass(frozen=True)
class MapImage:
    """One map's pixels as stored (uint8/uint16/float32, (H, W, C), row 0 at the top)."""

    kind: str
    data: np.ndarray
    color_space: str
    source: str  # file path, or a description for generated maps

    @property
    def size(self) -> tuple[int, int]:
        return int(self.data.shape[1]), int(self.data.shape[0])


def map_kind(name: str, where: str | None = None) -> MapKind:
    try:
        return MAP_KINDS[name]
    except KeyError:
        known = ", ".join(MAP_KINDS)
        prefix = f"{where}: " if where else ""
        raise DermisError(f"{prefix}unknown map kind '{name}'; known kinds: {known}") from None


def check_color_space(space: str, where: str) -> str:
    if space not in COLOR_SPACES:
        raise DermisError(f"{where}: colour space '{space}' is not one of {', '.join(COLOR_SPACES)}")
    return space


@dataclass(frozen=True)
class MapRequest:
    """A map asked for by the user: ``--map KIND[@SPACE]=PATH`` or a scene file's [maps] entry."""

    kind: str
    path: Path
    color_space: str | None = None

    @classmethod
    def parse(cls, text: str) -> "MapRequest":
        if "=" not in text:
            raise DermisError(f"--map '{text}': write it as KIND=PATH or KIND@srgb=PATH, for example color=albedo.png")
        key, path = text.split("=", 1)
        kind, _, space = key.partition("@")
        map_kind(kind.strip(), "--map")
        return cls(kind.strip(), Path(path.strip()), check_color_space(space.strip(), f"--map {kind}") if space else None)


def load_map(kind: str, path: str | Path, color_space: str | None = None,
             notices: list[str] | None = None) -> MapImage:
    """Read one map file; ``color_space`` defaults to the kind's; the decoder's warnings go to ``notices``."""
    import numpy as np

    from ..images import read_image

    spec = map_kind(kind)
    space = check_color_space(color_space or spec.color_space, f"map '{kind}'")
    path = Path(path)
    if kind_of(path, f"'{kind}' map") == "missing":
        raise DermisError(f"{path}: the '{kind}' map file does not exist; check the path in the scene or --map")
    data = read_image(path, notices)
    if data.dtype.kind == "f" and not np.isfinite(data).all():
        raise DermisError(f"{path}: the '{kind}' map contains NaN or infinite values")
    if len(spec.neutral) == 3 and data.shape[2] < 3:  # a grey (or grey and alpha) file of a colour kind
        data = np.ascontiguousarray(np.repeat(data[..., :1], 3, axis=2))
    if len(spec.neutral) == 4 and data.shape[2] < 4:  # a region mask with fewer regions: the rest are none
        data = np.ascontiguousarray(np.concatenate(
            [data, np.zeros((*data.shape[:2], 4 - data.shape[2]), data.dtype)], axis=2))
    return MapImage(kind, data, space, str(path))
