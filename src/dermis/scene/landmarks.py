"""Named landmarks on a mesh: a point fixed to one triangle by barycentric weights, so it moves with the
surface (a morph, a re-posed scan with the same topology) and lies exactly on it.

A landmarks file is JSON::

    {"landmarks": [
      {"name": "nose_tip", "triangle": 812, "barycentric": [0.2, 0.5, 0.3]},
      {"name": "chin", "vertex": 2051}
    ]}

``triangle`` indexes the mesh's triangles (``mesh.indices``), ``barycentric`` weighs its three corners in
their order there; a ``vertex`` entry is the first triangle holding that vertex with all the weight on it.
Positions are in the mesh's own space (the renderer's world space; metres for the default head).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..checked_values import shown, type_name
from ..errors import DermisError
from ..user_paths import read_capped

MAX_FILE_BYTES = 16 << 20  # a landmarks or points file: some 100,000 entries
MAX_NAME = 200  # characters in a landmark's name
WEIGHT_TOLERANCE = 1e-4  # how far from 1 the barycentric weights may sum
ENTRY_KEYS = ("name", "triangle", "barycentric", "vertex")


@dataclass(frozen=True)
class Landmark:
    name: str
    triangle: int  # index into mesh.indices
    barycentric: tuple[float, float, float]  # weights of the triangle's 3 corners, summing to 1


def landmark_positions(mesh, landmarks) -> np.ndarray:
    """(N, 3) float64 positions of ``landmarks`` on ``mesh``, in the mesh's own space."""
    if not landmarks:
        return np.zeros((0, 3))
    triangles = np.array([lm.triangle for lm in landmarks], np.int64)
    weights = np.array([lm.barycentric for lm in landmarks], np.float64)
    corners = np.asarray(mesh.positions, np.float64)[np.asarray(mesh.indices, np.int64)[triangles]]
    return np.einsum("nk,nkd->nd", weights, corners)


# --- the closest point on a mesh ---


def _dot(a, b):
    return np.einsum("...d,...d->...", a, b)


def closest_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Barycentric weights (M, 3) of the point of each triangle (a, b, c: (M, 3)) closest to ``p`` (3,).

    Ericson's region test (Real-Time Collision Detection, 5.1.5), vectorised: the first region that holds
    the projection (a corner, an edge, else the face) gives the weights in closed form.
    """
    ab, ac = b - a, c - a
    d1, d2 = _dot(ab, p - a), _dot(ac, p - a)
    d3, d4 = _dot(ab, p - b), _dot(ac, p - b)
    d5, d6 = _dot(ab, p - c), _dot(ac, p - c)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):  # the regions that divide by 0 are never chosen
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        v_in, w_in = vb / (va + vb + vc), vc / (va + vb + vc)
    zero, one = np.zeros_like(d1), np.ones_like(d1)
    regions = [
        ((d1 <= 0) & (d2 <= 0), (one, zero, zero)),
        ((d3 >= 0) & (d4 <= d3), (zero, one, zero)),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), (1 - t_ab, t_ab, zero)),
        ((d6 >= 0) & (d5 <= d6), (zero, zero, one)),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), (1 - t_ac, zero, t_ac)),
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), (zero, 1 - t_bc, t_bc)),
    ]
    conditions = [cond for cond, _ in regions]
    weights = [np.select(conditions, [w[k] for _, w in regions], default=(1 - v_in - w_in, v_in, w_in)[k])
               for k in range(3)]
    return np.stack(weights, axis=1)


def nearest_landmarks(mesh, points: dict[str, tuple]) -> list[Landmark]:
    """Each named 3D point (mesh units) as a landmark at the closest point of the mesh's surface."""
    corners = np.asarray(mesh.positions, np.float64)[np.asarray(mesh.indices, np.int64)]
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    found = []
    for name, point in points.items():
        p = np.asarray(point, np.float64)
        weights = closest_on_triangles(p, a, b, c)
        on_surface = np.einsum("mk,mkd->md", weights, corners)
        distance = np.linalg.norm(on_surface - p, axis=1)
        best = int(np.argmin(np.where(np.isfinite(distance), distance, np.inf)))  # degenerate triangles: NaN
        w = np.clip(weights[best], 0.0, 1.0)
        found.append(Landmark(name, best, tuple(float(x) for x in w / w.sum())))
    return found


# --- files ---


def _json(path, what: str):
    """A JSON file's contents, one line naming the file where it is not JSON or names a key twice."""
    raw = read_capped(path, MAX_FILE_BYTES, what)

    def no_repeats(pairs):
        keys = [k for k, _ in pairs]
        repeated = next((k for k in keys if keys.count(k) > 1), None)
        if repeated is not None:
            raise DermisError(f"{path}: '{repeated[:60]}' is given twice; give each name once")
        return dict(pairs)

    try:
        return json.loads(raw.decode("utf-8"), object_pairs_hook=no_repeats)
    except UnicodeDecodeError:
        raise DermisError(f"{path}: not UTF-8 text; save the {what} as UTF-8 JSON") from None
    except (ValueError, RecursionError) as exc:
        raise DermisError(f"{path}: not JSON ({str(exc)[:120]}); write it as the {what} format says") from None


def _index(value, where: str, count: int, what: str, plural: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise DermisError(f"{where}: expected a {what} index (a whole number), got {type_name(value)} {shown(value)}")
    if not 0 <= value < count:
        raise DermisError(f"{where}: {what} {shown(value)} is not one of the mesh's {count} {plural} (0 to {count - 1})")
    return value


def _weights(value, where: str) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise DermisError(f"{where}: barycentric: expected three weights [a, b, c], got {type_name(value)} {shown(value)}")
    if any(isinstance(w, bool) or not isinstance(w, (int, float)) for w in value):
        raise DermisError(f"{where}: barycentric: expected three numbers, got {shown(value)}")
    weights = tuple(float(w) for w in value)
    if not all(math.isfinite(w) and w >= 0.0 for w in weights):
        raise DermisError(f"{where}: barycentric {shown(value)}: each weight must be a finite number >= 0")
    if abs(sum(weights) - 1.0) > WEIGHT_TOLERANCE:
        raise DermisError(f"{where}: barycentric {shown(value)} sums to {sum(weights):.6g}; the weights must sum to 1")
    return weights


def _name(value, where: str, seen: set) -> str:
    if not isinstance(value, str) or not value.strip():
        raise DermisError(f"{where}: 'name' must be non-empty text, got {type_name(value)} {shown(value)}")
    if len(value) > MAX_NAME:
        raise DermisError(f"{where}: the name is longer than {MAX_NAME} characters")
    if value in seen:
        raise DermisError(f"{where}: the name '{value[:60]}' is given twice; landmark names must be unique")
    seen.add(value)
    return value


def _vertex_landmark(name: str, value, where: str, mesh) -> Landmark:
    vertex = _index(value, where, mesh.vertex_count, "vertex", "vertices")
    rows, corners = np.nonzero(np.asarray(mesh.indices) == vertex)
    if not len(rows):
        raise DermisError(f"{where}: vertex {vertex} belongs to no triangle; give a vertex of the surface")
    weights = [0.0, 0.0, 0.0]
    weights[int(corners[0])] = 1.0
    return Landmark(name, int(rows[0]), tuple(weights))


def _entry(entry, where: str, mesh, seen: set) -> Landmark:
    if not isinstance(entry, dict):
        raise DermisError(f"{where}: expected an object {{\"name\": ..., ...}}, got {type_name(entry)} {shown(entry)}")
    if isinstance(entry.get("name"), str):
        where = f"{where} ('{entry['name'][:60]}')"
    unknown = sorted(str(k)[:40] for k in entry if k not in ENTRY_KEYS)
    if unknown:
        raise DermisError(f"{where}: unknown key(s) {', '.join(unknown[:5])}; known: {', '.join(ENTRY_KEYS)}")
    name = _name(entry.get("name"), where, seen)
    if ("vertex" in entry) == ("triangle" in entry or "barycentric" in entry):
        raise DermisError(f"{where}: give either \"vertex\" or both \"triangle\" and \"barycentric\"")
    if "vertex" in entry:
        return _vertex_landmark(name, entry["vertex"], where, mesh)
    if "triangle" not in entry or "barycentric" not in entry:
        raise DermisError(f"{where}: a triangle landmark needs both \"triangle\" and \"barycentric\"")
    triangle = _index(entry["triangle"], where, mesh.triangle_count, "triangle", "triangles")
    return Landmark(name, triangle, _weights(entry["barycentric"], where))


def read_landmarks(path, mesh) -> tuple[Landmark, ...]:
    """The landmarks file at ``path``, every entry checked against ``mesh``; one line naming the entry if not."""
    data = _json(path, "landmarks file")
    if not isinstance(data, dict) or set(data) != {"landmarks"} or not isinstance(data["landmarks"], list):
        raise DermisError(f"{path}: expected {{\"landmarks\": [...]}} and nothing else at the top, got "
                          f"{type_name(data)} {shown(data)}")
    seen: set = set()
    return tuple(_entry(entry, f"{path}: landmarks[{i}]", mesh, seen) for i, entry in enumerate(data["landmarks"]))


def write_landmarks(path, landmarks) -> None:
    """Write ``landmarks`` as a landmarks file (one entry a line), atomically."""
    from ..images import atomic_path

    entries = [json.dumps({"name": lm.name, "triangle": int(lm.triangle),
                           "barycentric": [float(w) for w in lm.barycentric]}) for lm in landmarks]
    text = "{\"landmarks\": [\n" + ",\n".join(f"  {e}" for e in entries) + "\n]}\n"
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")


def read_points(path) -> dict[str, tuple[float, float, float]]:
    """A points file: ``{"name": [x, y, z], ...}`` in the mesh's units, every value checked."""
    from ..checked_values import triple

    data = _json(path, "points file")
    if not isinstance(data, dict) or not data:
        raise DermisError(f"{path}: expected {{\"name\": [x, y, z], ...}} with one or more points, "
                          f"got {type_name(data)} {shown(data)}")
    seen: set = set()
    return {_name(name, f"{path}: '{name[:60]}'", seen): triple(value, f"{path}: '{name[:60]}'", -1e9, 1e9)
            for name, value in data.items()}
