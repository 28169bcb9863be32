"""The one order of settings (dermis.settings): every entry point layers a scene's values the same way."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image
from typer.testing import CliRunner

from dermis.batch import parse_job, run
from dermis.cli import app
from dermis.scene.scene import load_scene

SCENE = """
[params]
rim_intensity = 1.2
env_diffuse_intensity = 1.5
[techniques]
rim = true
"""
LOOK = "[params]\nspecular_power = 60.0\n[techniques]\nsss = false\n"


def _files(tmp_path: Path) -> tuple[Path, Path]:
    scene, look = tmp_path / "scene.toml", tmp_path / "look.toml"
    scene.write_text(SCENE)  # on the embedded default head: no mesh named
    look.write_text(LOOK)
    return scene, look


def test_a_preset_and_a_shading_stay_under_the_scene_files_values(tmp_path):
    scene, look = _files(tmp_path)
    params = load_scene(scene, preset="backlit", shading="physical", look=look, values={"sweat": 0.4},
                        switches={"ao": False}).params
    assert params["rim_intensity"] == 1.2 and params["env_diffuse_intensity"] == 1.5  # not the preset's
    assert params.enabled("rim")  # the scene's [techniques] over the physical shading's switch
    assert params.enabled("specular-physical") and not params.enabled("ramp")  # the rest of the shading holds
    assert params["specular_power"] == 60.0 and not params.enabled("sss")  # the look given for this render
    assert params["sweat"] == 0.4 and not params.enabled("ao")  # the values given for this render, last


def test_dermis_render_and_a_batch_item_give_the_same_pixels(tmp_path):
    scene, look = _files(tmp_path)
    rendered = tmp_path / "render.png"
    result = CliRunner().invoke(app, ["render", str(scene), "--preset", "backlit", "--shading", "physical",
                                      "--look", str(look), "--set", "sweat=0.4", "--disable", "ao",
                                      "--size", "64x48", "--out", str(rendered)])
    assert result.exit_code == 0, result.output
    job = parse_job({"scenes": ["scene.toml"], "size": "64x48", "sweep": {"axes": {
        "preset": ["backlit"], "shading": ["physical"], "look": ["look.toml"], "set.sweat": [0.4],
        "technique.ao": [False]}}}, tmp_path / "job.toml")
    (row,) = run(job, tmp_path / "out", workers=1).rows
    assert row["status"] == "ok", row["error"]
    batch = np.asarray(Image.open(tmp_path / "out" / row["outputs"]["final"]))
    assert np.array_equal(batch, np.asarray(Image.open(rendered)))
