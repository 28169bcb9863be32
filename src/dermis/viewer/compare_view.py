"""The viewer's compare mode: two configurations of the same scene from the same camera, split by a
draggable divider or side by side, or the real-time image against the stored path-traced reference.

Side A is what the viewer shows (its parameters, switches and layer); side B is A changed in one way:
the other look of params.SHADINGS, one technique switched the other way, another layer, a look file
(dermis.look), or, for a canonical scene, the path tracer's reference (and on request its FLIP map
against A, with the mean in the panel).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import DermisError
from ..params import SHADING_NAMES, Params

KINDS = ("off", "look", "technique", "layer", "look file", "reference")
KIND_DOCS = {
    "off": "one image",
    "look": "the other side in another look (params.SHADINGS): the paper's techniques or the skin's own optics",
    "technique": "the other side with one technique switched the other way",
    "layer": "the other side shows another layer",
    "look file": "the other side in a saved look file",
    "reference": "the stored path-traced reference of this canonical scene, at its camera and size",
}
LAYOUTS = ("split", "side by side")
MIN_DIVIDER, MAX_DIVIDER = 0.02, 0.98


@dataclass
class Side:
    """One side's configuration and the label drawn over it."""

    params: Params
    layer: str
    label: str


@dataclass
class CompareView:
    """What compare mode shows; changed only through the viewer's set_compare and set_divider."""

    kind: str = "off"
    layout: str = "split"
    divider: float = 0.5  # split: where A ends, a fraction of the image's width
    shading: str = "physical"
    technique: str = "sss"
    layer: str = "diffuse"
    look: object = None  # the read look file (dermis.look.Look)
    show_flip: bool = False  # reference: side B is the FLIP map of A against the reference
    flip_mean: float | None = None  # reference: HDR-FLIP of A against it over its covered pixels
    labels: tuple[str, str] = ("", "")
    images: tuple = field(default=(), repr=False)  # the last two sides rendered, (H, W, 4) uint8

    @property
    def on(self) -> bool:
        return self.kind != "off"

    def sides(self, params: Params, layer: str) -> tuple[Side, Side]:
        """A (the viewer's own configuration) and B (A changed as this mode says)."""
        a = Side(params, layer, self._label_a(params, layer))
        b_params = params.copy()
        b_layer = layer
        if self.kind == "look":
            b_params.apply_shading(self.shading)
            label = f"{self.shading} look"
        elif self.kind == "technique":
            on = not params.enabled(self.technique)
            b_params.set_technique(self.technique, on)
            label = f"{self.technique} {'on' if on else 'off'}"
        elif self.kind == "layer":
            b_layer = self.layer
            label = f"layer {self.layer}"
        elif self.kind == "look file":
            if self.look is None:
                raise DermisError("compare: load a look file first")
            self.look.apply(b_params)
            label = f"look {self.look.source}"
        else:
            raise DermisError(f"compare mode '{self.kind}' has no second configuration")
        return a, Side(b_params, b_layer, label)

    def _label_a(self, params: Params, layer: str) -> str:
        if self.kind == "technique":
            return f"{self.technique} {'on' if params.enabled(self.technique) else 'off'}"
        if self.kind == "layer":
            return f"layer {layer}"
        for name in SHADING_NAMES:  # the look A is in, if it is one of them as it stands
            probe = params.copy()
            probe.apply_shading(name)
            if probe.techniques() == params.techniques():
                return f"{name} look"
        return "this look"

    def compose(self) -> np.ndarray:
        """The two sides as one image: split at the divider, or side by side."""
        a, b = self.images
        if self.layout == "side by side":
            return np.concatenate([a, b], axis=1)
        x = split_column(a.shape[1], self.divider)
        out = a.copy()
        out[:, x:] = b[:, x:]
        return out


def split_column(width: int, divider: float) -> int:
    """The first column of side B in a split image ``width`` wide."""
    return int(round(min(MAX_DIVIDER, max(MIN_DIVIDER, divider)) * width))


@dataclass
class ReferenceSide:
    """A canonical scene as `dermis compare` renders it, with its stored path-traced reference."""

    name: str
    scene: object  # the real-time side's scene (reference.compare.realtime_scene)
    environment: object  # the real-time side's environment (black where the reference has none)
    shadow_size: int
    image: np.ndarray  # (H, W, 4) linear, the reference
    scale: float  # one display exposure for both sides (reference.compare.display_scale)

    @property
    def size(self) -> tuple[int, int]:
        return self.image.shape[1], self.image.shape[0]

    @cached_property
    def reference_pixels(self) -> np.ndarray:
        """The reference as the comparison shows it (made once)."""
        return self.pixels(self.image)

    def pixels(self, linear: np.ndarray) -> np.ndarray:
        """A linear image as the comparison shows it: times the shared exposure, sRGB, opaque."""
        from ..reference.compare import to_png_pixels

        rgb = to_png_pixels(linear, self.scale)
        return np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)

    def flip(self, linear: np.ndarray) -> tuple[float, np.ndarray]:
        """HDR-FLIP of ``linear`` against the reference: its mean over covered pixels, and its map in magma."""
        from ..reference.compare import coverage, flip_map, magma

        error = flip_map(linear, self.image)
        mask = coverage(self.image)
        mean = float(error[mask].mean()) if mask.any() else float(error.mean())
        rgb = magma(error)
        return mean, np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 255, np.uint8)], axis=2)


def reference_side(name: str, given=None) -> ReferenceSide:
    """The canonical scene ``name`` and its stored reference, set up as `dermis compare` sets them, with
    what is ``given`` for this render (a dermis.settings.RenderSettings) over the comparison's conditions."""
    from ..reference import compare as cmp
    from ..reference import scenes

    canonical = scenes.build(name)
    reference = cmp.read_reference(cmp.stored_reference_path(name), name)
    scene, cubes, _ = cmp.realtime_side(canonical.scene, reference.meta, given)
    return ReferenceSide(name, scene, cubes, canonical.shadow_size, reference.image, cmp.display_scale(reference.image))
