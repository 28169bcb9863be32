"""Look files: a parameter set and switches as TOML, read by `dermis render --look` and scene files."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from dermis.cli import app
from dermis.errors import DermisError
from dermis.look import look_text, read_look, write_look
from dermis.params import PARAMETERS, TECHNIQUES, Params
from dermis.scene.scene import load_scene

runner = CliRunner()


def _changed_params() -> Params:
    params = Params()
    params.apply_shading("physical")
    params["specular_power"] = 77.5
    params["rim_color"] = (0.1, 0.2, 0.3)
    params["exposure"] = 0.3333333333333333  # a value TOML must carry exactly
    params.set_technique("bump", False)
    return params


def test_a_saved_look_round_trips_every_value_and_switch(tmp_path):
    params = _changed_params()
    path = write_look(tmp_path / "look.toml", params, "test")
    look = read_look(path)
    restored = Params()
    restored.set_technique("rim", False)  # whatever came before: a saved look names every switch
    restored["sweat"] = 0.9
    look.apply(restored)
    assert restored.values() == params.values() and restored.techniques() == params.techniques()
    text = path.read_text()
    assert set(look.params) == {p.name for p in PARAMETERS} and set(look.techniques) == {t.name for t in TECHNIQUES}
    assert "specular_power = 77.5  # changed" in text and "# §4 Specular and perspiration" in text


def test_a_hand_written_look_changes_only_what_it_names(tmp_path):
    path = tmp_path / "partial.toml"
    path.write_text('shading = "physical"\n[params]\nspecular_power = 60\n[techniques]\nrim = true\n')
    params = Params()
    params["sweat"] = 0.4
    read_look(path).apply(params)
    assert params["specular_power"] == 60 and params["sweat"] == 0.4
    assert params.enabled("rim") and params.enabled("transmittance")  # physical first, then the switch


@pytest.mark.parametrize("content, fragment", [
    ("[params]\nspecular_power = 9000\n", "'specular_power' = 9000 is out of range"),
    ("[params]\nspecular_powr = 9\n", "did you mean 'specular_power'"),
    ("[techniques]\nrim = 1.5\n", "techniques.rim"),
    ('shading = "glossy"\n', "shading"),
    ("colour = 1\n", "unknown key(s) colour"),
    ("[params\n", "not a valid look file"),
    ("[params]\nrim_color = [1, 2]\n", "three numbers"),
    ("[params]\nexposure = nan\n", "out of range"),
])
def test_bad_look_files_are_one_line_naming_the_file(tmp_path, content, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(content)
    with pytest.raises(DermisError, match=None) as info:
        read_look(path)
    message = str(info.value)
    assert str(path) in message and fragment in message and "\n" not in message
    result = runner.invoke(app, ["render", "--look", str(path), "--out", str(tmp_path / "x.png")])
    assert result.exit_code == 2 and "Traceback" not in result.output and not (tmp_path / "x.png").exists()


def test_render_look_and_a_scene_files_look_render_the_same(tmp_path):
    params = _changed_params()
    write_look(tmp_path / "look.toml", params)
    direct, via_scene = tmp_path / "direct.png", tmp_path / "scene.png"
    result = runner.invoke(app, ["render", "--look", str(tmp_path / "look.toml"), "--size", "96x96", "--out", str(direct)])
    assert result.exit_code == 0, result.output
    (tmp_path / "scene.toml").write_text('look = "look.toml"\n[params]\nsweat = 0.0\n')
    result = runner.invoke(app, ["render", str(tmp_path / "scene.toml"), "--size", "96x96", "--out", str(via_scene)])
    assert result.exit_code == 0, result.output
    assert np.array_equal(np.asarray(Image.open(direct)), np.asarray(Image.open(via_scene)))
    # a scene file's own values come after its look; the caller's --look after the scene file
    (tmp_path / "scene2.toml").write_text('look = "look.toml"\n[params]\nspecular_power = 20\n')
    assert load_scene(tmp_path / "scene2.toml").params["specular_power"] == 20
    assert load_scene(tmp_path / "scene2.toml", look=tmp_path / "look.toml").params["specular_power"] == 77.5


def test_look_text_is_valid_toml_for_every_default():
    import tomllib

    data = tomllib.loads(look_text(Params()))
    assert set(data) == {"params", "techniques"}
