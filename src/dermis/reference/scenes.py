"""The canonical scenes the real-time techniques are measured on, built in code (no data files).

Four shapes, each under three lights, named ``SHAPE-LIGHT`` (for example ``sphere-back``), and the
``edge`` scene (reference.edge_scene: a plate half in a blade's shadow, where a profile is measured):

* ``sphere``: a ball of skin 6 cm across: how light bleeds past the terminator on a curved surface.
* ``slab``: a flat plate of skin 6 x 6 cm facing the camera, 1 mm thick at its left edge and 5 mm
  at its right (a wedge): light transmitted through thin skin, like an ear lit from behind.
* ``head``: the embedded default head (``dermis.scene.scene.load_scene()``).
* ``lee-perry-smith``: the real head scan through ``examples/lee-perry-smith.toml`` (which reads
  ``../shared``); only where the scan is present (:func:`available_names`).

Lights are one directional light each, in camera space so they read the same from every view
(x right, y up, z toward the viewer): ``front`` from the camera, ``side`` from the right and a
little in front (76 degrees from the view), ``back`` from behind, to the right and above (148
degrees from the view: a crescent of the ball and the head's right cheek and ear catch it). The environment is black (no light
other than the one lamp), on both the path-traced and the real-time side: see docs/accuracy.md.

The sphere and the slab carry a uniform colour map of skin1's own albedo (the path tracer's medium is
then skin1 itself); the slab, every part of which is as thin as an ear, also ear and
nose masks of 1 for Eq. 3-4's translucency (the sphere has none: a 6 cm ball is not thin); the
heads keep their own maps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DermisError
from ..scene.lights import Light
from . import edge_scene
from .scene_names import EDGE, LIGHTINGS, SHAPES, all_names  # noqa: F401  (the scenes' public names)
from .shapes import simple_scene, slab_mesh, sphere_mesh

REPO_ROOT = Path(__file__).resolve().parents[3]
LPS_SCENE_FILE = REPO_ROOT / "examples" / "lee-perry-smith.toml"

# The heads at 192 x 192 (96 x 96 until the diffusion passes), the same samples per pixel: a pixel at
# the head's centre is 1.9 mm of the default head where it was 3.9, 2.7 mm of the scan where it was 5.4
# (their busts fill the frame); the edge scene is where a millimetre is several pixels
HEAD_SIZE = (192, 192)
# The scan's medium, inverted from its bright map (albedo 0.74, 0.43, 0.36 at the 99th percentile), absorbs
# little: its paths are about 4x as long as skin1's, so 2048 samples (was 4096) take as long as before and
# leave about 1.4x the noise; the noise-free rel. RMSE* is unbiased whatever the count
LPS_SPP = 2048
HEAD_WHY = ("192x192 (was 96x96, the same samples per pixel): a pixel 1.9 mm of the default head (3.9 before), "
            "2.7 mm of the scan (5.4), so the diffusion passes' few millimetres begin to show; the medium inverted "
            "from the colour map's albedo (optics.skin_albedo.reference_medium: skin1's sigma_t' at the Rd of the map's "
            "99th percentile; was skin1's own Rd x the map over that percentile), so the skin is the scanned person's colour")


def _unit(v) -> tuple[float, float, float]:
    v = np.asarray(v, np.float64)
    return tuple(float(x) for x in v / np.linalg.norm(v))


# One light each, in camera space; intensities as the `front` and `backlit` presets.
LIGHT_RIGS: dict[str, tuple[Light, ...]] = {
    "front": (Light("directional", (0.0, 0.0, 1.0), (1.0, 1.0, 1.0), 2.5, True, "camera"),),
    "side": (Light("directional", _unit((1.0, 0.2, 0.25)), (1.0, 1.0, 1.0), 2.5, True, "camera"),),
    "back": (Light("directional", _unit((0.45, 0.3, -0.84)), (1.0, 1.0, 1.0), 4.0, True, "camera"),),
}


@dataclass(frozen=True)
class CanonicalScene:
    """A named scene with the settings its stored reference was made with."""

    name: str
    shape: str
    lighting: str
    scene: object  # dermis.scene.scene.Scene
    environment: str = "none"  # the light besides the lamps: "none" (black) or "studio"
    size: tuple[int, int] = (64, 64)  # of the stored reference
    spp: int = 4096  # samples per pixel of the stored reference
    shadow_size: int = 1024  # the real-time side's shadow maps
    why: str = ""  # why the stored reference is made as it is (written into its header)


def lps_available() -> bool:
    if not LPS_SCENE_FILE.is_file():
        return False
    import tomllib

    with LPS_SCENE_FILE.open("rb") as f:
        mesh = tomllib.load(f).get("mesh", "")
    return (LPS_SCENE_FILE.parent / mesh).is_file()


def available_names() -> list[str]:
    """The canonical scenes that can be built here (the real head needs ../shared)."""
    return [n for n in all_names() if not n.startswith("lee-perry-smith") or lps_available()]


def split_name(name: str) -> tuple[str, str]:
    if name == EDGE:
        return EDGE, EDGE
    for shape in SHAPES:
        for light in LIGHTINGS:
            if name == f"{shape}-{light}":
                return shape, light
    raise DermisError(f"unknown canonical scene '{name}'; known: {', '.join(all_names())}")


def is_canonical(name: str) -> bool:
    try:
        split_name(str(name))
    except DermisError:
        return False
    return True


def build(name: str) -> CanonicalScene:
    """Build the canonical scene ``SHAPE-LIGHT``."""
    from dataclasses import replace

    from ..scene.scene import load_scene

    shape, lighting = split_name(name)
    if shape == EDGE:
        return CanonicalScene(name, shape, lighting, replace(edge_scene.edge_scene(), source="edge (canonical edge plate)"),
                              "none", edge_scene.SIZE, edge_scene.SPP, edge_scene.SHADOW_SIZE,
                              "a profile measured across a shadow's edge at 4.4 pixels per millimetre")
    if shape == "sphere":
        scene, size, spp = simple_scene(sphere_mesh(), "canonical skin sphere", thin=False), (64, 64), 8192
    elif shape == "slab":
        scene, size, spp = simple_scene(slab_mesh(), "canonical skin slab", thin=True), (64, 64), 6144
    elif shape == "head":
        scene, size, spp = load_scene(), HEAD_SIZE, 6144
    else:
        if not lps_available():
            raise DermisError(f"{LPS_SCENE_FILE}: the real head scan (../shared/assets/lee-perry-smith) is not here")
        scene, size, spp = load_scene(LPS_SCENE_FILE), HEAD_SIZE, LPS_SPP
    scene = replace(scene, lights=LIGHT_RIGS[lighting], source=f"{name} ({scene.source})")
    why = {"head": HEAD_WHY, "lee-perry-smith": f"{HEAD_WHY}; {LPS_SPP} spp (was 4096): the map's medium absorbs little, "
           "its paths are about 4x as long"}.get(shape, "")
    return CanonicalScene(name, shape, lighting, scene, "none", size, spp, why=why)
