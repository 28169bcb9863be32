"""dermis batch: jobs expanded into the same items every time, rendered on a pool of worker processes
(and on a local Ray) into the same images, resumable, a bad item recorded and skipped, a dead worker's
item retried, the data channels a learning pipeline reads."""

from __future__ import annotations

from dataclasses import replace
import json
from pathlib import Path

import numpy as np
import pytest

from dermis.batch import manifest_rows, parse_job, read_job, run
from dermis.batch.run import FAULT_ENV
from dermis.errors import DermisError

ROOT = Path(__file__).resolve().parents[1]


def small_job(tmp_path, **extra):
    data = {"scenes": ["default"], "size": "48x48", "format": "png",
            "sweep": {"mode": "product", "axes": {"shading": ["paper", "physical"], "light.azimuth": [0.0, 90.0]}}}
    data.update(extra)
    return parse_job(data, tmp_path / "job.toml")


# --- the job and its items (no GL) --------------------------------------------------------------------------

def test_sweeps_expand_deterministically(tmp_path):
    assert len(small_job(tmp_path).items()) == 4
    zipped = small_job(tmp_path, sweep={"mode": "zip", "axes": {"shading": ["paper", "physical"],
                                                                "light.azimuth": [0, 90]}})
    assert [i.settings for i in zipped.items()] == [(("shading", "paper"), ("light.azimuth", 0.0)),
                                                    (("shading", "physical"), ("light.azimuth", 90.0))]
    random_sweep = {"mode": "random", "count": 5, "axes": {"set.sss_intensity": {"min": 0.0, "max": 1.0},
                                                          "view": ["front", "left"]}}
    a, b = (small_job(tmp_path, seed=3, sweep=random_sweep).items() for _ in range(2))
    assert [i.id for i in a] == [i.id for i in b] and len({i.id for i in a}) == 5
    other = small_job(tmp_path, seed=4, sweep=random_sweep).items()
    assert [i.id for i in other] != [i.id for i in a]
    for item in a:
        assert 0.0 <= item.setting("set.sss_intensity") <= 1.0
    # every example but the scan's scene files is a job
    jobs = {p.name: read_job(p) for p in (ROOT / "examples").glob("*.toml") if not p.name.startswith("lee-perry-smith")}
    assert len(jobs["relighting.toml"].items()) == 144 and len(jobs["parameter-study.toml"].items()) == 16
    assert len(jobs["face-dataset.toml"].items()) == 1000
    assert len(jobs["expression-dataset.toml"].items()) == 400


@pytest.mark.parametrize("data, message", [
    ({"sweep": {"axes": {"light.spin": [1]}}}, "unknown axis"),
    ({"sweep": {"axes": {"set.sss_intensity": [99.0]}}}, "sss_intensity"),
    ({"sweep": {"mode": "zip", "axes": {"view": ["front"], "shading": ["paper", "physical"]}}}, "same length"),
    ({"sweep": {"mode": "random", "axes": {"view": ["front"]}}}, "count"),
    ({"scenes": ["missing.toml"]}, "file not found"),
    ({"sizes": "1x1"}, "unknown key"),
    ({"sweep": {"axes": {"technique.rim": ["yes"]}}}, "true or false"),
])
def test_bad_jobs_are_one_line_errors(tmp_path, data, message):
    with pytest.raises(DermisError, match=message) as info:
        parse_job(data, tmp_path / "job.toml")
    assert "\n" not in str(info.value)


# --- running (worker processes) -------------------------------------------------------------------------------

def _hashes(out_dir):
    return {r["id"]: r["hashes"] for r in manifest_rows(out_dir)}


def test_pool_renders_resumes_and_gives_the_same_images(tmp_path):
    job = small_job(tmp_path)
    first = run(job, tmp_path / "a", workers=2)
    assert len(first.rows) == 4 and not first.failed and first.skipped == 0
    rows = manifest_rows(tmp_path / "a")
    assert {r["worker"] for r in rows} and all(Path(tmp_path / "a" / r["outputs"]["final"]).is_file() for r in rows)
    # the same job in one worker: the same images, byte for byte
    assert _hashes(tmp_path / "a") == {r["id"]: r["hashes"] for r in run(job, tmp_path / "b", workers=1).rows}
    # a rerun does nothing; an output removed is rendered again, alone
    again = run(job, tmp_path / "a", workers=1)
    assert again.rows == [] and again.skipped == 4
    victim = rows[1]
    (tmp_path / "a" / victim["outputs"]["final"]).unlink()
    redo = run(job, tmp_path / "a", workers=1)
    assert [r["id"] for r in redo.rows] == [victim["id"]] and redo.skipped == 3
    assert _hashes(tmp_path / "a")[victim["id"]] == victim["hashes"]
    import pyarrow.parquet as pq  # a test dependency: the Parquet manifest is checked, not skipped

    table = pq.read_table(tmp_path / "a" / "manifest.parquet")
    assert table.num_rows == 4 and "setting.light.azimuth" in table.column_names


def test_a_bad_item_is_recorded_and_the_batch_goes_on(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text('[maps]\ncolor = "nowhere.png"\n')
    job = small_job(tmp_path, scenes=["default", str(broken)],
                    sweep={"axes": {"shading": ["paper", "physical"]}})
    result = run(job, tmp_path / "out", workers=1)
    by_scene = {}
    for row in result.rows:
        by_scene.setdefault(Path(row["scene"]).name, []).append(row)
    assert all(r["status"] == "ok" for r in by_scene["default"])
    assert [r["status"] for r in by_scene["broken.toml"]] == ["failed", "failed"]
    assert all("nowhere.png" in r["error"] and "\n" not in r["error"] for r in by_scene["broken.toml"])


def test_a_dead_workers_item_is_retried(tmp_path, monkeypatch):
    job = small_job(tmp_path)
    victim = job.items()[2]
    monkeypatch.setenv(FAULT_ENV, victim.id)  # the worker that first meets it exits, as a driver crash would
    result = run(job, tmp_path / "out", workers=2)
    assert (tmp_path / "out" / f".fault-{victim.id}").exists()  # it did die
    assert sorted(r["id"] for r in result.rows) == sorted(i.id for i in job.items())
    assert all(r["status"] == "ok" for r in result.rows)


def test_data_channels_are_what_a_pipeline_reads(tmp_path):
    import OpenEXR

    job = small_job(tmp_path, size="64x64", data=["depth", "normal", "uv", "mask"],
                    sweep={"axes": {"view": ["front"]}})
    (row,) = run(job, tmp_path / "out", workers=1).rows
    with OpenEXR.File(str(tmp_path / "out" / row["outputs"]["data"])) as exr:
        channels = {name: np.asarray(c.pixels, np.float32) for name, c in exr.channels().items()}
    mask = channels["mask.Y"] if "mask.Y" in channels else channels["mask"][..., 0]
    depth = channels["depth.Z"] if "depth.Z" in channels else channels["depth"]
    assert 0.2 < mask.mean() < 0.9 and set(np.unique(mask.round(3))) >= {0.0, 1.0}
    inside = mask > 0.999
    assert (depth[~(mask > 0)] == 0).all() and 0.5 < depth[inside].min() < depth[inside].max() < 1.2  # metres
    normal = channels["normal"] if "normal" in channels else np.stack(
        [channels[f"normal.{c}"] for c in "XYZ"], -1)
    lengths = np.linalg.norm(normal[inside], axis=-1)
    assert np.abs(lengths - 1).max() < 0.02 and np.median(normal[inside][:, 2]) > 0.5  # facing the camera
    uv = channels["uv"] if "uv" in channels else np.stack([channels["uv.U"], channels["uv.V"]], -1)
    # the mesh's UVs lie in [0, 1]; a pixel whose centre falls just off the triangle it shows (at a
    # silhouette) extrapolates its barycentrics a little past
    assert (uv[inside] >= -0.02).all() and (uv[inside] <= 1.02).all() and uv[inside].std() > 0.05


def test_ray_gives_the_local_pools_manifest_and_images_for_the_example_jobs(tmp_path):
    """Both example jobs (the relighting one on the real head: 144 items with their data channels, where
    ../shared has it) on the local pool and on a local Ray: the same rows and the same bytes. Ray is a
    test dependency: this runs in CI, it does not skip. Each job at 96x96 instead of its own size, and each
    axis at its first four values (the relighting job: 24 items of its 144): what is compared is the
    executors, not the pixels."""
    import ray

    from dermis.reference.scenes import lps_available

    names = ["parameter-study.toml"] + (["relighting.toml"] if lps_available() else [])
    strip = lambda rows: [{k: v for k, v in r.items() if k not in ("worker", "ms")} for r in rows]  # noqa: E731
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        for name in names:
            job = read_job(ROOT / "examples" / name)
            job = replace(job, size=(96, 96), axes={axis: values[:4] if isinstance(values, list) else values
                                                       for axis, values in job.axes.items()})
            local = run(job, tmp_path / name / "local", workers=2)
            on_ray = run(job, tmp_path / name / "ray", workers=2, use_ray=True)
            assert not local.failed and not on_ray.failed and len(local.rows) == len(job.items())
            assert strip(manifest_rows(tmp_path / name / "ray")) == strip(manifest_rows(tmp_path / name / "local"))
    finally:
        ray.shutdown()


def test_ray_missing_is_one_line(monkeypatch, tmp_path):
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(DermisError, match=r"pip install \"dermis\[ray\]\""):
        run(small_job(tmp_path), tmp_path / "out", use_ray=True)


def test_camera_orbit_turns_the_view_around_its_target(tmp_path):
    job = small_job(tmp_path, sweep={"axes": {"camera.azimuth": [0.0, 360.0, 180.0], "camera.elevation": [0.0]}})
    rows = {r["settings"]["camera.azimuth"]: r for r in run(job, tmp_path / "out", workers=1).rows}
    assert all(r["status"] == "ok" for r in rows.values())
    assert rows[0.0]["hashes"]["final"] == rows[360.0]["hashes"]["final"]  # all the way round: the same view
    assert rows[0.0]["hashes"]["final"] != rows[180.0]["hashes"]["final"]


def test_workers_that_cannot_start_are_one_clear_error(tmp_path, monkeypatch):
    """Spawned workers import the caller's main module; where that cannot be done they die at start-up,
    and the batch says so instead of recording every item as failed."""
    import sys

    main = sys.modules["__main__"]
    monkeypatch.setattr(main, "__spec__", None, raising=False)  # so spawn runs the main module by its path
    monkeypatch.setattr(main, "__file__", str(tmp_path / "no-such-script.py"), raising=False)
    with pytest.raises(DermisError, match="die as they start"):
        run(small_job(tmp_path), tmp_path / "out", workers=1)


def test_environment_rotation_turns_the_light_around(tmp_path):
    from dermis.images import write_exr

    # an equirectangular environment of its own: one bright patch on a dim sky
    sky = np.full((32, 64, 3), 0.05, np.float32)
    sky[8:16, 10:16] = 20.0
    hdr = tmp_path / "patch.exr"
    write_exr(hdr, sky, half=False)
    job = small_job(tmp_path, sweep={"axes": {"environment": [str(hdr)], "environment.rotation": [0.0, 360.0, 90.0]}})
    rows = {r["settings"]["environment.rotation"]: r for r in run(job, tmp_path / "out", workers=1).rows}
    assert all(r["status"] == "ok" for r in rows.values()), [r["error"] for r in rows.values()]
    assert rows[0.0]["hashes"]["final"] == rows[360.0]["hashes"]["final"]
    assert rows[0.0]["hashes"]["final"] != rows[90.0]["hashes"]["final"]


def test_a_look_axis_renders_each_look_as_dermis_render_does(tmp_path):
    from PIL import Image
    from typer.testing import CliRunner

    from dermis.cli import app
    from dermis.look import write_look
    from dermis.params import Params

    oily = Params()
    oily["specular_intensity"] = 2.0
    write_look(tmp_path / "oily.toml", oily)
    (tmp_path / "matte.toml").write_text("[techniques]\nspecular = false\nenv-specular = false\n")
    job = parse_job({"scenes": ["default"], "size": "48x48", "sweep": {"axes": {"look": ["oily.toml", "matte.toml"]}}},
                    tmp_path / "job.toml")
    rows = {Path(r["settings"]["look"]).name: r for r in run(job, tmp_path / "out", workers=1).rows}
    assert all(r["status"] == "ok" for r in rows.values()), [r["error"] for r in rows.values()]
    for name, row in rows.items():
        expected = tmp_path / f"{name}.png"
        result = CliRunner().invoke(app, ["render", "--look", str(tmp_path / name), "--size", "48x48",
                                          "--out", str(expected)])
        assert result.exit_code == 0, result.output
        got = np.asarray(Image.open(tmp_path / "out" / row["outputs"]["final"]))
        assert np.array_equal(got, np.asarray(Image.open(expected)))
    assert rows["oily.toml"]["hashes"]["final"] != rows["matte.toml"]["hashes"]["final"]
    # a bad look file stops the job as it is read, in one line naming the file
    (tmp_path / "bad.toml").write_text("[params]\nspecular_power = -3\n")
    with pytest.raises(DermisError, match="bad.toml.*specular_power") as info:
        parse_job({"sweep": {"axes": {"look": ["bad.toml"]}}}, tmp_path / "job.toml")
    assert "\n" not in str(info.value)


def test_ctrl_c_stops_cleanly_and_a_rerun_goes_on(tmp_path):
    """SIGINT to `dermis batch` mid-run: exit 130, a manifest of whole rows whose outputs all exist;
    the rerun renders only the rest."""
    import signal
    import subprocess
    import sys
    import time

    job_file = tmp_path / "job.toml"
    # 60 items of some size, the signal sent as the first is written: seconds of work left then, so the
    # signal lands mid-run even on a loaded machine
    azimuths = ", ".join(str(a) for a in range(0, 360, 6))
    job_file.write_text(f'scenes = ["default"]\nsize = "160x160"\n[sweep.axes]\n"light.azimuth" = [{azimuths}]\n')
    out = tmp_path / "out"
    # a test run in the background (a shell's `&`) inherits SIGINT ignored, and so would the batch:
    # give it the default disposition, as a terminal's foreground process has
    process = subprocess.Popen([sys.executable, "-m", "dermis", "batch", str(job_file), "--out-dir", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    manifest = out / "manifest.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and (not manifest.exists() or not manifest.read_text().strip()):
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr[-500:]
    assert "Traceback" not in stderr and stderr.strip().splitlines()[-1].startswith("interrupted: stopped by Ctrl-C")
    rows = [json.loads(line) for line in manifest.read_text().splitlines()]  # every line whole
    assert 1 <= len(rows) < 60
    assert all((out / r["outputs"]["final"]).is_file() for r in rows)
    rerun = run(read_job(job_file), out, workers=1)
    assert rerun.skipped == len(rows) and len(rerun.rows) == 60 - len(rows)
