"""Face-parsing labels: the id table, and the default head's label map in its UV space.

The names follow CelebAMask-HQ (and LaPa, which shares them) where they apply, with the two sides of
a pair in one id, as the default head's regions are: CelebAMask-HQ's ``l_eye``/``r_eye`` are ``eyes``,
``l_brow``/``r_brow`` ``brows``, ``u_lip``/``l_lip`` ``lips``, ``l_ear``/``r_ear`` ``ears``; ``mouth`` is
its inner mouth (on the default head's closed mouth, the line where the lips meet; LaPa's "inner
mouth"). Accessories (glasses, hats, earrings, necklaces, cloth) have no id: dermis draws skin only.
A dataset that needs the sides apart splits them by the sign of x (the subject's left is +X).

The default head's map is thresholded from the soft region masks its maps are painted from
(dermis.scene.default_head_maps), so a label lies exactly where the red of the lips or the lash line is.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import DermisError

LABELS: tuple[str, ...] = ("background", "skin", "nose", "eyes", "brows", "lips", "ears", "neck", "mouth", "hair")
LABEL_IDS = {name: i for i, name in enumerate(LABELS)}
ABSENT_ON_DEFAULT_HEAD = ("hair",)  # the default head is bald

# Where regions overlap, the first listed wins (the mouth's line runs inside the lips, the lids' and the
# brows' edges touch the skin round them); "skin" is every other texel of the head's island.
PRIORITY = (("eyes", ("lids", "lash")), ("brows", ("brows",)), ("mouth", ("mouth_line",)), ("lips", ("lips",)),
            ("nose", ("nose", "nostrils")))
THRESHOLD = 0.5  # a region holds a texel where its soft mask is above this


def _island_texels(size: int) -> tuple[np.ndarray, np.ndarray]:
    """(S, S) booleans: texels that cover any part of the head's island, and of an ear's island.

    Any part, not the centre: a texture coordinate just inside an island's edge reads its nearest texel,
    which must carry the island's label, not the background's."""
    from .default_head_geometry import EAR_ISLANDS, HEAD_V_EXTENT

    lo, hi = np.arange(size) / size, (np.arange(size) + 1) / size
    head_rows = lo < HEAD_V_EXTENT
    head = np.repeat(head_rows[:, None], size, axis=1)
    ear = np.zeros((size, size), bool)
    for u0, v0, u1, v1 in EAR_ISLANDS.values():
        rows, cols = (hi > v0) & (lo < v1), (hi > u0) & (lo < u1)
        ear |= rows[:, None] & cols[None, :]
    return head, ear & ~head


def _neck_plane() -> tuple[float, float]:
    """(a, b) of the plane y = a + b z through the chin's bottom and the jaw's angles: the neck is below it."""
    from .default_head_landmarks import landmark_targets

    targets = landmark_targets()
    chin, jaw = targets["chin"], 0.5 * (targets["left_jaw_angle"] + targets["right_jaw_angle"])
    b = (jaw[1] - chin[1]) / (jaw[2] - chin[2])
    return float(chin[1] - b * chin[2]), float(b)


def _label_map(size: int) -> np.ndarray:
    from .default_head import sample_head_grid
    from .default_head_geometry import MAP_GRID_REFINE
    from .default_head_maps import _regions, _Texels

    t = _Texels(size, sample_head_grid(MAP_GRID_REFINE))
    # a constant hair density: the brows' whole band, not the hair-by-hair speckle the colour map gets
    regions = _regions(t, np.ones((1, 1, 5), np.float32))
    head, ear = (island.ravel() for island in _island_texels(size))
    a, b = _neck_plane()
    ids = np.full(size * size, LABEL_IDS["background"], np.uint8)
    ids[head] = LABEL_IDS["skin"]
    ids[head & (t.y < a + b * t.z)] = LABEL_IDS["neck"]
    for label, names in reversed(PRIORITY):  # the first listed is painted last, over the rest
        inside = np.logical_or.reduce([regions[name] > THRESHOLD for name in names])
        ids[head & inside] = LABEL_IDS[label]
    ids[ear] = LABEL_IDS["ears"]
    return ids.reshape(size, size, 1)


def default_head_label_map(size: int = 512) -> np.ndarray:
    """(size, size, 1) uint8 label ids (LABELS) of the default head, in its UV space (row 0 at the top),
    kept in dermis' disk cache."""
    from ..disk_cache import cached

    if int(size) != size or size < 16:
        raise ValueError(f"size must be a whole number of texels, at least 16; got {size!r}")
    ids, _ = cached("default-head-labels", {"size": int(size)}, (), lambda: _label_map(int(size)))
    return ids


def label_ids(data: np.ndarray, where) -> np.ndarray:
    """An image's label ids as (H, W, 1) uint8: one 8-bit channel, or grey colour channels (the first
    taken; alpha ignored); one line naming ``where`` for anything else or an id past LABELS."""
    if data.dtype != np.uint8:
        raise DermisError(f"{where}: the labels image is {data.dtype.itemsize * 8}-bit; save the label ids as an "
                          "8-bit greyscale PNG")
    colour = data[..., :3] if data.shape[2] >= 3 else data[..., :1]
    if not (colour == colour[..., :1]).all():
        raise DermisError(f"{where}: the labels image is in colour; save the label ids as an 8-bit greyscale PNG "
                          "(a palette image's colours are not its ids)")
    ids = np.ascontiguousarray(data[..., :1])
    top = int(ids.max())
    if top >= len(LABELS):
        raise DermisError(f"{where}: label id {top} is not one of the {len(LABELS)} labels (0 to {len(LABELS) - 1}: "
                          f"{', '.join(LABELS)})")
    return ids


def read_label_map(path):
    """A labels image (8-bit grey PNG of LABELS ids, in the mesh's UV space) as a MapImage of kind "labels"."""
    from ..images import read_image
    from .maps import MapImage

    path = Path(path)
    return MapImage("labels", label_ids(read_image(path), path), "linear", str(path))
