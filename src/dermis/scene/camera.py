"""Camera: the views, automatic framing of a bounding box, and the matrices (numpy, no GL)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DermisError, short_repr

# Direction from the target to the camera for each named view. Heads face +Z with +Y up
# (glTF's convention); "left" shows the head's left profile, which faces +X.
VIEW_DIRECTIONS = {
    "front": (0.0, 0.0, 1.0),
    "back": (0.0, 0.0, -1.0),
    "left": (1.0, 0.0, 0.0),
    "right": (-1.0, 0.0, 0.0),
}


@dataclass(frozen=True)
class CameraSpec:
    """What a scene says about its camera; unset fields are framed automatically."""

    view: str = "front"
    fov_y: float = 25.0  # degrees
    position: tuple[float, float, float] | None = None
    target: tuple[float, float, float] | None = None
    margin: float = 1.08  # >1 leaves space around the framed box

    def __post_init__(self):
        if not (isinstance(self.fov_y, (int, float)) and math.isfinite(self.fov_y) and 1.0 <= self.fov_y <= 170.0):
            raise DermisError(f"camera fov {short_repr(self.fov_y)} is out of range [1, 170] degrees")
        for name in ("position", "target"):
            value = getattr(self, name)
            if value is not None and (len(value) != 3 or not all(math.isfinite(v) and abs(v) <= 1e9 for v in value)):
                raise DermisError(f"camera {name} {short_repr(value, 80)} must be three finite numbers within ±1e9 units")
        if self.position is not None and self.target is not None and tuple(self.position) == tuple(self.target):
            raise DermisError("the camera's position and target are the same point; it must look from somewhere else")


@dataclass(frozen=True)
class Camera:
    position: np.ndarray
    target: np.ndarray
    up: np.ndarray
    fov_y: float
    near: float
    far: float

    def view_matrix(self) -> np.ndarray:
        return look_at(self.position, self.target, self.up)

    def projection_matrix(self, aspect: float) -> np.ndarray:
        return perspective(self.fov_y, aspect, self.near, self.far)


def check_view(view: str) -> str:
    if view not in VIEW_DIRECTIONS:
        raise DermisError(f"unknown view '{view}'; choose one of {', '.join(VIEW_DIRECTIONS)}")
    return view


# Per-frame camera and light math works on 3-vectors, where numpy's general routines
# (np.cross, np.linalg.norm, np.identity) spend more time on dispatch than on arithmetic; a moving
# view recomputes a few dozen of these a frame, so these small helpers keep it well under 1 ms.
def cross3(a, b) -> np.ndarray:
    """The cross product of two 3-vectors."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def norm3(v) -> float:
    """The length of a 3-vector."""
    return math.sqrt(float(v[0]) * v[0] + float(v[1]) * v[1] + float(v[2]) * v[2])


def look_at(eye, target, up) -> np.ndarray:
    eye, target, up = (np.asarray(v, np.float64) for v in (eye, target, up))
    f = target - eye
    f = f / norm3(f)
    s = cross3(f, up)
    s = s / norm3(s)
    u = cross3(s, f)
    return np.array([[*s, -float(s @ eye)], [*u, -float(u @ eye)], [*-f, float(f @ eye)], [0.0, 0.0, 0.0, 1.0]])


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(half_w: float, half_h: float, near: float, far: float) -> np.ndarray:
    if not (half_w > 0 and half_h > 0 and far > near):
        raise DermisError(f"an orthographic view of {half_w:g} x {half_h:g} from {near:g} to {far:g} is empty; "
                          "the mesh has no extent")
    return np.array([[1.0 / half_w, 0.0, 0.0, 0.0], [0.0, 1.0 / half_h, 0.0, 0.0],
                     [0.0, 0.0, -2.0 / (far - near), -(far + near) / (far - near)], [0.0, 0.0, 0.0, 1.0]])


def frame_box(spec: CameraSpec, lo: np.ndarray, hi: np.ndarray, aspect: float) -> Camera:
    """Place the camera so the whole box [lo, hi] fits the image at ``aspect``."""
    check_view(spec.view)
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    target = np.asarray(spec.target, np.float64) if spec.target is not None else (lo + hi) / 2.0
    radius = norm3(hi - lo) / 2.0 or 1.0
    if spec.position is not None:
        position = np.asarray(spec.position, np.float64)
        up = np.array([0.0, 1.0, 0.0])
        if norm3(cross3(position - target, up)) < 1e-9:
            up = np.array([0.0, 0.0, -1.0])
    else:
        back = np.asarray(VIEW_DIRECTIONS[spec.view])
        up = np.array([0.0, 1.0, 0.0])
        right = cross3(-back, up)
        ty = math.tan(math.radians(spec.fov_y) / 2.0)
        tx = ty * aspect
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - target
        # distance at which each corner's projection just fits, in the camera's own axes
        along = corners @ back
        need = np.maximum(np.abs(corners @ right) / tx, np.abs(corners @ up) / ty) * spec.margin + along
        position = target + back * float(need.max())
    distance = norm3(position - target)
    if not distance > 1e-6 * radius:
        raise DermisError("the camera sits on its target (the head's centre); give a position away from it")
    near = max(distance - 2.0 * radius, distance * 0.02)
    return Camera(position, target, up, spec.fov_y, near, distance + 2.0 * radius)
