"""The ``edge`` scene: a profile measured where a millimetre is several pixels.

A flat plate of skin (60 x 40 mm, 20 mm thick: semi-infinite for the profile's reach) faces the
camera; one directional light falls on it from the left, 70 degrees from its normal, and a thin
opaque black blade 20 mm above the plate, out of the camera's view, shadows its left half with a
straight edge along y at x = 0. The light is that low so the boundary's specular, whose mirror
direction then lies 70 degrees off the camera's, is a few per cent of the light the camera gets
(at 45 degrees a quarter of blue's, and it varies across the plate with the view angle). Rendered
at 288 x 192 pixels, a millimetre is 4.4 pixels; the real-time side draws its shadow map at 4096
(``SHADOW_SIZE``: the edge then is a tenth of a millimetre sharp, so what is measured is the
scattering, not the shadow map's texels). Light scatters under the skin across the edge: the
picture across it, averaged along it, is the profile's edge response (dermis.optics.edge), red
reaching furthest into the shadow.

:func:`edge_response` reads that response from an image: each column's mean over the rows within
``ROWS_MM`` of the plate's middle, divided by the lit plateau ``PLATEAU_MM`` from the edge (so it
compares the shape of the scattering, not the brightness, which the other metrics measure), at the
columns' x on the plate in mm. :func:`edge_error` is the energy-weighted difference over
``WINDOW_MM`` either side: sum |E - E_ref| / sum E_ref per channel.
"""

from __future__ import annotations

import math

import numpy as np

from ..scene.lights import Light
from .shapes import simple_scene, slab_mesh

PLATE_MM = (60.0, 40.0, 20.0)  # x, y, thickness
LIGHT_ANGLE_DEG = 70.0  # from the plate's normal, from the left
BLADE_HEIGHT_MM = 20.0  # above the plate
# the blade's right edge sits where the light past it meets the plate at x = 0; it reaches far enough
# left to shadow all of the plate's left half, its side face included
BLADE_X_MM = (-160.0, -BLADE_HEIGHT_MM * math.tan(math.radians(LIGHT_ANGLE_DEG)))
SIZE = (288, 192)
SPP = 2048  # ~4 min on 2 cores (scalar_rgb); a column averages 89 rows: its noise 2-3 % (stated in the results)
SHADOW_SIZE = 4096
WINDOW_MM = 10.0  # the response compared over -10..10 mm
ROWS_MM = 10.0  # rows within 10 mm of the plate's middle averaged (away from its top and bottom sides)
PLATEAU_MM = (12.0, 16.0)  # the lit side's full light, to normalise by (the plate's right side is at 30 mm)
_a = math.radians(LIGHT_ANGLE_DEG)
LIGHT = Light("directional", (-math.sin(_a), 0.0, math.cos(_a)), (1.0, 1.0, 1.0), 2.5, True, "camera")


def plate_mesh():
    w, h, t = (v / 1000.0 for v in PLATE_MM)
    return slab_mesh(size=w, thickness=(t, t), height=h)


def blade() -> tuple[np.ndarray, np.ndarray]:
    """The blade: one quad at the blade's height, covering x in BLADE_X_MM and all of the plate's y."""
    x0, x1 = (v / 1000.0 for v in BLADE_X_MM)
    y = PLATE_MM[1] / 1000.0
    z = BLADE_HEIGHT_MM / 1000.0
    positions = np.array([(x0, -y, z), (x1, -y, z), (x1, y, z), (x0, y, z)], np.float32)
    return positions, np.array([(0, 1, 2), (0, 2, 3)], np.uint32)


def edge_scene():
    """The scene (metres), with the plate's uniform colour map of skin1's albedo and the blade as an occluder."""
    from dataclasses import replace

    scene = simple_scene(plate_mesh(), "canonical edge plate", thin=False)
    # the shadow lookup's normal offset moves a 70-degree shadow's edge by offset x tan(70): 0.2 mm at
    # the default 1.5 texels; 0.5 keeps it where the geometry puts it (the path tracer's) to 0.05 mm,
    # and is still enough against acne on the flat plate (0.25 is not: every other column 5 % darker)
    scene.params["shadow_bias"] = 0.5
    return replace(scene, lights=(LIGHT,), occluders=(blade(),))


def plate_coordinates_mm(camera, size) -> tuple[np.ndarray, np.ndarray]:
    """(x of each column, y of each row) where the pixel centres' rays meet the plate's face z = 0, mm."""
    w, h = size
    view_proj = camera.projection_matrix(w / h) @ camera.view_matrix()
    inverse = np.linalg.inv(view_proj)

    def hit(ndc_x, ndc_y):
        near = inverse @ np.array([ndc_x, ndc_y, -1.0, 1.0])
        far = inverse @ np.array([ndc_x, ndc_y, 1.0, 1.0])
        a, b = near[:3] / near[3], far[:3] / far[3]
        t = -a[2] / (b[2] - a[2])
        return (a + t * (b - a)) * 1000.0

    xs = np.array([hit((c + 0.5) / w * 2 - 1, 0.0)[0] for c in range(w)])
    ys = np.array([hit(0.0, 1 - (r + 0.5) / h * 2)[1] for r in range(h)])  # row 0 at the top
    return xs, ys


def edge_response(image: np.ndarray, camera, size) -> tuple[np.ndarray, np.ndarray]:
    """(x in mm (n,), the response (n, 3)) of an (H, W, >=3) linear image, row 0 at the top."""
    xs, ys = plate_coordinates_mm(camera, size)
    rows = np.abs(ys) <= ROWS_MM
    columns = np.asarray(image, np.float64)[rows, :, :3].mean(axis=0)
    plateau = (xs >= PLATEAU_MM[0]) & (xs <= PLATEAU_MM[1])
    full = columns[plateau].mean(axis=0)
    window = np.abs(xs) <= WINDOW_MM
    return xs[window], columns[window] / np.maximum(full, 1e-12)


def edge_error(response: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Energy-weighted error per channel: sum |E - E_ref| / sum E_ref over the window."""
    return np.abs(response - reference).sum(axis=0) / np.maximum(reference.sum(axis=0), 1e-12)


def theoretical_response(x_mm: np.ndarray, medium) -> np.ndarray:
    """The edge response of the real-time profile (Burley's with its fitted length, optics.edge)."""
    from ..optics.burley import profile_per_mm2
    from ..optics.edge import edge_response as response
    from ..optics.transmittance import skin_shape_length_mm

    d_mm = skin_shape_length_mm(medium)
    return response(np.asarray(x_mm, np.float64), lambda r: profile_per_mm2(np.maximum(r, 1e-5), 1.0, d_mm))


EDGE_PLOT_MODES = ("lambert+shadows", "pre-integrated", "pre-integrated+penumbra", "texture-space", "separable-sss",
                   "texture-space-gaussians")


def plot_edge(edge: dict, errors: dict, path, modes=EDGE_PLOT_MODES) -> None:
    """The edge response per channel: the path tracer's (dots), the profile's, and each mode's (lines)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.asarray(edge["x_mm"])
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.0), constrained_layout=True)
    for c, ax in enumerate(axes):
        ax.plot(x, np.asarray(edge["reference"])[:, c], "o", ms=2.5, color="k", label="path tracer")
        ax.plot(x, np.asarray(edge["profile"])[:, c], ":", color="0.4", label="the profile's (optics.edge)")
        for mode in modes:
            if mode in edge["modes"]:
                ax.plot(x, np.asarray(edge["modes"][mode])[:, c],
                        label=f"{mode}: {errors[mode][c] * 100:.1f} %")
        ax.set_xlabel("x across the shadow's edge (mm)")
        ax.set_ylabel("light / the lit plateau")
        ax.set_title(f"channel {'RGB'[c]}")
        ax.set_ylim(-0.02, 1.1)
        ax.legend(fontsize=7, loc="upper left")
    fig.savefig(str(path), dpi=110)
    plt.close(fig)
