"""A short, seeded fuzz pass per input class (tests/fuzzing.py): no exception, hang, garbage frame or bad message.

Every user mistake must end in a one-line DermisError; an accepted input must render a finite,
non-blank frame. A failure lists the distinct findings, each with a reproducer for
``python scripts/fuzz.py --replay CLASS:SEED:INDEX`` and the case's files under the test's tmp_path.
"""

from __future__ import annotations

import pytest

from fuzzing import CLASSES, run

SEED = 20240607
# cases per class: about 60 s for all of them on a 2-core llvmpipe machine (twice these took 121 s);
# scripts/fuzz.py runs as many as wanted
CASES = {"scene": 100, "gltf": 200, "obj": 200, "image": 100, "environment": 200, "bytes": 250, "cli": 100}


@pytest.mark.parametrize("cls", CLASSES)
def test_fuzz_class(cls, tmp_path):
    report = run([cls], CASES[cls], SEED, tmp_path)
    assert not report.bad, (
        f"{report.bad} of {CASES[cls]} {cls} cases ended badly\n{report.table()}\n{report.findings_text()}")


# --- hypothesis: any TOML value at any key of a scene file ------------------------------------------------
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

_LEAVES = (st.booleans() | st.integers() | st.integers(min_value=10**17, max_value=10**400)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12))
TOML_VALUES = st.recursive(_LEAVES, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=3), max_leaves=8)
# where the value goes: (table or None, key); a light is [[lights]] #1
SCENE_KEYS = ([(None, k) for k in ("mesh", "uv_origin", "units_per_meter", "double_sided", "environment", "maps",
                                   "camera", "lights", "params", "techniques", "skin", "shading")]
              + [("skin", k) for k in ("medium", "sigma_a", "sigma_s_prime", "eta", "mfp_scale")]
              + [("camera", k) for k in ("view", "fov", "position", "target")]
              + [("lights", k) for k in ("type", "direction", "position", "color", "intensity", "shadows", "space")]
              + [("maps", "color"), ("params", "specular_power"), ("params", "background"), ("techniques", "rim")])


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(where=st.sampled_from(SCENE_KEYS), value=TOML_VALUES)
def test_any_value_at_any_scene_key(tmp_path_factory, where, value):
    """Whatever value sits at whichever key, loading the scene either works or is one DermisError line."""
    from fuzzing import toml_document, write_tiny_mesh
    import random

    from dermis.errors import DermisError
    from dermis.scene.scene import load_scene

    folder = tmp_path_factory.mktemp("hyp")
    mesh = write_tiny_mesh(random.Random(0), folder, suffix=".obj")
    data: dict = {"mesh": mesh.name, "units_per_meter": 1.0}
    table, key = where
    if table is None:
        data[key] = value
    elif table == "lights":
        data["lights"] = [{"direction": [0.0, 0.0, 1.0], key: value}]
    else:
        data[table] = {key: value}
    (folder / "scene.toml").write_text(toml_document(data))
    try:
        load_scene(folder / "scene.toml")
    except DermisError as exc:
        assert "\n" not in str(exc) and len(str(exc)) <= 400, str(exc)


# --- hypothesis: any TOML value at any key of a batch job ---------------------------------------------------
JOB_KEYS = ([(None, k) for k in ("scenes", "size", "format", "layers", "data", "seed", "sweep")]
            + [("sweep", k) for k in ("mode", "count", "axes")]
            + [("axes", k) for k in ("shading", "view", "light.azimuth", "camera.elevation", "set.sss_intensity",
                                     "technique.rim", "environment", "environment.rotation", "size", "unknown")])


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(where=st.sampled_from(JOB_KEYS), value=TOML_VALUES, mode=st.sampled_from(["product", "zip", "random"]))
def test_any_value_at_any_job_key(tmp_path_factory, where, value, mode):
    """Whatever value sits at whichever key of a job, reading it and expanding its items either works or
    is one DermisError line (nothing is rendered: no GL)."""
    from fuzzing import toml_document

    from dermis.batch import read_job
    from dermis.errors import DermisError

    folder = tmp_path_factory.mktemp("job")
    data: dict = {"scenes": ["default"], "sweep": {"mode": mode, "count": 3, "axes": {"view": ["front"]}}}
    table, key = where
    if table is None:
        data[key] = value
    elif table == "sweep":
        data["sweep"][key] = value
    else:
        data["sweep"]["axes"][key] = value
    (folder / "job.toml").write_text(toml_document(data))
    try:
        items = read_job(folder / "job.toml").items()
        assert all(len(item.id) == 12 for item in items)
    except DermisError as exc:
        assert "\n" not in str(exc) and len(str(exc)) <= 400, str(exc)
