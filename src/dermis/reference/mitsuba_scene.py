"""A dermis scene as a Mitsuba 3 scene: the same mesh, camera, lights and colour map, with real
subsurface scattering, path traced into a reference image.

What the path tracer sees:

* **Skin**: a rough dielectric boundary (Beckmann, ``roughness`` = 0.3, eta = 1.4 outside-in)
  around a homogeneous medium, isotropic phase, sigma_s = sigma_s' (similarity), in the scene's units
  (``scene.units_per_meter``). The medium scatters as the colour map says
  (optics.skin_albedo.reference_medium): the scene's measured skin's sigma_t' (``scene.skin``, skin1
  unless its file says), with the reduced albedo whose total diffuse reflectance Rd is the map's 99th
  percentile in linear light. The mesh is closed for the volume (:func:`close_mesh`): open boundaries
  (a head's cut neck or bust) are capped, and shells that overlap (the default head's ears sink into
  the head) lose the triangles buried inside one another, so the medium is one connected volume.
* **Colour map**: the rest of its variation, as a pigment filter in the boundary. The boundary's
  transmission is multiplied by sqrt(m(uv)) (Mitsuba's ``specular_transmittance``), m the map over
  that percentile, clipped to 1 (optics.skin_albedo.albedo_modulation), so light that enters and
  leaves through skin of modulation m is filtered by m: the skin reflects Rd x m, the map itself, as
  the physical look takes it (the compare harness hands the real-time side Rd x m).
* **Camera**: exactly the real-time one, ``frame_box`` of the mesh's bounds (what
  ``Renderer(scene, size).camera()`` returns): position, target, up, vertical fov.
* **Lights**: ``frame_lights`` resolves camera-space rigs to world space. A directional light's
  intensity is dermis's irradiance at normal incidence: Mitsuba's ``directional`` ``irradiance``.
  A point light's is its irradiance at one metre: Mitsuba's ``point`` ``intensity`` times
  units_per_meter^2 (Mitsuba's falloff is in scene units).
* **Environment**: ``none`` (black, the canonical scenes) or ``studio``: the real-time
  renderer's environment (the procedural studio, or the scene's equirectangular .hdr/.exr) as an
  ``envmap`` scaled by ``env_diffuse_intensity``, the factor by which the real-time diffuse term
  sees it.
* Emitters are hidden from the camera: the background is black, alpha is coverage.

Mitsuba is an optional extra (``pip install "dermis[reference]"``). The variant is
``scalar_rgb`` (faster than ``llvm_ad_rgb`` on these small images and without LLVM's system
library); ``DERMIS_MITSUBA_VARIANT`` picks another.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import DermisError
from ..optics.medium import SkinMedium
from ..optics.skin_albedo import albedo_modulation, reference_medium

DEFAULT_VARIANT = "scalar_rgb"
DEFAULT_ROUGHNESS = 0.3  # Beckmann slope roughness of the skin's surface [Weyrich et al. 2006: 0.3-0.45]
ENVIRONMENTS = ("none", "studio")
INSTALL_HINT = 'pip install "dermis[reference]"'


def require_mitsuba(variant: str | None = None):
    """Import Mitsuba and select its variant; a one-line DermisError where it is missing."""
    try:
        import mitsuba as mi
    except ImportError:
        raise DermisError(f"path-traced references need Mitsuba 3, which is not installed: {INSTALL_HINT}") from None
    variant = variant or os.environ.get("DERMIS_MITSUBA_VARIANT") or DEFAULT_VARIANT
    if mi.variant() != variant:
        try:
            mi.set_variant(variant)
        except Exception as exc:  # an unknown variant, or a JIT backend that cannot start
            raise DermisError(f"Mitsuba variant '{variant}' cannot be used here ({exc}); "
                              f"unset DERMIS_MITSUBA_VARIANT to use {DEFAULT_VARIANT}") from None
    return mi


def check_environment(environment: str) -> str:
    if environment not in ENVIRONMENTS:
        raise DermisError(f"unknown environment '{environment}'; choose {' or '.join(ENVIRONMENTS)}")
    return environment


# --- closing the mesh for the volume ---------------------------------------------------------
@dataclass
class ClosedMesh:
    """The triangles the volume is bounded by.

    ``faces`` index the original mesh's vertices (so its normals and UVs stay); the caps are
    separate flat triangles (``cap_positions``, ``cap_faces``).
    """

    faces: np.ndarray  # (M, 3) int64 into the original vertices, wound outward
    cap_positions: np.ndarray  # (K, 3) float64
    cap_faces: np.ndarray  # (L, 3) int64 into cap_positions
    holes_capped: int = 0
    buried_removed: int = 0
    flipped: bool = False
    notes: list[str] = field(default_factory=list)


def _weld(positions: np.ndarray) -> np.ndarray:
    """Vertex -> representative index, merging vertices closer than 1e-6 of the bounding box."""
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    step = max(float(np.linalg.norm(hi - lo)), 1e-12) * 1e-6
    key = np.round((positions - lo) / step).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)]


def _boundary_loops(faces: np.ndarray) -> list[list[int]]:
    """Closed chains of edges used by one face only, each in its faces' winding direction."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    undirected = np.sort(directed, axis=1)
    _, inverse, counts = np.unique(undirected, axis=0, return_inverse=True, return_counts=True)
    boundary = directed[counts[inverse.reshape(-1)] == 1]
    following: dict[int, list[int]] = {}
    for a, b in boundary:
        following.setdefault(int(a), []).append(int(b))
    loops = []
    while following:
        start = next(iter(following))
        loop, vertex = [start], start
        while True:
            ends = following.get(vertex)
            if not ends:
                break
            nxt = ends.pop()
            if not ends:
                del following[vertex]
            if nxt == start:
                break
            loop.append(nxt)
            vertex = nxt
        if len(loop) >= 3:
            loops.append(loop)
    return loops


def _components(faces: np.ndarray, count: int) -> np.ndarray:
    """Connected component of every face (through shared welded vertices)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    rows = np.repeat(np.arange(len(faces)), 3)
    graph = coo_matrix((np.ones(len(rows)), (rows, faces.reshape(-1) + len(faces))),
                       shape=(len(faces) + count, len(faces) + count))
    _, labels = connected_components(graph, directed=False)
    return labels[: len(faces)]


def close_mesh(mesh) -> ClosedMesh:
    """Cap the mesh's holes and drop triangles buried inside another closed shell of it."""
    positions = np.asarray(mesh.positions, np.float64)
    faces = np.asarray(mesh.indices, np.int64).copy()
    weld = _weld(positions)
    welded = weld[faces]
    p0, p1, p2 = (positions[welded[:, k]] for k in range(3))
    cross = np.cross(p1 - p0, p2 - p0)
    keep = (welded[:, 0] != welded[:, 1]) & (welded[:, 1] != welded[:, 2]) & (welded[:, 0] != welded[:, 2])
    keep &= np.linalg.norm(cross, axis=1) > 0
    faces, welded, cross = faces[keep], welded[keep], cross[keep]
    notes = []
    # outward winding: the winding's normals must agree with the vertex normals (Mitsuba reads
    # inside and outside from the winding)
    vertex_normals = np.asarray(mesh.normals, np.float64)[faces].sum(axis=1)
    agree = np.einsum("ij,ij->i", cross, vertex_normals) > 0
    flipped = bool(agree.mean() < 0.5)
    if flipped:
        faces, welded = faces[:, ::-1], welded[:, ::-1]
        notes.append("the mesh's winding is opposite to its normals; flipped for the volume")

    # caps: a fan from each hole's centroid, wound against the hole's edges. Cap triangles index
    # ``points``: the welded vertices, then one centre per hole.
    loops = _boundary_loops(welded)
    centres = np.array([positions[loop].mean(axis=0) for loop in loops]).reshape(-1, 3)
    points = np.concatenate([positions, centres])
    cap = []
    for k, loop in enumerate(loops):
        centre = len(positions) + k
        for i in range(len(loop)):
            a, b = loop[i], loop[(i + 1) % len(loop)]
            cap.append((b, a, centre))
    cap = np.asarray(cap, np.int64).reshape(-1, 3)

    # overlapping shells: with the caps every component is closed; a triangle of one inside
    # another is buried skin, not a boundary
    removed = 0
    every = np.concatenate([welded, cap])
    labels = _components(every, len(points))
    if labels.max() > 0:
        import trimesh

        centroids = points[every].mean(axis=1)
        keep_all = np.ones(len(every), bool)
        for label in np.unique(labels):
            mask = labels == label
            others = ~mask & keep_all
            if not others.any():
                continue
            shell = trimesh.Trimesh(points, every[mask], process=False)
            inside = np.zeros(len(every), bool)
            inside[others] = shell.contains(centroids[others])
            keep_all &= ~inside
        removed = int((~keep_all).sum())
        faces = faces[keep_all[: len(faces)]]
        cap = cap[keep_all[len(welded):]]
        if removed:
            notes.append(f"{removed} triangles buried inside another shell of the mesh were left out of the volume")
    if loops:
        notes.append(f"{len(loops)} hole(s) capped for the volume")
    used, cap_faces = np.unique(cap.reshape(-1), return_inverse=True)
    cap_positions, cap_faces = points[used], cap_faces.reshape(-1, 3)
    return ClosedMesh(faces, cap_positions, cap_faces, len(loops), removed, flipped, notes)


# --- camera, lights, environment ---------------------------------------------------------------
def frame_setup(scene, size):
    """(camera, world-space lights) exactly as ``Renderer(scene, size)`` resolves them for a frame."""
    from ..render.lighting import frame_lights
    from ..scene.camera import frame_box

    lo, hi = scene.mesh.bounds()
    camera = frame_box(scene.camera, lo, hi, size[0] / size[1])
    centre = (np.asarray(lo, np.float64) + hi) / 2.0
    radius = float(np.linalg.norm(np.asarray(hi, np.float64) - lo)) / 2.0
    lights, _ = frame_lights(scene.lights, camera, centre, radius, 1024, True)
    return camera, lights


def mitsuba_directions(width: int) -> np.ndarray:
    """Unit directions at the pixel centres of a Mitsuba ``envmap`` (H = width / 2, +Y up).

    Mitsuba's lat-long convention: u = atan2(d.x, -d.z) / (2 pi) (wrapped to [0, 1)), v = acos(d.y) / pi;
    dermis's equirect images (bake.environment) have u shifted by one half.
    """
    height = width // 2
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    uu, vv = np.meshgrid(u, v)
    theta, phi = np.pi * vv, 2.0 * np.pi * uu
    return np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)


def environment_image(scene, width: int = 512) -> np.ndarray:
    """The real-time renderer's environment radiance as a Mitsuba lat-long image (H, W, 3) float32."""
    from pathlib import Path

    from ..bake.environment import procedural_radiance, read_environment_image

    source = getattr(scene, "environment", None)
    if source is None:
        return procedural_radiance(mitsuba_directions(width)).astype(np.float32)
    source = Path(source)
    if source.is_dir():
        raise DermisError(f"{source}: a baked environment folder cannot be path traced; "
                          "give the scene the equirectangular .hdr/.exr it was baked from")
    image = read_environment_image(source)
    return np.ascontiguousarray(np.roll(image, -(image.shape[1] // 2), axis=1), np.float32)


# --- the medium -------------------------------------------------------------------------------
SLOW_ALBEDO = 0.998  # a reduced albedo above this absorbs so little that paths run hundreds of bounces


def medium_notes(medium: SkinMedium) -> list[str]:
    """What a user should hear about a reference's medium before waiting for it: one that hardly absorbs
    (a colour map near white) makes a slow trace."""
    alpha = medium.reduced_albedo
    if not np.any(alpha > SLOW_ALBEDO):
        return []
    rd = ", ".join(f"{v:.2f}" for v in medium.realtime_albedo)
    return [f"the colour map's brightest skin reflects {rd} in linear light: a medium that hardly absorbs "
            f"(reduced albedo up to {alpha.max():.4f}), so paths run long and the trace is slow; a map of the "
            "skin's own colour (not a white or unlit one) traces faster"]


# --- the Mitsuba scene -----------------------------------------------------------------------
def _mesh_object(mi, name, positions, faces, props, normals=None, uvs=None):
    mesh = mi.Mesh(name, len(positions), len(faces), props=props,
                   has_vertex_normals=normals is not None, has_vertex_texcoords=uvs is not None)
    params = mi.traverse(mesh)
    floats, ints = type(params["vertex_positions"]), type(params["faces"])
    params["vertex_positions"] = floats(np.ascontiguousarray(positions, np.float32).reshape(-1))
    params["faces"] = ints(np.ascontiguousarray(faces, np.uint32).reshape(-1))
    if normals is not None:
        params["vertex_normals"] = floats(np.ascontiguousarray(normals, np.float32).reshape(-1))
    if uvs is not None:
        params["vertex_texcoords"] = floats(np.ascontiguousarray(uvs, np.float32).reshape(-1))
    params.update()
    return mesh


def _black_props(mi):
    p = mi.Properties()
    p["bsdf"] = mi.load_dict({"type": "diffuse", "reflectance": _rgb((0.0, 0.0, 0.0))})
    return p


def _rgb(value) -> dict:
    return {"type": "rgb", "value": [float(v) for v in value]}


def _skin_bsdf(mi, eta: float, roughness: float, transmittance):
    spec = {"type": "roughdielectric", "distribution": "beckmann", "alpha": float(roughness),
            "int_ior": float(eta), "ext_ior": 1.0}
    if transmittance is not None:
        spec["specular_transmittance"] = transmittance
    return mi.load_dict(spec)


def build_mitsuba_scene(scene, size, *, medium: SkinMedium | None = None, environment: str = "none",
                        roughness: float = DEFAULT_ROUGHNESS, anisotropy: float = 0.0, spp: int = 256,
                        max_depth: int = -1):
    """The Mitsuba scene of a dermis scene, and a dict describing what went into it.

    ``medium``: the measured skin whose sigma_t' the medium takes (default the scene's own, ``scene.skin``);
    its albedo comes from the colour map (optics.skin_albedo.reference_medium).

    ``anisotropy`` g > 0 scatters forward (Henyey-Greenstein) with sigma_s = sigma_s' / (1 - g),
    the same reduced coefficient; the default g = 0 (isotropic, sigma_s = sigma_s') is the
    dipole's own assumption and the cheapest to trace, but lets too much light through thin
    skin unscattered (see docs/accuracy.md).
    """
    mi = require_mitsuba()
    check_environment(environment)
    if not 0.0 <= anisotropy < 0.99:
        raise DermisError(f"--anisotropy {anisotropy}: give g in [0, 0.99)")
    w, h = (int(s) for s in size)
    camera, lights = frame_setup(scene, (w, h))
    distance = float(np.linalg.norm(camera.position - camera.target))
    closed = close_mesh(scene.mesh)
    medium = reference_medium(scene.maps.get("color"), medium or scene.skin)

    sigma_s, sigma_a = medium.per_scene_unit(scene.units_per_meter)
    sigma_s = sigma_s / (1.0 - anisotropy)
    sigma_t = sigma_s + sigma_a
    # Mitsuba wants RGB values <= 1 here: the magnitude goes into ``scale``
    interior = mi.load_dict({"type": "homogeneous", "albedo": _rgb(sigma_s / sigma_t),
                             "sigma_t": _rgb(sigma_t / sigma_t.max()), "scale": float(sigma_t.max()),
                             "phase": {"type": "hg", "g": float(anisotropy)} if anisotropy else {"type": "isotropic"}})
    modulation = albedo_modulation(scene.maps.get("color"))
    if modulation.size > 3 and float(modulation.min()) < 1.0 - 1e-6:  # not a uniform 1 (up to float32)
        transmittance = {"type": "bitmap", "bitmap": mi.Bitmap(np.sqrt(modulation).astype(np.float32)),
                         "raw": True, "filter_type": "bilinear", "wrap_mode": "repeat"}
    else:
        transmittance = None
    mean_filter = np.sqrt(modulation.reshape(-1, 3).mean(axis=0))

    def props(bsdf):
        p = mi.Properties()
        p["bsdf"] = bsdf
        p["interior"] = interior
        return p

    m = scene.mesh
    objects = {
        "skin": _mesh_object(mi, "skin", m.positions, closed.faces, props(_skin_bsdf(mi, medium.eta, roughness, transmittance)),
                             normals=m.normals, uvs=m.uvs),
    }
    if len(closed.cap_faces):
        objects["cap"] = _mesh_object(mi, "cap", closed.cap_positions, closed.cap_faces,
                                      props(_skin_bsdf(mi, medium.eta, roughness, _rgb(mean_filter))))
    for k, (positions, indices) in enumerate(getattr(scene, "occluders", ())):  # opaque, black: shadow only
        objects[f"occluder{k}"] = _mesh_object(mi, f"occluder{k}", np.asarray(positions, np.float64),
                                               np.asarray(indices, np.int64), _black_props(mi))
    emitters = {}
    for i, light in enumerate(lights):
        if light.is_point:
            emitters[f"light{i}"] = {"type": "point", "position": [float(x) for x in light.vector],
                                     "intensity": _rgb(np.asarray(light.radiance) * scene.units_per_meter ** 2)}
        else:
            emitters[f"light{i}"] = {"type": "directional", "direction": [float(-x) for x in light.vector],
                                     "irradiance": _rgb(light.radiance)}
    if environment == "studio":
        emitters["environment"] = {"type": "envmap", "bitmap": mi.Bitmap(environment_image(scene)),
                                   "scale": float(scene.params["env_diffuse_intensity"])}
    description = {
        "camera": {"position": camera.position.tolist(), "target": camera.target.tolist(), "up": camera.up.tolist(),
                   "fov_y": float(camera.fov_y)},
        "lights": [{"type": "point" if l.is_point else "directional", "vector": np.asarray(l.vector).tolist(),
                    "radiance": np.asarray(l.radiance).tolist()} for l in lights],
        "medium": medium.name, "medium_source": medium.source, "sigma_s_prime_per_mm": medium.sigma_s_prime_per_mm.tolist(),
        "sigma_a_per_mm": medium.sigma_a_per_mm.tolist(), "eta": medium.eta, "roughness": float(roughness), "anisotropy": float(anisotropy),
        "environment": environment,
        "units_per_meter": float(scene.units_per_meter), "sigma_s_per_unit": sigma_s.tolist(),
        "sigma_a_per_unit": sigma_a.tolist(), "mesh_notes": closed.notes, "medium_notes": medium_notes(medium),
        "colour_map": transmittance is not None,
    }
    spec = {
        "type": "scene",
        "integrator": {"type": "volpathmis", "max_depth": int(max_depth), "rr_depth": 5, "hide_emitters": True},
        "sensor": {
            "type": "perspective", "fov": float(camera.fov_y), "fov_axis": "y",
            "near_clip": float(camera.near) * 0.5, "far_clip": float(camera.far) * 2.0 + distance,
            "to_world": mi.ScalarTransform4f().look_at(origin=camera.position.tolist(), target=camera.target.tolist(),
                                                        up=camera.up.tolist()),
            "film": {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "rgba", "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": int(spp)},
        },
        **objects,
        **emitters,
    }
    return mi.load_dict(spec), description


@dataclass
class ReferenceRender:
    image: np.ndarray  # (H, W, 4) float32: linear RGB on black, alpha = coverage
    meta: dict
    first_half: np.ndarray | None = None  # (H, W, 3): the first meta["spp_first"] samples alone


def render_reference(scene, size=(64, 64), spp: int = 1024, *, medium: SkinMedium | None = None, environment: str = "none",
                     roughness: float = DEFAULT_ROUGHNESS, anisotropy: float = 0.0, seed: int = 0,
                     name: str | None = None) -> ReferenceRender:
    """Path-trace ``scene``: two independent halves of ``spp`` each, averaged; their difference
    estimates the noise left in the result (``meta["noise_rel_l1"]``: the expected relative L1
    error of the average against the noise-free image, over covered pixels)."""
    import mitsuba

    spp = int(spp)
    if spp < 1:
        raise DermisError(f"--spp {spp}: give at least 1 sample per pixel")
    mi = require_mitsuba()
    start = time.perf_counter()
    mscene, description = build_mitsuba_scene(scene, size, medium=medium, environment=environment,
                                              roughness=roughness, anisotropy=anisotropy, spp=spp)
    setup = time.perf_counter() - start
    first = max(1, spp // 2)
    second = spp - first
    start = time.perf_counter()
    a = np.array(mi.render(mscene, spp=first, seed=2 * seed), np.float32)
    if second:
        b = np.array(mi.render(mscene, spp=second, seed=2 * seed + 1), np.float32)
        image = (a * first + b * second) / spp
    else:
        b, image = None, a
    seconds = time.perf_counter() - start
    covered = image[..., 3] > 0.5
    total = float(image[..., :3][covered].sum())
    noise = float("nan")
    if b is not None and total > 0:
        # E|mean - truth| = E|a - b| / 2 for two independent halves of equal size
        noise = 0.5 * float(np.abs(a - b)[..., :3][covered].sum()) / total
    noise_flip = float("nan")
    if b is not None and covered.any():
        try:
            from .compare import flip_map

            noise_flip = float(flip_map(b, a)[covered].mean())  # each half has half the samples: an upper bound
        except DermisError:
            pass
    meta = dict(description)
    meta.update({
        "scene": name or getattr(scene, "source", "scene"), "size": [int(size[0]), int(size[1])], "spp": spp,
        "spp_first": first if second else spp, "seed": int(seed), "seconds": round(seconds, 2), "setup_seconds": round(setup, 2),
        "noise_rel_l1": noise, "noise_flip": noise_flip, "integrator": "volpathmis", "variant": mi.variant(),
        "mitsuba": getattr(mitsuba, "__version__", "?"), "threads": os.cpu_count(),
    })
    return ReferenceRender(np.ascontiguousarray(image, np.float32), meta,
                           np.ascontiguousarray(a[..., :3], np.float32) if second else None)
