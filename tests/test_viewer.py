"""`dermis view`: the viewer driven headless through its own input methods, its generated panel,
shader hot reload, the command line, and one real GLFW window under Xvfb."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app
from dermis.params import LAYER_NAMES, PARAMETERS, PIPELINES, PRESET_NAMES, TECHNIQUES

SIZE = (640, 480)  # the panel is 430 wide: the head's image shows right of it
IMAGE_XY = (560, 240)  # a point on the image, outside the panel
TITLE_BAR = 24  # the panel's title bar covers what is scrolled under it
runner = CliRunner()


def changed(a, b, pixels=200, level=3):
    """At least ``pixels`` pixels of two uint8 images differ by more than ``level`` in some channel."""
    if a.shape != b.shape:
        return True
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1)
    return int((diff > level).sum()) >= pixels


@pytest.fixture(scope="module")
def viewer():
    from dermis.scene.scene import load_scene
    from dermis.viewer.app import Viewer, open_window

    v = Viewer(open_window(SIZE, headless=True), load_scene())
    v.frame()
    yield v
    v.close()


@pytest.fixture
def fresh(viewer):
    """The module's viewer back at its start: camera, parameters, techniques, layer, lights; one frame drawn."""
    from dermis.params import TECHNIQUES as TECHS

    viewer.reset_camera()
    viewer.reset_params()
    for t in TECHS:
        viewer.params.set_technique(t.name, t.default)
    viewer.set_pipeline("single-pass")
    viewer.set_layer("final")
    viewer.reset_lights()
    viewer.set_target_fps(24.0)
    viewer.set_compare("off", layout="split")
    viewer.compare.divider = 0.5
    viewer.status = ""
    viewer.show_ui = True
    viewer.frame()
    viewer.frame()  # a second frame: the panel's rects settle
    assert viewer.error is None, viewer.error
    return viewer


def drag(v, start, delta, button=None, modifiers=None, steps=4):
    button = button or v.window.mouse.left
    x, y = start
    v.mouse_position_event(x, y, 0, 0)  # the pointer gets there first, as with a real mouse
    v.frame()
    v.mouse_press_event(x, y, button, modifiers)
    for _ in range(steps):
        dx, dy = delta[0] / steps, delta[1] / steps
        x, y = x + dx, y + dy
        v.mouse_drag_event(x, y, dx, dy)
    v.mouse_release_event(x, y, button)


def scroll_into_view(v, key):
    """Wheel the panel (real ImGui scrolling) until the widget ``key`` is inside the window; its rect."""
    for _ in range(40):
        x0, y0, x1, y1 = v.panel.drawn[key]
        if y0 >= TITLE_BAR and y1 <= v.window.height:
            return x0, y0, x1, y1
        v.mouse_position_event(100, v.window.height / 2, 0, 0)
        v.mouse_scroll_event(0, 1 if y0 < TITLE_BAR else -1)
        v.frame()
    raise AssertionError(f"{key} never scrolled into view")


def click(v, key, fx=0.5):
    """A real ImGui click at ``fx`` across a widget's rect (press and release on separate frames)."""
    x0, y0, x1, y1 = scroll_into_view(v, key)
    x, y = x0 + (x1 - x0) * fx, (y0 + y1) / 2
    v.mouse_position_event(x, y, 0, 0)
    v.frame()
    v.mouse_press_event(x, y, v.window.mouse.left)
    v.frame()
    v.mouse_release_event(x, y, v.window.mouse.left)
    v.frame()  # a checkbox toggles on release, in this frame's panel
    v.frame()  # and the next frame renders what changed


class Shift:
    shift, ctrl, alt = True, False, False


# --- the panel is the parameter table ----------------------------------------------------------------
def test_the_panel_says_where_the_albedo_comes_from(fresh):
    from dermis.viewer.panel import albedo_source

    assert ("scene", "albedo-source") in fresh.panel.drawn
    scene = fresh.renderer.scene
    assert albedo_source(scene).startswith("albedo: the colour map (")
    bare = replace(scene, maps={k: m for k, m in scene.maps.items() if k != "color"})
    assert "the scene has no colour map" in albedo_source(bare)


def test_panel_lists_exactly_the_parameter_table(fresh):
    from dermis.viewer.panel import controls

    drawn = list(fresh.panel.drawn)
    assert [n for k, n in drawn if k in ("slider", "color", "rgb")] == [p.name for p in PARAMETERS]
    assert {n for k, n in drawn if k == "color"} == {p.name for p in PARAMETERS if p.kind == "color"}
    assert {n for k, n in drawn if k == "rgb"} == {p.name for p in PARAMETERS if p.kind == "rgb"}
    assert [n for k, n in drawn if k == "technique"] == [t.name for t in TECHNIQUES]
    assert [n for k, n in drawn if k == "preset"] == list(PRESET_NAMES)
    assert fresh.panel.combo_items["layer"] == LAYER_NAMES
    assert fresh.panel.combo_items["pipeline"] == PIPELINES
    assert fresh.panel.combo_items["ts-size"][0] == "auto"
    generated = controls()
    assert [c.name for c in generated if c.kind in ("slider", "color", "rgb")] == [p.name for p in PARAMETERS]
    assert [c.name for c in generated if c.kind == "layer"] == list(LAYER_NAMES)
    # the panel's source names no parameter, technique or layer by hand
    source = (Path(__file__).parents[1] / "src/dermis/viewer/panel.py").read_text()
    for name in [p.name for p in PARAMETERS] + [t.name for t in TECHNIQUES] + list(LAYER_NAMES[1:]):
        assert f'"{name}"' not in source, name


def test_controls_are_grouped_under_the_tables_sections(fresh):
    from dermis.params import SECTIONS

    drawn = fresh.panel.drawn
    headers = [n for k, n in drawn if k == "section"]
    assert headers == [section.name for section in SECTIONS]
    tops = [drawn[("section", name)][1] for name in headers] + [float("inf")]
    for entry, kind in [(p, {"color": "color", "rgb": "rgb"}.get(p.kind, "slider")) for p in PARAMETERS] + \
            [(t, "technique") for t in TECHNIQUES]:
        k = headers.index(entry.section)
        assert tops[k] < drawn[(kind, entry.name)][1] < tops[k + 1], (entry.name, entry.section)
    # a section's header folds it: its controls are no longer drawn
    click(fresh, ("section", "specular"), fx=0.1)
    assert ("slider", "specular_power") not in fresh.panel.drawn and ("slider", "rim_power") in fresh.panel.drawn
    click(fresh, ("section", "specular"), fx=0.1)
    assert ("slider", "specular_power") in fresh.panel.drawn


def test_the_filter_searches_names_and_docs_across_sections(fresh):
    fresh.panel.filter_text = "beads"  # in sweat_contrast's and sweat_power's docs, not their names
    fresh.frame()
    names = {n for k, n in fresh.panel.drawn if k in ("slider", "color", "technique")}
    assert {"sweat_contrast", "sweat_power"} <= names and "exposure" not in names and "ramp" not in names
    assert [n for k, n in fresh.panel.drawn if k == "section"] == ["specular"]
    fresh.panel.filter_text = "ramp"
    fresh.frame()
    names = {n for k, n in fresh.panel.drawn if k in ("slider", "technique")}
    assert {"ramp_strength", "ramp_outdoor", "ramp"} <= names
    fresh.panel.filter_text = ""
    fresh.frame()


def test_right_click_resets_a_technique_to_its_default(fresh):
    fresh.set_technique("rim", False)
    fresh.frame()
    x0, y0, x1, y1 = scroll_into_view(fresh, ("technique", "rim"))
    x, y = x0 + 5, (y0 + y1) / 2
    fresh.mouse_position_event(x, y, 0, 0)
    fresh.frame()
    fresh.mouse_press_event(x, y, fresh.window.mouse.right)
    fresh.frame()
    fresh.mouse_release_event(x, y, fresh.window.mouse.right)
    fresh.frame()
    assert fresh.params.enabled("rim") is True


def _head_box_on_screen(v):
    """The head's bounding box projected to window pixels (x0, y0, x1, y1), as the viewer draws it."""
    lo, hi = v.renderer.scene.mesh.bounds()
    w, h = v.renderer.size
    cam = v.renderer.camera()
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    clip = corners @ (cam.projection_matrix(w / h) @ cam.view_matrix()).T
    ndc = clip[:, :2] / clip[:, 3:]
    left, top, rect_w, rect_h = v.image_rect()
    xs = left + (ndc[:, 0] + 1) / 2 * rect_w
    ys = top + (1 - ndc[:, 1]) / 2 * rect_h
    return xs.min(), ys.min(), xs.max(), ys.max()


def test_the_head_is_framed_in_the_area_the_panel_leaves_free(fresh):
    from dermis.viewer.panel import PANEL_WIDTH

    x0, y0, x1, y1 = _head_box_on_screen(fresh)
    assert x0 >= PANEL_WIDTH - 0.5 and x1 <= SIZE[0] + 0.5 and y0 >= -0.5 and y1 <= SIZE[1] + 0.5
    assert x1 - x0 > 0.6 * (SIZE[0] - PANEL_WIDTH) or y1 - y0 > 0.6 * SIZE[1], "framed, not a speck"
    # the panel hidden: framed again in the whole window, the orbit's direction kept
    yaw = fresh.orbit.yaw
    fresh.show_ui = False
    fresh.frame()
    x0, y0, x1, y1 = _head_box_on_screen(fresh)
    assert fresh.renderer.size == SIZE and fresh.orbit.yaw == yaw
    assert x0 >= -0.5 and x1 <= SIZE[0] + 0.5 and y0 >= -0.5 and y1 <= SIZE[1] + 0.5
    assert y1 - y0 > 0.6 * SIZE[1] or x1 - x0 > 0.6 * SIZE[0]
    # and a resized window frames it again
    fresh.show_ui = True
    fresh.frame()
    assert _head_box_on_screen(fresh)[0] >= PANEL_WIDTH - 0.5


def test_a_look_saved_in_the_viewer_renders_the_same_from_the_command_line(fresh, tmp_path):
    from PIL import Image

    fresh.apply_shading("physical")
    fresh.set_param("spec_roughness", 0.45)
    fresh.set_technique("transmittance", False)
    fresh.frame()
    look = tmp_path / "tuned.toml"
    fresh.panel.look_text = str(look)
    click(fresh, ("look", "save"))
    assert look.is_file() and "saved look" in fresh.status
    w, h = fresh.image_rect()[2:]
    out = tmp_path / "render.png"
    result = runner.invoke(app, ["render", "--look", str(look), "--size", f"{w}x{h}", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert np.array_equal(np.asarray(Image.open(out)), fresh.image[..., :3])
    # loaded back into a viewer set otherwise, the same image again
    before = fresh.image.copy()
    fresh.reset_params()
    fresh.apply_shading("paper")
    fresh.frame()
    assert changed(before, fresh.image)
    click(fresh, ("look", "load"))
    assert "loaded look" in fresh.status and np.array_equal(fresh.image, before)
    # a folder that is not there: shown, nothing written
    fresh.save_look(tmp_path / "missing" / "look.toml")
    assert "look not saved" in fresh.status and "does not exist" in fresh.status
    assert not (tmp_path / "missing").exists()
    # a bad file: shown, nothing changes
    (tmp_path / "bad.toml").write_text("[params]\nrim_power = -1\n")
    fresh.load_look(tmp_path / "bad.toml")
    assert "look not loaded" in fresh.status and "rim_power" in fresh.status


def _render_as_cli(tmp_path, name, w, h, *args):
    from PIL import Image

    out = tmp_path / f"{name}.png"
    result = runner.invoke(app, ["render", "--size", f"{w}x{h}", "--out", str(out), *args])
    assert result.exit_code == 0, result.output
    return np.asarray(Image.open(out))


def test_compare_split_shows_each_side_as_dermis_render_draws_it(fresh, tmp_path):
    from dermis.viewer.compare_view import split_column

    from dermis.viewer.compare_view import KINDS

    # the panel's combo offers every kind but the reference, which needs a canonical scene
    assert fresh.panel.combo_items["compare"] == tuple(k for k in KINDS if k != "reference")
    fresh.set_compare("look", shading="physical", layout="split")  # what choosing in the combo calls
    fresh.frame()
    w, h = fresh.image_rect()[2:]
    assert fresh.image.shape[:2] == (h, w)
    paper = _render_as_cli(tmp_path, "paper", w, h)
    physical = _render_as_cli(tmp_path, "physical", w, h, "--shading", "physical")
    x = split_column(w, 0.5)
    assert np.array_equal(fresh.image[:, :x, :3], paper[:, :x])
    assert np.array_equal(fresh.image[:, x:, :3], physical[:, x:])
    assert fresh.compare.labels == ("paper look", "physical look")
    # dragging the divider moves it, without rendering again
    renders = fresh.renders
    divider = fresh.divider_x()
    y = IMAGE_XY[1]
    fresh.mouse_position_event(divider, y, 0, 0)
    fresh.frame()
    fresh.mouse_press_event(divider, y, fresh.window.mouse.left)
    fresh.mouse_drag_event(divider - 40, y, -40, 0)
    fresh.mouse_release_event(divider - 40, y, fresh.window.mouse.left)
    fresh.frame()
    assert fresh.renders == renders and fresh.compare.divider < 0.5
    x = split_column(w, fresh.compare.divider)
    assert np.array_equal(fresh.image[:, x:, :3], physical[:, x:]) and x < split_column(w, 0.5)
    fresh.set_compare("off")
    fresh.frame()
    assert np.array_equal(fresh.image[..., :3], paper)


def test_compare_side_by_side_technique_and_layer(fresh, tmp_path):
    fresh.set_compare("technique", technique="rim", layout="side by side")
    fresh.frame()
    w, h = fresh.image_rect()[2:]
    half = w // 2
    assert fresh.image.shape[:2] == (h, 2 * half)
    on = _render_as_cli(tmp_path, "on", half, h)
    off = _render_as_cli(tmp_path, "off", half, h, "--disable", "rim")
    assert np.array_equal(fresh.image[:, :half, :3], on) and np.array_equal(fresh.image[:, half:, :3], off)
    assert fresh.compare.labels == ("rim on", "rim off")
    fresh.set_compare("layer", layer="specular")
    fresh.frame()
    specular = _render_as_cli(tmp_path, "spec", half, h, "--layer", "specular")
    assert np.array_equal(fresh.image[:, half:, :3], specular)
    # what it cannot do is shown, not raised
    fresh.set_compare("reference")
    assert "canonical scene" in fresh.status and fresh.compare.kind == "layer"
    fresh.set_compare("look file")
    assert "load one first" in fresh.status
    fresh.set_compare("off", layout="split")


def test_compare_against_a_look_file(fresh, tmp_path):
    from dermis.look import write_look

    look = fresh.params.copy()
    look["specular_intensity"] = 3.0
    write_look(tmp_path / "shiny.toml", look)
    fresh.load_compare_look(tmp_path / "shiny.toml")
    fresh.frame()
    assert fresh.compare.kind == "look file" and fresh.compare.labels[1].startswith("look ")
    a, b = fresh.compare.images
    assert changed(a, b)
    fresh.set_compare("off")


def test_compare_with_the_path_traced_reference_of_a_canonical_scene(tmp_path):
    from dermis.reference.compare import coverage, flip_mean
    from dermis.viewer.app import Viewer, open_window
    from dermis.viewer.compare_view import reference_side

    reference = reference_side("head-back")
    with Viewer(open_window(SIZE, headless=True), reference.scene, reference=reference) as v:
        v.frame()
        v.set_compare("reference", layout="side by side")
        v.frame()
        h, w = reference.image.shape[:2]
        assert v.image.shape[:2] == (h, 2 * w)
        linear = v.renderer.render(v.params, encoding="linear", size=(w, h))
        assert np.array_equal(v.image[:, :w, :3], reference.pixels(linear)[..., :3])
        assert np.array_equal(v.image[:, w:, :3], reference.pixels(reference.image)[..., :3])
        expected = flip_mean(linear, reference.image, coverage(reference.image))
        assert v.compare.flip_mean == pytest.approx(expected, rel=1e-6) and 0.0 < expected < 1.0
        assert ("compare", "flip_mean") in v.panel.drawn
        v.set_compare(show_flip=True)
        v.frame()
        assert v.compare.labels[1] == "FLIP error" and changed(v.image[:, w:], reference.pixels(reference.image))
        # orbiting does not move the reference's camera
        image = v.image.copy()
        drag(v, (560, 240), (80, 0))
        v.frame()
        assert np.array_equal(v.image, image)


def test_view_compare_flag_starts_in_compare_mode(tmp_path):
    from PIL import Image

    shot = tmp_path / "compare.png"
    result = runner.invoke(app, ["view", "--headless", "--size", "200x150", "--compare", "look:physical",
                                 "--compare-layout", "side-by-side", "--screenshot", str(shot)])
    assert result.exit_code == 0, result.output
    image = np.asarray(Image.open(shot))
    assert image.shape == (150, 200, 3)
    paper = _render_as_cli(tmp_path, "paper", 100, 150)
    physical = _render_as_cli(tmp_path, "physical", 100, 150, "--shading", "physical")
    assert np.array_equal(image[:, :100], paper) and np.array_equal(image[:, 100:], physical)
    result = runner.invoke(app, ["view", "head-back", "--headless", "--preset", "backlit"])
    assert result.exit_code == 2 and "--preset would not match" in result.output
    for bad, fragment in (("reference", "canonical scene"), ("technique:rimm", "did you mean 'rim'"),
                          ("look-file:missing.toml", "not found"), ("sideways", "--compare sideways")):
        result = runner.invoke(app, ["view", "--headless", "--compare", bad])
        assert result.exit_code == 2 and fragment in result.output and "Traceback" not in result.output, result.output


def test_the_look_buttons_switch_between_the_paper_and_the_physical_look(fresh):
    from dermis.params import SHADING_NAMES

    assert [n for k, n in fresh.panel.drawn if k == "shading"] == list(SHADING_NAMES)
    before = fresh.image.copy()
    click(fresh, ("shading", "physical"))
    assert fresh.params.enabled("transmittance") and not fresh.params.enabled("ramp")
    assert changed(before, fresh.image)
    click(fresh, ("shading", "paper"))
    assert not fresh.params.enabled("transmittance") and fresh.params.enabled("ramp")


def test_a_slider_click_sets_the_parameter_and_changes_the_image(fresh):
    name = PARAMETERS[0].name  # the first slider: at the top of the parameter list
    before, renders = fresh.image.copy(), fresh.renders
    click(fresh, ("slider", name), fx=0.8)
    p = PARAMETERS[0]
    assert fresh.params[name] > p.default + 0.4 * (p.max - p.default), fresh.params[name]
    assert fresh.renders > renders
    assert changed(before, fresh.image)


def test_a_technique_checkbox_click_toggles_it_and_changes_the_image(fresh):
    name = "specular"
    before = fresh.image.copy()
    click(fresh, ("technique", name), fx=0.05)
    assert fresh.params.enabled(name) is False
    assert changed(before, fresh.image)


def test_a_parameter_through_the_panel_path_changes_the_image(fresh):
    before = fresh.image.copy()
    fresh.set_param("specular_tint", (1.0, 0.0, 0.0))  # what the colour picker calls
    fresh.set_param("specular_intensity", 4.0)
    fresh.frame()
    assert changed(before, fresh.image)
    fresh.set_param("specular_power", 1e6)  # out of range: refused, shown, nothing breaks
    assert "out of range" in fresh.status and fresh.params["specular_power"] != 1e6


def test_orbit_drag_changes_the_image_and_idle_frames_do_not_render(fresh):
    before, renders = fresh.image.copy(), fresh.renders
    for _ in range(3):
        fresh.frame()
    assert fresh.renders == renders, "an idle viewer must not render again"
    yaw = fresh.orbit.yaw
    drag(fresh, IMAGE_XY, (60, 0))
    fresh.frame()
    assert fresh.orbit.yaw != yaw
    assert fresh.renders == renders + 1
    assert changed(before, fresh.image)
    # a drag that starts on the panel moves the panel's widgets, never the camera
    yaw = fresh.orbit.yaw
    drag(fresh, (200, 700 if SIZE[1] > 700 else SIZE[1] - 5), (60, 0))
    assert fresh.orbit.yaw == yaw


def test_a_drag_renders_at_the_learned_reduced_size_and_the_full_one_after(fresh):
    full = fresh.image.shape[:2]
    fresh.adaptive.scale = 0.5  # as if learned from slow frames
    x, y = IMAGE_XY
    fresh.mouse_position_event(x, y, 0, 0)
    fresh.frame()
    fresh.mouse_press_event(x, y, fresh.window.mouse.left)
    for i in range(3):  # the scale moves a step a frame at most from what it learns: below full here
        fresh.mouse_drag_event(x + 10 * (i + 1), y, 10, 0)
        full_w, full_h = fresh.image_rect()[2:]
        w, h = fresh.adaptive.size((full_w, full_h), True)
        assert w < full_w and h < full_h
        fresh.frame()
        assert fresh.image.shape[:2] == (h, w) and fresh.reduced
    assert ("status", "reduced") in fresh.panel.drawn, "the panel shows the reduced resolution"
    fresh.mouse_release_event(x + 30, y, fresh.window.mouse.left)
    fresh.frame()  # the drag ended: this frame renders the full image
    assert fresh.image.shape[:2] == full and not fresh.reduced
    renders = fresh.renders
    fresh.frame()
    assert fresh.renders == renders, "at rest, nothing renders again"
    # the window shows the reduced image scaled up to fill it, the head where the full image has it
    def head_columns(image):
        cols = np.nonzero((np.abs(image[..., :3].astype(int) - image[2, 2, :3].astype(int)).max(axis=2) > 20).any(axis=0))[0]
        return cols.min() / image.shape[1], cols.max() / image.shape[1]

    fresh.show_ui = False
    fresh.frame()
    at_rest = head_columns(fresh.window_pixels())
    fresh.adaptive.scale = 0.5
    fresh.mouse_press_event(x, y, fresh.window.mouse.left)
    fresh.mouse_drag_event(x + 1, y, 1, 0)
    fresh.frame()
    moving = head_columns(fresh.window_pixels())
    fresh.mouse_release_event(x + 1, y, fresh.window.mouse.left)
    assert fresh.reduced
    np.testing.assert_allclose(moving, at_rest, atol=0.03)


def test_a_drag_at_full_resolution_when_adaptive_is_off(fresh):
    fresh.set_target_fps(0.0)
    fresh.adaptive.scale = 0.5
    full = fresh.image.shape[:2]
    drag(fresh, IMAGE_XY, (30, 0))
    assert fresh.image.shape[:2] == full
    x, y = IMAGE_XY
    fresh.mouse_press_event(x, y, fresh.window.mouse.left)
    fresh.mouse_drag_event(x + 10, y, 10, 0)
    fresh.frame()
    fresh.mouse_release_event(x + 10, y, fresh.window.mouse.left)
    assert fresh.image.shape[:2] == full and not fresh.reduced


def test_adaptive_resolution_learns_a_scale_that_holds_the_frame_rate():
    from dermis.viewer.adaptive import SCALE_STEPS, AdaptiveResolution

    # a frame whose render costs 10 ms fixed plus 90 ms at full size, with 10 ms of panel and display
    def render_ms(scale):
        return 10.0 + 90.0 * scale * scale

    adaptive = AdaptiveResolution(target_fps=25.0)  # 40 ms a frame: the render may take 30
    for _ in range(12):
        ms = render_ms(adaptive.scale)
        adaptive.record(True, ms + 10.0, ms)
    fitting = max(s for s in SCALE_STEPS if render_ms(s) <= 30.0)
    assert adaptive.scale == fitting, (adaptive.scale, fitting)
    assert adaptive.size((1280, 720), True) == (round(1280 * fitting), round(720 * fitting))
    assert adaptive.size((1280, 720), False) == (1280, 720)
    # frames become cheap (a smaller head): the scale climbs back a step at a time
    steps = []
    for _ in range(16):
        adaptive.record(True, 12.0, 2.0)
        steps.append(adaptive.scale)
    assert steps[-1] == 1.0 and all(b - a <= 0.125 + 1e-9 for a, b in zip([fitting] + steps, steps))
    # frames drawn at rest teach nothing
    before = list(adaptive.seen)
    adaptive.record(False, 500.0, 490.0)
    assert list(adaptive.seen) == before


def test_zoom_pan_views_and_reset(fresh):
    from dermis.viewer.camera import view_yaw

    start = fresh.orbit.position().copy()
    fresh.mouse_position_event(*IMAGE_XY, 0, 0)
    fresh.mouse_scroll_event(0, 2)
    assert fresh.orbit.distance < np.linalg.norm(start - fresh.orbit.target)
    target = fresh.orbit.target.copy()
    drag(fresh, IMAGE_XY, (30, 10), button=fresh.window.mouse.right)
    assert not np.allclose(target, fresh.orbit.target)
    keys = fresh.keys
    fresh.key_event(keys.NUMBER_2, keys.ACTION_PRESS, fresh.window.modifiers)  # left
    assert math.isclose(fresh.orbit.yaw, view_yaw("left"), abs_tol=1e-6)
    fresh.key_event(keys.R, keys.ACTION_PRESS, fresh.window.modifiers)
    assert np.allclose(fresh.orbit.position(), start)
    fresh.frame()
    spec = fresh.renderer.scene.camera
    assert np.allclose(spec.position, start) and spec.target is not None


def test_shift_drag_moves_the_key_light(fresh):
    before = fresh.image.copy()
    vector = fresh.renderer.scene.lights[0].vector
    drag(fresh, IMAGE_XY, (-120, 0), modifiers=Shift)
    fresh.frame()
    assert fresh.renderer.scene.lights[0].vector != vector
    assert changed(before, fresh.image)
    fresh.set_key_light(azimuth=0.0, elevation=0.0)
    az, el = fresh.key_light_angles()
    assert abs(az) < 1e-6 and abs(el) < 1e-6


def test_layer_pipeline_and_preset_switches(fresh):
    before = fresh.image.copy()
    fresh.set_layer("normals")
    fresh.frame()
    assert changed(before, fresh.image)
    fresh.set_layer("texture-space-blurred")  # belongs to the texture-space pipeline: switched to it
    assert fresh.pipeline == "texture-space"
    fresh.set_ts_size(128)
    fresh.frame()
    assert fresh.error is None, fresh.error
    assert fresh.image.shape[:2] == (128, 128)
    fresh.set_pipeline("single-pass")
    assert fresh.layer == "final"
    lights = fresh.renderer.scene.lights
    fresh.apply_preset("backlit")
    fresh.frame()
    assert fresh.renderer.scene.lights != lights
    assert fresh.timings and all(ms >= 0 for ms in fresh.timings.values())


def test_screenshot_key_saves_the_render_and_with_the_panel(fresh, tmp_path, monkeypatch):
    from PIL import Image

    monkeypatch.chdir(tmp_path)
    keys = fresh.keys
    fresh.key_event(keys.P, keys.ACTION_PRESS, fresh.window.modifiers)
    fresh.key_event(keys.F12, keys.ACTION_PRESS, Shift)
    fresh.frame()
    shots = sorted(tmp_path.glob("dermis-*.png"))
    assert len(shots) == 2
    plain, with_panel = (np.asarray(Image.open(p)) for p in shots)
    left, _, width, height = fresh.image_rect()
    assert left > 0 and plain.shape == (height, width, 3) and with_panel.shape == (SIZE[1], SIZE[0], 3)
    assert np.array_equal(plain, fresh.image[..., :3])
    assert np.array_equal(plain, with_panel[:, left:, :3])  # the image fills the area right of the panel, exactly


def test_shader_hot_reload_shows_compile_errors_and_recovers(fresh, tmp_path, monkeypatch):
    from dermis.render import shader_source
    from dermis.viewer.hot_reload import drop_programs

    shaders = tmp_path / "shaders"
    shutil.copytree(Path(str(shader_source.shader_dir())), shaders)
    monkeypatch.setattr(shader_source, "_shader_dir_override", str(shaders))
    try:
        fresh.reload_shaders()
        fresh.frame()
        assert fresh.error is None, fresh.error
        good, renders = fresh.image.copy(), fresh.renders
        skin = shaders / "skin.frag"
        text = skin.read_text()
        skin.write_text(text + "\nthis is not GLSL;\n")
        assert fresh.watcher.poll(force=True)
        fresh.reload_shaders()
        fresh.frame()
        assert fresh.error and "GLSL compile failed" in fresh.error
        assert fresh.renders == renders and np.array_equal(fresh.image, good)  # the last good image stays
        fresh.frame()  # and the viewer keeps drawing
        skin.write_text(text)
        assert fresh.watcher.poll(force=True)
        fresh.reload_shaders()
        fresh.frame()
        assert fresh.error is None, fresh.error
        assert fresh.renders == renders + 1
    finally:
        monkeypatch.undo()
        drop_programs(fresh.renderer)
        fresh.watcher.poll(force=True)
        fresh.changed()


def test_watcher_polls_at_most_once_a_second():
    from dermis.viewer.hot_reload import ShaderWatcher

    now = [100.0]
    watcher = ShaderWatcher(clock=lambda: now[0])
    assert watcher.poll() is False  # too soon
    now[0] += 1.5
    assert watcher.poll() is False  # nothing changed


def test_load_from_the_panel(fresh, tmp_path):
    renderer = fresh.renderer
    fresh.load(str(tmp_path / "missing.glb"))
    assert "file not found" in fresh.load_error and fresh.renderer is renderer
    obj = tmp_path / "quad.obj"
    obj.write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n")
    fresh.load(str(obj))
    try:
        assert fresh.load_error is None and fresh.renderer is not renderer
        fresh.frame()
        assert fresh.error is None, fresh.error
        assert "quad.obj" in fresh.renderer.scene.source
    finally:
        fresh.load("")  # back to the default head for the other tests
    assert fresh.renderer.scene.source == "default head"


def test_orbit_math_round_trips():
    from dermis.viewer.camera import Orbit, light_angles, light_vector

    orbit = Orbit.looking((1.0, 2.0, 3.0), (0.0, 0.5, 0.0))
    assert np.allclose(orbit.position(), (1.0, 2.0, 3.0))
    orbit.rotate(0, 10_000)
    assert orbit.pitch < math.pi / 2  # clamped short of the pole
    for _ in range(100):
        orbit.zoom(5)
    assert orbit.distance >= orbit.min_distance
    for az, el in ((0, 0), (90, 30), (-135, -60)):
        assert np.allclose(light_angles(light_vector(az, el)), (az, el))


# --- the command line ----------------------------------------------------------------------------------
def test_headless_screenshot_is_the_render_of_dermis_render(tmp_path):
    from PIL import Image

    shot, ui, rendered = tmp_path / "view.png", tmp_path / "view-ui.png", tmp_path / "render.png"
    args = ["--size", "200x150", "--set", "sweat=0.5", "--disable", "rim"]
    result = runner.invoke(app, ["view", "--headless", "--frames", "2", "--screenshot", str(shot), *args])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["view", "--headless", "--screenshot", str(ui), "--with-ui", *args])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["render", "--out", str(rendered), *args])
    assert result.exit_code == 0, result.output
    a, b, c = (np.asarray(Image.open(p)) for p in (shot, ui, rendered))
    assert a.shape == (150, 200, 3)
    assert np.array_equal(a, c), "the viewer draws with the renderer of `dermis render`"
    assert b.shape == c.shape
    assert changed(a[..., :3], b[..., :3])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="X11/Wayland displays are a Linux matter")
def test_no_display_is_one_line_and_exit_2(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    result = runner.invoke(app, ["view"])
    assert result.exit_code == 2, result.output
    text = " ".join(result.output.split())
    assert "error: no display: use --headless, or run under a virtual X server (xvfb-run dermis view)" in text
    assert "Traceback" not in text


def test_missing_viewer_dependency_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "imgui_bundle", None)
    result = runner.invoke(app, ["view", "--headless"])
    assert result.exit_code == 2, result.output
    assert 'pip install "dermis[viewer]"' in " ".join(result.output.split())


@pytest.mark.parametrize("args, fragment", [
    (["--frames", "0"], "at least one frame"),
    (["--screenshot", "shot.jpg"], "PNG"),
    (["--layer", "nope"], "unknown layer"),
    (["--set", "nope=1"], "unknown parameter"),
])
def test_bad_view_flags(args, fragment):
    result = runner.invoke(app, ["view", "--headless", *args])
    assert result.exit_code == 2, result.output
    assert fragment in " ".join(result.output.split())


# --- a real window ---------------------------------------------------------------------------------------
@pytest.fixture
def xvfb():
    """A private Xvfb display; skipped where Xvfb is not installed."""
    if not shutil.which("Xvfb"):
        pytest.skip("Xvfb is not installed (apt-get install xvfb): no window test")
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    if not number:
        server.kill()
        pytest.fail("Xvfb did not start")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


def test_glfw_window_under_xvfb_draws_and_saves(tmp_path, xvfb):
    from PIL import Image

    shot = tmp_path / "window.png"
    env = {**os.environ, "DISPLAY": xvfb}
    env.pop("WAYLAND_DISPLAY", None)
    result = subprocess.run([sys.executable, "-m", "dermis", "view", "--size", "800x400", "--frames", "3",
                             "--screenshot", str(shot), "--with-ui"], env=env, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(shot))
    assert image.shape == (400, 800, 3)
    panel, head = image[:, :400, :3], image[:, 450:, :3]
    assert panel.std() > 10 and head.std() > 1, "the window shows the panel and the render"
