"""The animated actor end to end: the default head's expressions posed from every entry point (dermis render
--morph / --animation / --time, sequences and video, batch axes, the viewer's timeline), in settings' one
order, and what each pose does to the picture."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app

runner = CliRunner()
SIZE = (96, 96)


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_line_error(result, *fragments):
    assert result.exit_code == 2, (result.exit_code, result.output)
    text = " ".join(result.output.split())
    assert "Traceback" not in text and "error:" in text
    for fragment in fragments:
        assert fragment in text, (fragment, text)


@pytest.fixture(scope="module")
def head():
    from dermis.scene.scene import load_scene

    return load_scene()


def differs(a, b, level=3) -> int:
    return int((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1) > level).sum())


def test_the_default_head_has_its_expressions_as_morph_targets(head):
    names = set(head.rig.morph_names)
    assert {"brow_raise", "frown", "smile", "jaw_open"} <= names
    assert {e.name for e in head.expressions} <= names
    assert "expressions" in [a.name for a in head.rig.animations]


def test_the_pose_order_scene_then_animation_then_given_morphs(head):
    from dataclasses import replace

    from dermis.settings import scene_pose

    assert scene_pose(head) is None  # a still render draws the mesh as loaded
    k = head.rig.morph_index("smile")
    scene = replace(head, morphs={"smile": 0.25})
    assert scene_pose(scene).weights[k] == 0.25  # the scene's own expression
    animated = scene_pose(scene, "expressions", 0.0)
    assert animated.weights[k] == 0.0  # the animation's weight at 0 s (neutral) over the scene's
    assert scene_pose(scene, "expressions", 0.0, {"smile": 0.7}).weights[k] == 0.7  # --morph over both


def test_a_morph_moves_the_frame_and_the_wrinkles_and_blood_flow_show(head, ctx):
    from dermis.animation.pose import evaluate_pose
    from dermis.render.renderer import Renderer

    with Renderer(head, size=SIZE, ctx=ctx) as r:
        still = r.render()
        r.set_pose(evaluate_pose(head.rig, morphs={"smile": 1.0}))
        smile = r.render()
        params = head.params.copy()
        params.set_technique("wrinkles", False)
        params.set_technique("blood-flow", False)
        bare = r.render(params)
        r.set_pose(None)
        back = r.render()
    assert differs(still, smile) > 100
    assert differs(smile, bare) > 20  # the expression terms change the smiling face
    np.testing.assert_array_equal(still, back)  # a pose of None puts the rest mesh back exactly


def test_the_gpu_pose_matches_the_cpu_deformed_mesh(head, ctx):
    """A render of the GPU-deformed head equals one of the mesh deformed on the CPU and loaded as still."""
    from dataclasses import replace

    from dermis.animation.pose import evaluate_pose
    from dermis.render.renderer import Renderer

    pose = evaluate_pose(head.rig, morphs={"jaw_open": 1.0, "brow_raise": 0.6})
    params = head.params.copy()
    params.set_technique("wrinkles", False)
    params.set_technique("blood-flow", False)
    params.set_technique("shadows", False)  # their fit follows a box that holds the pose, not the pose's own
    with Renderer(head, size=SIZE, ctx=ctx) as r:
        r.set_pose(pose)
        camera = r.camera()  # framed on the rest mesh, kept while it moves
        gpu = r.render(params)
        posed = r.posed_mesh()
    still = replace(head, mesh=posed, rig=None,
                    camera=replace(head.camera, position=tuple(camera.position), target=tuple(camera.target)))
    with Renderer(still, size=SIZE, ctx=ctx) as r:
        cpu = r.render(params)
    assert differs(gpu, cpu, level=2) <= 3


def test_render_morph_flag_and_its_mistakes(tmp_path):
    out = tmp_path / "smile.png"
    result = run("render", "--size", "64x64", "--morph", "smile=1", "--out", out)
    assert result.exit_code == 0, result.output
    assert out.is_file()
    one_line_error(run("render", "--size", "64x64", "--morph", "grin=1", "--out", out), "grin", "smile")
    one_line_error(run("render", "--size", "64x64", "--morph", "smile", "--out", out), "NAME=WEIGHT")
    one_line_error(run("render", "--size", "64x64", "--animation", "walk", "--time", "1", "--out", out),
                   "walk", "expressions")
    one_line_error(run("render", "--size", "64x64", "--time", "2:1", "--out", out), "after the start")


def test_a_sequence_renders_numbered_frames(tmp_path):
    out = tmp_path / "seq.png"
    result = run("render", "--size", "48x48", "--time", "0:1", "--fps", "3", "--out", out)
    assert result.exit_code == 0, result.output
    frames = sorted(tmp_path.glob("seq_*.png"))
    assert [f.name for f in frames] == ["seq_0000.png", "seq_0001.png", "seq_0002.png"]


def test_a_sequence_as_video(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    import imageio_ffmpeg

    out = tmp_path / "expressions.mp4"
    result = run("render", "--size", "64x48", "--time", "1:2", "--fps", "4", "--out", out)
    assert result.exit_code == 0, result.output
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == (64, 48) and len(frames) == 4
    assert not list(tmp_path.glob(".*"))  # no temporary file left beside it
    one_line_error(run("render", "--size", "63x48", "--time", "0:1", "--out", out), "even")
    one_line_error(run("render", "--size", "64x48", "--out", out), "--time A:B")


def test_scene_file_morphs_and_expressions(tmp_path):
    from dermis.scene.scene import load_scene
    from dermis.errors import DermisError

    good = tmp_path / "head.toml"
    good.write_text('[morphs]\nsmile = 0.5\n[expressions.smile]\nwrinkles = [0, 0, 1, 0]\nblood = [0, 1, 0, 0]\n')
    scene = load_scene(good)
    assert scene.morphs == {"smile": 0.5}
    smile = {e.name: e for e in scene.expressions}["smile"]
    assert smile.wrinkles == (0.0, 0.0, 1.0, 0.0) and smile.blood == (0.0, 1.0, 0.0, 0.0)
    bad = tmp_path / "bad.toml"
    bad.write_text("[morphs]\ngrin = 0.5\n")
    with pytest.raises(DermisError, match="grin") as caught:
        load_scene(bad)
    assert "\n" not in str(caught.value)
    bad.write_text("[expressions.smile]\nwrinkles = [0, 2, 0, 0]\n")
    with pytest.raises(DermisError, match="out of range"):
        load_scene(bad)


def test_batch_axes_time_and_morph(tmp_path):
    job = tmp_path / "job.toml"
    job.write_text('scenes = ["default"]\nsize = "48x48"\ndata = ["landmarks"]\n[sweep]\nmode = "zip"\n'
                   '[sweep.axes]\n"morph.jaw_open" = [0.0, 1.0]\n')
    result = run("batch", job, "--out-dir", tmp_path / "out", "--workers", "1")
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in (tmp_path / "out" / "manifest.jsonl").read_text().splitlines()]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    chins = []
    for row in sorted(rows, key=lambda r: r["settings"]["morph.jaw_open"]):
        marks = json.loads((tmp_path / "out" / row["outputs"]["landmarks"]).read_text())["landmarks"]
        chins.append({m["name"]: m for m in marks}["chin_front"]["xyz"][1])
    assert chins[1] < chins[0] - 0.003  # the landmarks follow the open jaw down
    job.write_text('scenes = ["default"]\nsize = "48x48"\n[sweep.axes]\n"morph.grin" = [1.0]\n')
    result = run("batch", job, "--out-dir", tmp_path / "out2", "--workers", "1")
    row = json.loads((tmp_path / "out2" / "manifest.jsonl").read_text().splitlines()[0])
    assert row["status"] == "failed" and "grin" in row["error"]


def test_info_lists_the_expressions():
    result = run("info", "--json")
    data = json.loads(result.output)
    names = [e["name"] for e in data["expressions"]]
    assert {"brow_raise", "frown", "smile", "jaw_open"} <= set(names)
    assert set(data["expressions"][0]["wrinkles"]) == {"forehead", "glabella", "crows_feet", "nasolabial"}


def test_the_viewer_plays_the_animation_and_its_sliders_pose_the_face():
    from dermis.scene.scene import load_scene
    from dermis.viewer.app import Viewer, open_window

    viewer = Viewer(open_window((640, 480), headless=True), load_scene())
    try:
        viewer.frame()
        still = viewer.image.copy()
        assert viewer.timeline.animations == ("expressions",) and "smile" in viewer.timeline.morph_names
        assert ("morph", "smile") in viewer.panel.drawn and ("animation", "play") in viewer.panel.drawn
        viewer.seek(2.0)  # the first expression held
        viewer.frame()
        assert differs(still, viewer.image) > 100
        renders = viewer.renders
        viewer.play(True)
        for _ in range(3):
            viewer.frame()
        assert viewer.renders == renders + 3 and viewer.timeline.time > 2.0  # each frame a new pose
        viewer.play(False)
        viewer.seek(0.0)
        viewer.set_morph("jaw_open", 1.0)  # a slider over the animation, as --morph is
        viewer.frame()
        assert viewer.pose.weights[viewer.renderer.scene.rig.morph_index("jaw_open")] == 1.0
        viewer.frame()  # at rest again after the reduced frames of playing
        assert differs(still, viewer.image) > 100
        viewer.release_morph("jaw_open")  # the slider's right-click: the animation's weight again
        viewer.frame()
        assert viewer.pose.weights[viewer.renderer.scene.rig.morph_index("jaw_open")] == 0.0
        viewer.set_morph("grin", 1.0)
        assert "grin" in viewer.status
    finally:
        viewer.close()


def test_the_texture_space_pipeline_and_transmittance_light_the_posed_face(head, ctx):
    """The UV-space light is lit from the deformed vertex buffer, the transmittance's depths from the posed shadow maps."""
    from dermis.animation.pose import evaluate_pose
    from dermis.render.renderer import Renderer

    params = head.params.copy()
    params.set_technique("transmittance", True)
    with Renderer(head, size=SIZE, ctx=ctx) as r:
        still = r.render(params, pipeline="texture-space", ts_size=256, encoding="linear")
        r.set_pose(evaluate_pose(head.rig, morphs={"jaw_open": 1.0}))
        posed = r.render(params, pipeline="texture-space", ts_size=256, encoding="linear")
        irradiance = r.render(params, layer="texture-space-irradiance", pipeline="texture-space", ts_size=256,
                              encoding="linear")
        r.set_pose(None)
        rest = r.render(params, layer="texture-space-irradiance", pipeline="texture-space", ts_size=256,
                        encoding="linear")
    assert np.isfinite(posed).all()
    assert (np.abs(posed - still)[..., :3].max(axis=-1) > 1e-2).mean() > 0.01
    assert (np.abs(irradiance - rest)[..., :3].max(axis=-1) > 1e-2).mean() > 0.005  # the light in UV space moved


def test_the_shadow_maps_hold_still_while_the_face_moves_and_refit_when_it_leaves_them(head, ctx):
    """A projection that followed every pose would crawl the shadow edges over a face changing expression."""
    from dermis.animation.pose import evaluate_pose
    from dermis.animation.rig import Pose, posed_bounds
    from dermis.render.renderer import Renderer

    with Renderer(head, size=SIZE, ctx=ctx) as r:
        r.set_pose(evaluate_pose(head.rig, "expressions", 1.0))
        fit = r._shadow_center.copy(), r._shadow_radius
        for t in (1.5, 3.0, 4.5, 6.0):
            r.set_pose(evaluate_pose(head.rig, "expressions", t))
            np.testing.assert_array_equal(r._shadow_center, fit[0])
            assert r._shadow_radius == fit[1]
        r.render()  # the same projection the frames draw with
        far = Pose(np.full(head.rig.morph_count, 30.0), np.zeros((0, 4, 4)))  # past any margin
        r.set_pose(far)
        lo, hi = posed_bounds(head.rig, far)
        assert r._shadow_radius > fit[1]
        assert np.linalg.norm(hi - lo) / 2 <= r._shadow_radius
        r.set_pose(None)
        rest_lo, rest_hi = head.mesh.bounds()
        assert r._shadow_radius == pytest.approx(float(np.linalg.norm(rest_hi - rest_lo)) / 2, rel=1e-6)  # the rest fit
