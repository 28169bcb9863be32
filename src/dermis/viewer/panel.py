"""The viewer's Dear ImGui panel, generated from the one parameter table (dermis.params).

Every parameter gets a slider with its own range (a colour picker for colours), every
technique a checkbox, and the layers, pipelines and presets come from the same table:
no parameter, technique or layer name is written here. The widgets only call the
viewer's methods (set_param, set_technique, set_layer, ...), the one code path that
changes what is drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

from imgui_bundle import imgui

from ..params import (LAYER_NAMES, LAYERS, PARAMETERS, PIPELINES, PRESETS, SECTIONS, SHADING_NAMES, SHADINGS,
                      TECHNIQUES, Parameter)
from ..render.texture_space import MAX_TS_SIZE, MIN_TS_SIZE
from .adaptive import MAX_TARGET_FPS
from .camera import VIEW_ORDER
from .compare_view import KIND_DOCS, KINDS, LAYOUTS

PANEL_WIDTH = 430
LABEL_WIDTH = 170  # room right of each slider for the parameter's name
TS_SIZES = tuple(2 ** k for k in range(4, 14) if MIN_TS_SIZE <= 2 ** k <= MAX_TS_SIZE)
RED = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
YELLOW = imgui.ImVec4(1.0, 0.85, 0.4, 1.0)
GREY = imgui.ImVec4(0.65, 0.65, 0.65, 1.0)
CHANGED = imgui.ImVec4(0.45, 0.33, 0.08, 1.0)  # the frame of a control whose value is not its default


@dataclass(frozen=True)
class Control:
    """One generated control: ``kind`` is slider, color, technique, layer, pipeline, preset or shading."""

    kind: str
    name: str
    doc: str = ""


def parameter_control(p: Parameter) -> Control:
    return Control({"color": "color", "rgb": "rgb"}.get(p.kind, "slider"), p.name, p.doc)


def controls() -> tuple[Control, ...]:
    """Every control the panel draws for the parameter table, in the panel's order."""
    return (
        *(Control("layer", layer.name, layer.doc) for layer in LAYERS),
        *(Control("pipeline", name) for name in PIPELINES),
        *(Control("preset", p.name, p.doc) for p in PRESETS),
        *(Control("shading", sh.name, sh.doc) for sh in SHADINGS),
        *(control for section in SECTIONS for control in (
            *(parameter_control(p) for p in PARAMETERS if p.section == section.name),
            *(Control("technique", t.name, t.doc) for t in TECHNIQUES if t.section == section.name))),
    )


def slider_flags(p: Parameter) -> int:
    """Logarithmic for ranges spanning orders of magnitude (exponents); always clamped to the range."""
    flags = imgui.SliderFlags_.always_clamp
    if p.min > 0 and p.max / p.min >= 50:
        flags |= imgui.SliderFlags_.logarithmic
    return flags


def albedo_source(scene) -> str:
    """Where the skin's albedo comes from: the colour map (the physical look's albedo), or the uniform
    colour a scene without one gets."""
    color = scene.maps.get("color")
    if color is None:
        from ..scene.maps import MAP_KINDS

        neutral = ", ".join(f"{c:.2f}" for c in MAP_KINDS["color"].neutral)
        return f"albedo: a uniform colour, linear {neutral} (the scene has no colour map)"
    return f"albedo: the colour map ({color.source}, {color.color_space})"


def slider_format(p: Parameter) -> str:
    span = p.max - p.min
    return "%.1f" if span >= 100 else "%.2f" if span >= 10 else "%.3f"


def tooltip(p: Parameter) -> str:
    units = f" {p.units}" if p.units else ""
    default = ", ".join(f"{c:g}" for c in p.default) if p.per_channel else f"{p.default:g}"
    return f"{p.doc}\nrange {p.min:g} to {p.max:g}{units}, default {default}\nright-click: reset to the default"


class Panel:
    """Draws the panel for a :class:`dermis.viewer.app.Viewer` inside an ImGui frame."""

    def __init__(self, viewer):
        self.viewer = viewer
        self.path_text = ""
        self.filter_text = ""
        self.look_text = "look.toml"
        self.compare_look_text = "look.toml"
        # what the last draw submitted: (kind, name) -> screen rect (x0, y0, x1, y1); for hit tests and tests
        self.drawn: dict[tuple[str, str], tuple[float, float, float, float]] = {}
        self.combo_items: dict[str, tuple[str, ...]] = {}
        self.rect = (0.0, 0.0, 0.0, 0.0)
        self.active = False  # one of its controls was being dragged or held in the last frame

    # --- helpers -----------------------------------------------------------------------------
    def _record(self, kind: str, name: str, frame_width: float | None = None) -> None:
        """Keep the last item's rect; ``frame_width``: only its frame (a slider's, without the label)."""
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        x1 = lo.x + frame_width if frame_width is not None else hi.x
        self.drawn[(kind, name)] = (lo.x, lo.y, x1, hi.y)

    def contains(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.rect
        return x0 <= x < x1 and y0 <= y < y1

    def _combo(self, label: str, items: tuple[str, ...], current: str, docs=None) -> str | None:
        self.combo_items[label] = items
        index = items.index(current) if current in items else 0
        changed, index = imgui.combo(label, index, list(items))
        if docs and imgui.is_item_hovered():
            imgui.set_tooltip(docs.get(items[index], ""))
        return items[index] if changed else None

    # --- the panel ---------------------------------------------------------------------------
    def draw(self) -> None:
        v = self.viewer
        self.drawn = {}
        width, height = v.window.size
        imgui.set_next_window_pos((0.0, 0.0), imgui.Cond_.always)
        imgui.set_next_window_size((float(min(PANEL_WIDTH, width)), float(height)), imgui.Cond_.always)
        flags = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
                 | imgui.WindowFlags_.no_saved_settings)
        imgui.begin("dermis", None, flags)
        pos, size = imgui.get_window_pos(), imgui.get_window_size()
        self.rect = (pos.x, pos.y, pos.x + size.x, pos.y + size.y)
        imgui.push_item_width(-LABEL_WIDTH)
        self._status()
        self._view()
        self._light()
        self._animation()
        self._compare()
        self._sections()
        self._scene()
        imgui.pop_item_width()
        self.active = imgui.is_any_item_active()
        imgui.end()
        self._compare_overlay()

    def _status(self) -> None:
        v = self.viewer
        w, h = v.renderer.size
        imgui.text(f"{v.fps:5.1f} fps   render {v.render_ms:7.1f} ms   {w}x{h}   renders {v.renders}")
        if v.reduced:
            imgui.same_line()
            imgui.text_colored(YELLOW, f"{100 * v.image.shape[1] / v.image_rect()[2]:.0f} % while moving")
            self._record("status", "reduced")
        if v.timings:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(GREY, "passes (ms): " + "   ".join(f"{name} {ms:.1f}" for name, ms in v.timings.items()))
            imgui.pop_text_wrap_pos()
        if v.error:
            imgui.text_colored(RED, "render failed; showing the last good image:")
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(RED, v.error)
            imgui.pop_text_wrap_pos()
        if v.status:  # wrapped: a long path must not widen the panel's layout
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(YELLOW, v.status)
            imgui.pop_text_wrap_pos()

    def _view(self) -> None:
        v = self.viewer
        if not imgui.collapsing_header("View", imgui.TreeNodeFlags_.default_open):
            return
        for i, name in enumerate(VIEW_ORDER):
            if i:
                imgui.same_line()
            if imgui.button(f"{name} ({i + 1})"):
                v.set_view(name)
            self._record("view", name)
        imgui.same_line()
        if imgui.button("reset (R)"):
            v.reset_camera()
        imgui.push_text_wrap_pos(0.0)
        imgui.text_colored(GREY, "left drag: orbit   wheel: zoom   right/middle drag: pan   shift+left drag: key light")
        imgui.pop_text_wrap_pos()
        layer = self._combo("layer", LAYER_NAMES, v.layer, {layer.name: layer.doc for layer in LAYERS})
        self._record("layer", "layer")
        if layer is not None:
            v.set_layer(layer)
        pipeline = self._combo("pipeline", PIPELINES, v.pipeline)
        self._record("pipeline", "pipeline")
        if pipeline is not None:
            v.set_pipeline(pipeline)
        sizes = ("auto", *(str(s) for s in sorted({*TS_SIZES, *([v.ts_size] if v.ts_size else [])})))
        ts = self._combo("ts-size", sizes, str(v.ts_size) if v.ts_size else "auto")
        if imgui.is_item_hovered():
            imgui.set_tooltip("texture-space lighting resolution (texture-space pipeline); auto: from the head's size on screen")
        if ts is not None:
            v.set_ts_size(None if ts == "auto" else int(ts))
        frame_width = imgui.calc_item_width()
        changed, fps = imgui.slider_float("moving fps", float(v.adaptive.target_fps), 0.0, MAX_TARGET_FPS, "%.0f")
        self._record("adaptive", "target_fps", frame_width)
        if imgui.is_item_hovered():
            imgui.set_tooltip("while the view, the light or a slider is dragged, render at a reduced resolution "
                              "that holds this frame rate, and at full resolution when it stops; 0: always full")
        if changed:
            v.set_target_fps(fps)
        if imgui.button("screenshot (P)"):
            v.request_screenshot()
        imgui.same_line()
        if imgui.button("with panel (shift+P)"):
            v.request_screenshot(with_ui=True)
        imgui.same_line()
        if imgui.button("hide panel (H)"):
            v.show_ui = False

    def _light(self) -> None:
        v = self.viewer
        if not imgui.collapsing_header("Light", imgui.TreeNodeFlags_.default_open):
            return
        for i, p in enumerate(PRESETS):
            if i:
                imgui.same_line()
            if imgui.button(p.name):
                v.apply_preset(p.name)
            self._record("preset", p.name)
            if imgui.is_item_hovered():
                imgui.set_tooltip(p.doc)
        imgui.text("look:")
        for sh in SHADINGS:  # the paper's techniques or the skin's own optics (params.SHADINGS)
            imgui.same_line()
            if imgui.button(f"{sh.name} look"):
                v.apply_shading(sh.name)
            self._record("shading", sh.name)
            if imgui.is_item_hovered():
                imgui.set_tooltip(sh.doc)
        key = v.key_light()
        if key is None:
            imgui.text_colored(GREY, "the scene has no lights")
            return
        azimuth, elevation = v.key_light_angles()
        frame_width = imgui.calc_item_width()
        changed_a, azimuth = imgui.slider_float("key azimuth", azimuth, -180.0, 180.0, "%.0f deg")
        self._record("light", "azimuth", frame_width)
        changed_e, elevation = imgui.slider_float("key elevation", elevation, -89.0, 89.0, "%.0f deg")
        self._record("light", "elevation", frame_width)
        if changed_a or changed_e:
            v.set_key_light(azimuth, elevation)
        changed, intensity = imgui.slider_float("key intensity", float(key.intensity), 0.0, 20.0, "%.2f",
                                                imgui.SliderFlags_.always_clamp)
        if changed:
            v.set_key_light(intensity=intensity)
        if imgui.button("scene lights"):
            v.reset_lights()
        if imgui.is_item_hovered():
            imgui.set_tooltip("back to the scene's own lights")
        imgui.same_line()
        imgui.text_colored(GREY, f"key: {key.type}, {key.space} space; {len(v.renderer.scene.lights)} lights")

    def _animation(self) -> None:
        """The timeline of the scene's animation and a slider per morph target (expressions named as such)."""
        v = self.viewer
        t = v.timeline
        if not t.morph_names and not t.has_animation:
            return
        if not imgui.collapsing_header("Animation and expressions", imgui.TreeNodeFlags_.default_open):
            return
        frame_width = imgui.calc_item_width()
        if t.has_animation:
            picked = self._combo("animation", t.animations, t.animations[t.animation])
            if picked is not None:
                v.choose_animation(t.animations.index(picked))
            if imgui.button("pause" if t.playing else "play"):
                v.play(not t.playing)
            self._record("animation", "play")
            imgui.same_line()
            changed, seconds = imgui.slider_float("time", t.time, 0.0, max(t.duration, 1e-3), "%.2f s")
            self._record("animation", "time", frame_width)
            if changed:
                v.seek(seconds)
        expressions = {e.name: e.doc for e in getattr(v.renderer.scene, "expressions", ())}
        for name in t.morph_names:
            changed, weight = imgui.slider_float(name, t.weight(name, v.pose), 0.0, 1.0, "%.2f")
            self._record("morph", name, frame_width)
            if imgui.is_item_hovered():
                imgui.set_tooltip(expressions.get(name, "a morph target of the mesh")
                                  + "\nright-click: back to the animation's (or the scene's) weight")
            if changed:
                v.set_morph(name, weight)
            if imgui.is_item_clicked(imgui.MouseButton_.right):
                v.release_morph(name)

    def _compare(self) -> None:
        """Compare mode: what the other side shows, the layout, and against the reference its FLIP."""
        v = self.viewer
        c = v.compare
        if not imgui.collapsing_header("Compare", imgui.TreeNodeFlags_.default_open):
            return
        kinds = tuple(k for k in KINDS if k != "reference" or v.reference is not None)
        kind = self._combo("compare", kinds, c.kind, KIND_DOCS)
        self._record("compare", "kind")
        if kind is not None:
            v.set_compare(kind)
        if not c.on:
            return
        layout = self._combo("layout", LAYOUTS, c.layout)
        if layout is not None:
            v.set_compare(layout=layout)
        if c.kind == "look":
            chosen = self._combo("other look", SHADING_NAMES, c.shading)
            if chosen is not None:
                v.set_compare(shading=chosen)
        elif c.kind == "technique":
            chosen = self._combo("switched", tuple(t.name for t in TECHNIQUES), c.technique,
                                 {t.name: t.doc for t in TECHNIQUES})
            if chosen is not None:
                v.set_compare(technique=chosen)
        elif c.kind == "layer":
            chosen = self._combo("other layer", LAYER_NAMES, c.layer, {layer.name: layer.doc for layer in LAYERS})
            if chosen is not None:
                v.set_compare(layer=chosen)
        elif c.kind == "reference":
            changed, on = imgui.checkbox("FLIP map", c.show_flip)
            self._record("compare", "flip")
            if changed:
                v.set_compare(show_flip=on)
            shown = "-" if c.flip_mean is None else f"{c.flip_mean:.4f}"
            imgui.text(f"HDR-FLIP against the path tracer: {shown}")
            self._record("compare", "flip_mean")
        if c.kind != "reference":  # a look file to compare with: loading it switches to "look file"
            _, self.compare_look_text = imgui.input_text("other look file", self.compare_look_text)
            imgui.same_line()
            if imgui.button("compare"):
                v.load_compare_look(self.compare_look_text)
            self._record("compare", "load_look")
        if c.layout == "split":
            imgui.text_colored(GREY, "drag the divider on the image to move it")

    def _compare_overlay(self) -> None:
        """The divider and each side's label, over the image (under the panel)."""
        v = self.viewer
        c = v.compare
        if not c.on or v.image is None:
            return
        draw = imgui.get_background_draw_list()
        scale = v.window.size[0] / max(v.window.buffer_size[0], 1)
        x, y, w, h = (value * scale for value in v._display.shown)
        white, shadow = imgui.get_color_u32(imgui.ImVec4(1, 1, 1, 0.9)), imgui.get_color_u32(imgui.ImVec4(0, 0, 0, 0.7))
        divider = v.divider_x()
        middle = divider if divider is not None else x + w / 2
        if divider is not None:
            draw.add_line(imgui.ImVec2(divider, y), imgui.ImVec2(divider, y + h), white, 2.0)
        left, right = c.labels
        for text_, tx in ((left, x + 8), (right, middle + 8)):
            draw.add_text(imgui.ImVec2(tx + 1, y + 9), shadow, text_)
            draw.add_text(imgui.ImVec2(tx, y + 8), white, text_)

    def _sections(self) -> None:
        """The parameters and technique switches, a collapsible header per section of the table
        (params.SECTIONS); the filter searches names and docs across all of them."""
        v = self.viewer
        _, self.filter_text = imgui.input_text("filter", self.filter_text)
        if imgui.is_item_hovered():
            imgui.set_tooltip("show only the parameters and techniques whose name or description holds this")
        imgui.same_line()
        if imgui.button("reset all"):
            v.reset_params()
        needle = self.filter_text.strip().lower()

        def shown(entry) -> bool:
            return not needle or needle in entry.name.lower() or needle in entry.doc.lower()

        for section in SECTIONS:
            params = [p for p in PARAMETERS if p.section == section.name and shown(p)]
            techniques = [t for t in TECHNIQUES if t.section == section.name and shown(t)]
            if not params and not techniques:
                continue
            # a filter opens every section it finds something in; else each keeps its state
            if needle:
                imgui.set_next_item_open(True)
            is_open = imgui.collapsing_header(section.title, imgui.TreeNodeFlags_.default_open)
            self._record("section", section.name)
            if not is_open:
                continue
            for p in params:
                self._parameter(p)
            self._technique_boxes(techniques)

    def _parameter(self, p: Parameter) -> None:
        v = self.viewer
        value = v.params[p.name]
        frame_width = imgui.calc_item_width()
        modified = value != p.default
        if modified:  # a changed value is marked; right-click resets it
            imgui.push_style_color(imgui.Col_.frame_bg, CHANGED)
        if p.kind == "color":
            changed, rgb = imgui.color_edit3(p.name, list(value), imgui.ColorEditFlags_.float)
            new = tuple(min(p.max, max(p.min, float(c))) for c in rgb)
        elif p.kind == "rgb":
            changed, rgb = imgui.slider_float3(p.name, list(value), p.min, p.max, slider_format(p), slider_flags(p))
            new = tuple(min(p.max, max(p.min, float(c))) for c in rgb)
        else:
            changed, new = imgui.slider_float(p.name, float(value), p.min, p.max, slider_format(p), slider_flags(p))
            new = min(p.max, max(p.min, float(new)))
        if modified:
            imgui.pop_style_color()
        self._record(parameter_control(p).kind, p.name, frame_width)
        if imgui.is_item_hovered():
            imgui.set_tooltip(tooltip(p))
        if imgui.is_item_clicked(imgui.MouseButton_.right):
            changed, new = True, p.default
        if changed:
            v.set_param(p.name, new)

    def _technique_boxes(self, techniques) -> None:
        v = self.viewer
        column = imgui.get_content_region_avail().x / 2.0
        for i, t in enumerate(techniques):
            if i % 2:
                imgui.same_line(column)
            on = v.params.enabled(t.name)
            marked = on != t.default  # switched from its default: marked
            if marked:
                imgui.push_style_color(imgui.Col_.frame_bg, CHANGED)
            changed, on = imgui.checkbox(t.name, on)
            if marked:
                imgui.pop_style_color()
            self._record("technique", t.name)
            if imgui.is_item_hovered():
                maps = f"\nreads: {', '.join(t.maps)}" if t.maps else ""
                imgui.set_tooltip(t.doc + maps + "\nright-click: back to its default")
            if imgui.is_item_clicked(imgui.MouseButton_.right):
                changed, on = True, t.default
            if changed:
                v.set_technique(t.name, on)

    def _scene(self) -> None:
        v = self.viewer
        if not imgui.collapsing_header("Scene and shaders", imgui.TreeNodeFlags_.default_open):
            return
        imgui.text_wrapped(f"scene: {v.renderer.scene.source}")
        imgui.text_wrapped(albedo_source(v.renderer.scene))
        self._record("scene", "albedo-source")
        _, self.path_text = imgui.input_text("path", self.path_text)
        if imgui.is_item_hovered():
            imgui.set_tooltip("a mesh (.glb/.gltf/.obj) or a scene file (.toml); empty: the default head")
        imgui.same_line()
        if imgui.button("Load"):
            v.load(self.path_text)
        self._record("load", "load")
        if v.load_error:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(RED, v.load_error)
            imgui.pop_text_wrap_pos()
        for notice in v.renderer.scene.notices:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(GREY, notice)
            imgui.pop_text_wrap_pos()
        _, self.look_text = imgui.input_text("look file", self.look_text)
        if imgui.is_item_hovered():
            imgui.set_tooltip("a look file (.toml): every parameter and switch; `dermis render --look FILE` renders "
                              "it the same, and a scene file takes it as look = \"FILE\"")
        if imgui.button("save look"):
            v.save_look(self.look_text)
        self._record("look", "save")
        imgui.same_line()
        if imgui.button("load look"):
            v.load_look(self.look_text)
        self._record("look", "load")
        imgui.text_wrapped(f"shaders (hot reload): {v.shader_folder}")
        if v.reloads:
            imgui.text_colored(GREY, f"reloaded {v.reloads} time(s)")
