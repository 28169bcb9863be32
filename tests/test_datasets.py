"""What a face dataset needs beside each image (dermis batch): the camera finds the mesh where the
renderer drew it, the intrinsic layers add up to the image, OLAT frames are linear in the light and
rebuild an environment's light, shards split a job exactly, the indexes load."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dermis.batch import manifest_rows, parse_job, run
from dermis.batch.annotations import project
from dermis.batch.run import in_shard, parse_shard
from dermis.errors import DermisError


def _read_data(path: Path) -> dict:
    import OpenEXR

    out = {}
    with OpenEXR.File(str(path)) as exr:  # the binding groups NAME.R/G/B into one RGB channel NAME
        for name, channel in exr.channels().items():
            pixels = np.asarray(channel.pixels, np.float64)
            if pixels.ndim == 3:
                out.update({f"{name}.{c}": pixels[..., k] for k, c in enumerate("RGB")})
            else:
                out[name] = pixels
    return out


def _job(tmp_path, body: str, size: str = "96x96"):
    text = f'scenes = ["default"]\nsize = "{size}"\n' + body
    path = tmp_path / "job.toml"
    path.write_text(text)
    from dermis.batch import read_job

    return read_job(path)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A small job with every data entry: two key lights, an orbit, EXR images (linear)."""
    tmp_path = tmp_path_factory.mktemp("dataset")
    job = _job(tmp_path, 'format = "exr"\ndata = ["depth", "normal", "uv", "mask", "albedo", "diffuse", "specular", '
                         '"shadow"]\n[sweep]\nmode = "zip"\n[sweep.axes]\n"light.azimuth" = [0, 70]\n'
                         '"camera.azimuth" = [0, 35]\n')
    out = tmp_path / "out"
    result = run(job, out, workers=1)
    assert not result.failed, result.failed
    assert "camera_intrinsics" not in result.rows[0]  # the manifest holds the camera, the run's rows do not
    return out, {r["id"]: r for r in manifest_rows(out)}


def test_the_camera_projects_the_mesh_where_the_renderer_drew_it(finished):
    """Every vertex facing the camera and not hidden lands on a pixel whose rendered depth is its own."""
    from dermis.scene.scene import load_scene

    out, rows = finished
    mesh = load_scene(None).mesh
    for row in rows.values():
        data = _read_data(out / row["outputs"]["data"])
        k, rt = np.array(row["camera_intrinsics"]), np.array(row["camera_world_to_camera"])
        w, h = row["camera_size"]
        local = mesh.positions @ rt[:3, :3].T + rt[:3, 3]
        xy = (local @ k.T)[:, :2] / local[:, 2:3]
        facing = (mesh.normals @ rt[:3, :3].T * local / np.linalg.norm(local, axis=1, keepdims=True)).sum(1) < -0.3
        col, rowi = np.floor(xy[:, 0]).astype(int), np.floor(xy[:, 1]).astype(int)
        inside = facing & (col >= 1) & (col < w - 1) & (rowi >= 1) & (rowi < h - 1)
        depth = data["depth.Z"]
        z = local[inside, 2]
        window = np.stack([depth[rowi[inside] + dy, col[inside] + dx] for dy in (-1, 0, 1) for dx in (-1, 0, 1)], 1)
        skin = np.where(window > 0, window, np.nan)
        assert inside.sum() > 300 and np.isfinite(skin).any(axis=1).mean() > 0.97  # facing vertices land on the head
        closest = np.nanmin(np.abs(skin - z[:, None]), axis=1)
        nearest = np.nanmin(skin, axis=1) - z
        # a pixel is 2-3 mm of face here: most vertices lie on the surface drawn at their pixel (or beside
        # it, at a silhouette), the rest behind something nearer (the nose, a lid, an ear); none in front
        assert (closest < 3e-3).mean() > 0.7 and (nearest < 3e-3).mean() > 0.99, (
            (closest < 3e-3).mean(), (nearest < 3e-3).mean())
        # and the module's own projection says the same
        xy2, z2 = project(mesh.positions, _camera_of(row), (w, h))
        np.testing.assert_allclose(xy2[inside], xy[inside], atol=1e-9)


def _camera_of(row):
    """A Camera with the row's extrinsics and field of view (what a dataset reader rebuilds)."""
    from dermis.scene.camera import Camera

    rt = np.linalg.inv(np.array(row["camera_world_to_camera_opengl"]))
    position, forward, up = rt[:3, 3], -rt[:3, 2], rt[:3, 1]
    k = np.array(row["camera_intrinsics"])
    fov = np.degrees(2.0 * np.arctan(row["camera_size"][1] / 2.0 / k[1, 1]))
    return Camera(position, position + forward, up, fov, 0.01, 10.0)


def test_opencv_and_opengl_extrinsics_agree(finished):
    _, rows = finished
    for row in rows.values():
        cv, gl = np.array(row["camera_world_to_camera"]), np.array(row["camera_world_to_camera_opengl"])
        np.testing.assert_allclose(np.diag([1, -1, -1, 1]) @ gl, cv, atol=1e-12)
        assert row["lights"][0]["type"] == "directional" and row["environment"]["source"] == "procedural studio"
        assert abs(np.linalg.norm(row["lights"][0]["direction"]) - 1.0) < 1e-9


def test_the_intrinsic_layers_add_up_to_the_image(finished):
    """diffuse + specular = the final image (linear, before the sRGB encoding); the diffuse is what the
    diffuse, subsurface, translucency and rim layers render, each on its own."""
    from dermis.images import read_exr

    out, rows = finished
    shadowed = []
    for row in rows.values():
        data = _read_data(out / row["outputs"]["data"])
        final = read_exr(out / row["outputs"]["final"])[..., :3]
        rgb = lambda name: np.stack([data[f"{name}.{c}"] for c in "RGB"], axis=-1)  # noqa: E731
        covered = data["mask.Y"] > 0.99
        total = rgb("diffuse") + rgb("specular")
        assert np.abs(total - final)[covered].max() < 4e-3  # half-float frames
        assert rgb("specular")[covered].mean() > 0.005 and rgb("albedo")[covered].min() >= 0.0
        shadow = rgb("shadow")[covered]
        assert 0.0 <= shadow.min() and shadow.max() <= 1.0 + 1e-3
        shadowed.append(shadow.min())
    assert min(shadowed) < 0.5  # the side-lit item has skin in the key light's shadow


def test_the_diffuse_channel_is_the_diffuse_layers(ctx):
    from dermis.batch.item_outputs import _channel, _layers
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    scene = load_scene(None)
    with Renderer(scene, size=(64, 64), samples=0, ctx=ctx) as renderer:
        layer = _layers(renderer, scene.params, (64, 64), "single-pass")
        mask = layer("final")[..., 3]
        diffuse = _channel("diffuse", renderer, layer, mask, (64, 64))
        parts = sum(layer(n)[..., :3] for n in ("diffuse-blurred", "sss", "translucency", "rim"))
    assert np.abs(diffuse - parts)[mask > 0.99].max() < 4e-3


# --- OLAT ----------------------------------------------------------------------------------------------
def _olat_frames(ctx, count, size, shading="physical", lights=None):
    """The OLAT frames of the default head (linear RGB), rendered as the batch renders them."""
    from dermis.batch.job import Item
    from dermis.batch.render_item import ItemRenderer

    job = parse_job({"scenes": ["default"], "size": f"{size}x{size}", "olat": {"count": count},
                     "sweep": {"axes": {"shading": [shading]}}})
    worker = ItemRenderer(job, Path("."), "test")
    frames = {}
    for index in (range(count) if lights is None else lights):
        item = Item("default", (("shading", shading), ("olat", index)), index)
        renderer, params, size_, pipeline = worker.prepare(item)
        frames[index] = renderer.render(params, encoding="linear", size=size_, pipeline=pipeline)[..., :3].astype(np.float64)
    return worker, frames


def test_olat_frames_are_linear_in_the_light(ctx):
    """Two frames summed are one render lit by both lights (within 1 %)."""
    from dermis.batch.job import Item
    from dermis.batch.olat import fibonacci_directions, olat_light

    worker, frames = _olat_frames(ctx, 12, 64, lights=(2, 5))
    item = Item("default", (("shading", "physical"), ("olat", 2)), 0)
    renderer, params, size, pipeline = worker.prepare(item)
    directions = fibonacci_directions(12)
    renderer.scene.lights = (olat_light(directions[2]), olat_light(directions[5]))
    both = renderer.render(params, encoding="linear", size=size, pipeline=pipeline)[..., :3].astype(np.float64)
    worker.close()
    summed = frames[2] + frames[5]
    assert both.mean() > 0.01 and frames[2].mean() > 0.002 and frames[5].mean() > 0.002
    assert np.abs(summed - both).mean() / both.mean() < 0.01, np.abs(summed - both).mean() / both.mean()


def test_olat_manifest_rows_and_job_checks(tmp_path):
    job = _job(tmp_path, "[olat]\ncount = 4\n")
    items = job.items()
    assert len(items) == 4 and [i.setting("olat") for i in items] == [0, 1, 2, 3]
    for body, needle in (("[olat]\ncount = 0\n", "olat.count"), ("[olat]\ncount = 2.5\n", "whole number"),
                         ("[olat]\nlights = 3\n", "unknown key"),
                         ("olat = 3\n", "expected a table")):
        with pytest.raises(DermisError, match=needle):
            _job(tmp_path, body)


# --- shards --------------------------------------------------------------------------------------------
def test_shards_are_disjoint_and_together_the_job(tmp_path):
    job = _job(tmp_path, '[sweep]\nmode = "random"\ncount = 200\n[sweep.axes]\n"light.azimuth" = { min = 0, max = 360 }\n')
    items = job.items()
    parts = [[i.id for i in items if in_shard(i, (k, 7))] for k in range(7)]
    assert sorted(sum(parts, [])) == sorted(i.id for i in items)
    assert all(len(p) > 10 for p in parts)  # spread, not lumped
    assert parse_shard("2/7") == (2, 7)
    for bad in ("7/7", "-1/3", "a/b", "3"):
        with pytest.raises(DermisError, match="--shard"):
            parse_shard(bad)


def test_two_shards_fill_one_folder_and_the_indexes_load(tmp_path, monkeypatch):
    job = _job(tmp_path, '[sweep.axes]\n"light.azimuth" = [0, 40, 80, 120]\n')
    out = tmp_path / "out"
    first = run(job, out, shard=(0, 2))
    second = run(job, out, shard=(1, 2))
    assert len(first.rows) + len(second.rows) == 4 and not first.failed and not second.failed
    lines = (out / "items" / "metadata.jsonl").read_text().splitlines()
    records = [json.loads(line) for line in lines]
    assert len(records) == 4 and all((out / "items" / r["file_name"]).is_file() for r in records)
    assert list(records[0])[0] == "file_name" and "camera_intrinsics" in records[0]
    import pandas as pd

    frame = pd.read_json(out / "manifest.jsonl", lines=True)
    assert len(frame) == 4 and np.array(frame["camera_intrinsics"][0]).shape == (3, 3)
    monkeypatch.setenv("HF_DATASETS_OFFLINE", "1")  # a folder on disk: nothing to fetch
    monkeypatch.setenv("HF_HOME", str(tmp_path / "hf"))
    import datasets

    images = datasets.load_dataset("imagefolder", data_dir=str(out / "items"), split="train")
    assert images.num_rows == 4 and images[0]["image"].size == (96, 96) and len(images[0]["lights"]) == 3


def test_olat_frames_rebuild_an_environments_light(ctx):
    """The physical look lit by the default environment alone, and the same rebuilt from 64 OLAT frames
    weighted by the environment's radiance over each light's cell: measured 10.4 % mean absolute error over
    the head (the frames' lights cast shadows where the environment's light has ambient occlusion, and
    64 lights make the highlights a few dots), the means within 2 % per channel. (The paper's look
    art-directs its environment light, dimmer and flatter than the lamps: it is not rebuilt.)"""
    from dermis.bake.environment import default_environment
    from dermis.batch.job import Item
    from dermis.batch.olat import environment_weights, fibonacci_directions

    count = 64
    worker, frames = _olat_frames(ctx, count, 64)
    weights = environment_weights(default_environment().radiance, fibonacci_directions(count))
    rebuilt = sum(frames[i] * weights[i] for i in range(count))
    renderer, params, size, _ = worker.prepare(Item("default", (("shading", "physical"),), 0))
    renderer.scene.lights = ()
    params["background"] = (0.0, 0.0, 0.0)
    image = renderer.render(params, encoding="linear", size=size).astype(np.float64)
    worker.close()
    head = image[..., 3] > 0.99
    lit = image[..., :3]
    assert np.abs(rebuilt - lit)[head].mean() / lit[head].mean() < 0.13
    np.testing.assert_allclose(rebuilt[head].mean(0) / lit[head].mean(0), 1.0, atol=0.04)


# --- landmarks and face-parsing labels -----------------------------------------------------------------
@pytest.fixture(scope="module")
def annotated(tmp_path_factory):
    """The default head from the front and turned 75 degrees, with landmarks and labels."""
    tmp_path = tmp_path_factory.mktemp("annotated")
    job = _job(tmp_path, 'data = ["landmarks", "segmentation", "mask"]\n[sweep.axes]\n"camera.azimuth" = [0, 75]\n',
               size="160x160")
    out = tmp_path / "out"
    result = run(job, out)
    assert not result.failed, result.failed
    return out, manifest_rows(out)


def _marks(out, row) -> dict:
    return {p["name"]: p for p in json.loads((out / row["outputs"]["landmarks"]).read_text())["landmarks"]}


def test_landmarks_beside_each_image_project_and_hide_as_the_head_does(annotated):
    from dermis.scene.landmarks import landmark_positions
    from dermis.scene.scene import load_scene

    out, (front, turned) = annotated
    scene = load_scene(None)
    marks = _marks(out, front)
    assert len(marks) >= 30 and list(marks) == [lm.name for lm in scene.landmarks]
    xyz = np.array([m["xyz"] for m in marks.values()])
    np.testing.assert_allclose(xyz, landmark_positions(scene.mesh, scene.landmarks), atol=1e-9)
    xy, _ = project(xyz, _camera_of(front), front["camera_size"])
    np.testing.assert_allclose(np.array([m["xy"] for m in marks.values()]), xy, atol=1e-6)
    for name in ("nose_tip", "left_mouth_corner", "right_mouth_corner", "left_eye_inner_corner",
                 "right_eye_outer_corner", "chin_front"):
        assert marks[name]["visible"], name
    # turned: the camera orbits to one side, so one ear is seen and the other hidden behind the head
    turned_marks = _marks(out, turned)
    ears = [turned_marks[f"{side}_ear_lobe"]["visible"] for side in ("left", "right")]
    assert sorted(ears) == [False, True], ears
    assert sum(m["visible"] for m in turned_marks.values()) < sum(m["visible"] for m in marks.values())


def test_face_parsing_labels_lie_on_the_regions(annotated):
    from PIL import Image

    from dermis.scene.face_labels import LABEL_IDS, LABELS

    out, (front, _) = annotated
    labels = np.asarray(Image.open(out / front["outputs"]["segmentation"]))
    names = json.loads((out / "labels.json").read_text())["labels"]
    assert [n["name"] for n in names] == list(LABELS)
    present = {LABELS[i] for i in np.unique(labels)}
    assert {"background", "skin", "lips", "nose", "eyes", "brows", "ears"} <= present, present
    marks = _marks(out, front)
    lips = np.argwhere(labels == LABEL_IDS["lips"])[:, ::-1] + 0.5  # (x, y) pixel centres
    corners = np.array([marks[f"{side}_mouth_corner"]["xy"] for side in ("left", "right")])
    assert np.linalg.norm(lips.mean(0) - corners.mean(0)) < 4.0  # pixels: the lips sit between the corners
    assert lips[:, 0].min() >= corners[:, 0].min() - 3 and lips[:, 0].max() <= corners[:, 0].max() + 3
    nose = np.argwhere(labels == LABEL_IDS["nose"])[:, ::-1] + 0.5
    assert np.linalg.norm(nose - np.array(marks["nose_tip"]["xy"]), axis=1).min() < 2.0


def test_a_scan_without_a_label_texture_takes_its_baked_masks(tmp_path, head_files):
    """The default head as files (a scene with ear and nose masks, no labels): skin, ears, nose."""
    from PIL import Image

    from dermis.scene.face_labels import LABEL_IDS

    job_file = tmp_path / "job.toml"
    job_file.write_text(f'scenes = ["{head_files["scene"]}"]\nsize = "96x96"\ndata = ["segmentation"]\n'
                        '[sweep.axes]\n"camera.azimuth" = [30]\n')
    from dermis.batch import read_job

    result = run(read_job(job_file), tmp_path / "out")
    labels = np.asarray(Image.open(tmp_path / "out" / result.rows[0]["outputs"]["segmentation"]))
    assert set(np.unique(labels)) == {0, LABEL_IDS["skin"], LABEL_IDS["ears"], LABEL_IDS["nose"]}


def test_every_entry_is_the_same_bytes_whatever_the_worker_count(tmp_path):
    job = _job(tmp_path, 'data = ["landmarks", "segmentation", "depth", "albedo", "diffuse", "specular"]\n'
                         '[sweep]\nmode = "random"\ncount = 4\n[sweep.axes]\n"camera.azimuth" = { min = -40, max = 40 }\n'
                         '"light.azimuth" = { min = -90, max = 90 }\n')
    one = {r["id"]: r["hashes"] for r in run(job, tmp_path / "one", workers=1).rows}
    two = {r["id"]: r["hashes"] for r in run(job, tmp_path / "two", workers=2).rows}
    assert one == two and all(set(h) == {"final", "data", "landmarks", "segmentation"} for h in one.values())
