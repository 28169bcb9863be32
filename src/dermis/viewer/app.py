"""The Viewer: one renderer on a moderngl-window window (GLFW, or headless), and its frame loop.

The scene is drawn by the same :class:`dermis.render.renderer.Renderer` as ``dermis render``,
made with the window's context. A frame re-renders only when something changed (camera,
a parameter, a toggle, the window size, a shader file); otherwise it only redraws the last
image and the panel, so an idle viewer costs next to nothing. Headless, the same Viewer and
the same per-frame code run on moderngl-window's headless window, made here on dermis's
shared EGL context.
"""

from __future__ import annotations

import os
import sys
import time
from collections import deque
from dataclasses import replace
from pathlib import Path

import moderngl
import numpy as np
from imgui_bundle import imgui
from imgui_bundle.python_backends import compute_fb_scale
from moderngl_window.context.base import BaseKeys
from moderngl_window.context.headless.window import Window as _HeadlessWindow
from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer

from ..errors import DermisError
from ..params import ParamError, check_layer, layer as layer_spec, preset as preset_spec
from ..render import shader_source
from ..render.renderer import Renderer, check_pipeline, check_ts_size
from ..scene.camera import frame_box
from ..scene.lights import LIGHT_RIGS
from .adaptive import AdaptiveResolution
from .compare_view import KINDS, LAYOUTS, CompareView, split_column
from .camera import VIEW_ORDER, Orbit, drag_light, light_angles, light_vector
from .hot_reload import ShaderWatcher, drop_programs
from .timeline import Timeline
from .panel import PANEL_WIDTH, Panel

DIVIDER_GRAB = 6  # window pixels either side of compare mode's divider that grab it
MIN_IMAGE_WIDTH = 64  # framebuffer pixels the panel must leave free, else the image takes the whole window
NO_DISPLAY = "no display: use --headless, or run under a virtual X server (xvfb-run dermis view)"
VIEW_KEYS = ("NUMBER_1", "NUMBER_2", "NUMBER_3", "NUMBER_4")  # front, left, right, back
ACTIVE_SECONDS = 1.0  # keep drawing at full rate this long after the last input, then wait for events
IDLE_WAIT = 0.25  # seconds to wait for an event when idle (the panel still refreshes a few times a second)

_DISPLAY_VERT = """#version 330 core
out vec2 v_uv;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    v_uv = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""
_DISPLAY_FRAG = """#version 330 core
uniform sampler2D t_image;
in vec2 v_uv;
out vec4 out_color;
void main() {
    // the renderer's rows run top to bottom; GL's texture rows bottom to top
    out_color = vec4(texture(t_image, vec2(v_uv.x, 1.0 - v_uv.y)).rgb, 1.0);
}
"""

# ImGui keys forwarded for text fields and shortcuts (ctrl+A/C/V/X/Z/Y), by moderngl-window key name
_IMGUI_KEYS = {
    "TAB": imgui.Key.tab, "LEFT": imgui.Key.left_arrow, "RIGHT": imgui.Key.right_arrow, "UP": imgui.Key.up_arrow,
    "DOWN": imgui.Key.down_arrow, "PAGE_UP": imgui.Key.page_up, "PAGE_DOWN": imgui.Key.page_down,
    "HOME": imgui.Key.home, "END": imgui.Key.end, "DELETE": imgui.Key.delete, "SPACE": imgui.Key.space,
    "BACKSPACE": imgui.Key.backspace, "ENTER": imgui.Key.enter, "ESCAPE": imgui.Key.escape,
    **{c: getattr(imgui.Key, c.lower()) for c in "ACVXYZ"},
}


class NoDisplayError(DermisError):
    """No window can be opened here: no X11/Wayland display."""


class HeadlessKeys(BaseKeys):
    """moderngl-window's headless keys are all 'undefined'; here every key is its own name."""


for _name in dir(BaseKeys):
    if _name.isupper() and not _name.startswith("ACTION"):
        setattr(HeadlessKeys, _name, _name)


class HeadlessWindow(_HeadlessWindow):
    """moderngl-window's headless window on dermis's shared EGL context (one context per process)."""

    keys = HeadlessKeys

    def init_mgl_context(self) -> None:
        from ..render.context import shared_context

        self._ctx = shared_context()
        self._create_fbo()
        self.use()

    def destroy(self) -> None:
        if self._fbo is not None:
            for attachment in (*self._fbo.color_attachments, self._fbo.depth_attachment):
                if attachment is not None:
                    attachment.release()
            self._fbo.release()
            self._fbo = None


def check_display() -> None:
    """Raise :class:`NoDisplayError` where a window cannot be opened for want of a display (X11/Wayland)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise NoDisplayError(NO_DISPLAY)


def open_window(size: tuple[int, int], headless: bool = False, title: str = "dermis"):
    """A moderngl-window window: GLFW, or the headless one. No display raises :class:`NoDisplayError`."""
    if headless:
        return HeadlessWindow(size=size, title=title, gl_version=(3, 3), vsync=False)
    check_display()
    import glfw
    from moderngl_window.context.glfw.window import Window as GlfwWindow

    glfw.ERROR_REPORTING = "raise"
    try:
        return GlfwWindow(size=size, title=title, gl_version=(3, 3), vsync=True, resizable=True, samples=0)
    except (glfw.GLFWError, ValueError) as exc:
        reason = " ".join(str(exc).split())
        if "display" in reason.lower() or "platform" in reason.lower():
            raise NoDisplayError(NO_DISPLAY) from None
        raise DermisError(f"cannot open a window through GLFW ({reason})") from None
    except Exception as exc:  # moderngl found no usable OpenGL 3.3 in the window
        raise DermisError(f"cannot make an OpenGL 3.3 context in the window ({' '.join(str(exc).split())})") from None
    finally:
        glfw.ERROR_REPORTING = "log"


class _Display:
    """Shows the renderer's (H, W, 4) uint8 image: a texture drawn over the window (letterboxed if its shape differs)."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=_DISPLAY_VERT, fragment_shader=_DISPLAY_FRAG)
        self.program["t_image"] = 0
        self.vao = ctx.vertex_array(self.program, [])
        self.texture = None
        self.shown = (0, 0, 0, 0)  # where the image was last drawn: x, y from the top left, w, h (framebuffer px)

    def upload(self, image: np.ndarray) -> None:
        h, w = image.shape[:2]
        if self.texture is None or self.texture.size != (w, h):
            if self.texture is not None:
                self.texture.release()
            self.texture = self.ctx.texture((w, h), 4, dtype="f1")
            self.texture.repeat_x = self.texture.repeat_y = False
        self.texture.write(np.ascontiguousarray(image).tobytes())

    def draw(self, rect: tuple[int, int, int, int], buffer_size: tuple[int, int]) -> None:
        """Draw the image into ``rect`` (x, y from the top left, w, h) of a ``buffer_size`` framebuffer."""
        if self.texture is None:
            return
        x0, y0, bw, bh = rect
        tw, th = self.texture.size
        scale = min(bw / tw, bh / th)
        w, h = max(1, round(tw * scale)), max(1, round(th * scale))
        exact = (w, h) == (tw, th)
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST) if exact else (moderngl.LINEAR, moderngl.LINEAR)
        bottom = buffer_size[1] - (y0 + bh)  # GL's viewport counts rows from the bottom
        self.ctx.viewport = (x0 + (bw - w) // 2, bottom + (bh - h) // 2, w, h)
        self.shown = (x0 + (bw - w) // 2, y0 + (bh - h) - (bh - h) // 2, w, h)  # from the top left
        self.texture.use(location=0)
        self.vao.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.viewport = (0, 0, *buffer_size)

    def release(self) -> None:
        for obj in (self.vao, self.program, self.texture):
            if obj is not None:
                obj.release()


class Viewer:
    """The interactive viewer of one scene on ``window`` (a moderngl-window window).

    The input methods (``mouse_press_event``, ``mouse_drag_event``, ``key_event``, ...) are the
    window's callbacks, and what a test calls to simulate input; ``frame()`` draws one frame.
    """

    def __init__(self, window, scene, *, layer: str = "final", pipeline: str = "single-pass",
                 ts_size: int | None = None, show_ui: bool = True, reference=None):
        self.window = window
        # a canonical scene's stored path-traced reference (compare_view.ReferenceSide), for compare mode
        self.reference = reference
        self.compare = CompareView()
        self.ctx = window.ctx
        self.keys = window.keys
        self.layer = check_layer(layer)
        self.pipeline = check_pipeline(pipeline)
        self.ts_size = check_ts_size(ts_size) if ts_size else None
        if layer_spec(self.layer).texture_space:
            self.pipeline = "texture-space"
        self.show_ui = show_ui
        self.renderer = self._make_renderer(scene)
        self.timeline = Timeline.of(scene)
        self.pose = None  # the pose of the last render (what the morph sliders show)
        self._scene_lights = scene.lights
        self._camera_base = scene.camera
        self.orbit = self._framed_orbit(self._camera_base)

        self.image: np.ndarray | None = None  # the last good render, (H, W, 4) uint8 sRGB
        self.dirty = True
        self.renders = 0
        self.render_ms = 0.0
        self.frame_ms = 0.0
        self.timings: dict[str, float] = {}
        self.fps = 0.0
        self.error: str | None = None  # the last render's failure (a GLSL compile error, ...), shown in the panel
        self.load_error: str | None = None
        self.status = ""
        self.reloads = 0
        self.watcher = ShaderWatcher()
        self._frame_times: deque = deque(maxlen=120)
        self._last_frame = time.perf_counter()
        self._last_input = self._last_frame
        self._drag: tuple[str, int] | None = None  # (what, button) of the drag in progress
        self._mouse = (0.0, 0.0)
        self._mouse_at_frame = self._mouse  # where the pointer was when the last frame was drawn
        self._pending_shots: list[tuple[Path, bool]] = []
        self._shot_count = 0
        # while something is dragged, a reduced resolution that holds a frame rate; full at rest
        self.adaptive = AdaptiveResolution()
        self.reduced = False  # the image shown was rendered below the window's size

        self._display = _Display(self.ctx)
        self._imgui_context = imgui.create_context()
        imgui.set_current_context(self._imgui_context)
        self.io = imgui.get_io()
        self.io.set_ini_filename("")  # no imgui.ini in the user's folder
        self._imgui = ModernglWindowRenderer(window)
        self._imgui_keys = {getattr(self.keys, name): key for name, key in _IMGUI_KEYS.items()
                            if getattr(self.keys, name, "undefined") != "undefined"}
        self.panel = Panel(self)

        window.exit_key = None  # Escape is handled in key_event: not while typing in a text field
        window.key_event_func = self.key_event
        window.mouse_position_event_func = self.mouse_position_event
        window.mouse_press_event_func = self.mouse_press_event
        window.mouse_release_event_func = self.mouse_release_event
        window.mouse_drag_event_func = self.mouse_drag_event
        window.mouse_scroll_event_func = self.mouse_scroll_event
        window.unicode_char_entered_func = self.unicode_char_entered
        window.resize_func = self.resize
        if getattr(window, "name", "") == "glfw":
            import glfw

            self._wait_events = glfw.wait_events_timeout
        else:
            self._wait_events = None

    # --- state the panel shows -----------------------------------------------------------------
    @property
    def params(self):
        return self.renderer.scene.params

    @property
    def shader_folder(self) -> str:
        return str(shader_source.shader_dir())

    def _make_renderer(self, scene) -> Renderer:
        extra = {} if self.reference is None else {"environment": self.reference.environment,
                                                   "shadow_size": self.reference.shadow_size}
        renderer = Renderer(scene, size=self.image_rect()[2:], ctx=self.ctx, **extra)
        renderer.profile = True  # pass times for the panel (costs a GPU sync per pass)
        self._shadow_size = renderer.shadow_size  # at rest; halved while the image is reduced
        return renderer

    def _buffer_size(self) -> tuple[int, int]:
        w, h = self.window.buffer_size
        return max(1, int(w)), max(1, int(h))

    def image_rect(self) -> tuple[int, int, int, int]:
        """Where the head's image is drawn, in framebuffer pixels (x, y from the top left, w, h): the
        part of the window the panel leaves free, or all of it with the panel hidden (or a window
        too narrow to leave room)."""
        w, h = self._buffer_size()
        if not self.show_ui:
            return 0, 0, w, h
        left = round(min(PANEL_WIDTH, self.window.size[0]) * w / max(self.window.size[0], 1))
        if w - left < MIN_IMAGE_WIDTH:
            return 0, 0, w, h
        return left, 0, w - left, h

    def _image_aspect(self) -> float:
        """The aspect the camera frames for: the image's, or one side's in a side-by-side comparison."""
        _, _, w, h = self.image_rect()
        if self.compare.on and self.compare.layout == "side by side" and self.compare.kind != "reference":
            w = max(1, w // 2)
        return w / h

    def _framed_orbit(self, spec) -> Orbit:
        lo, hi = self.renderer.scene.mesh.bounds()
        self._framed_aspect = aspect = self._image_aspect()
        cam = frame_box(spec, lo, hi, aspect)
        return Orbit.looking(cam.position, cam.target)

    def _reframe(self) -> None:
        """The free area changed shape (the panel shown or hidden, the window resized): keep the view's
        direction and zoom, and move the camera so the head fits the new area as it fitted the old."""
        aspect = self._image_aspect()
        if abs(aspect - self._framed_aspect) < 1e-6:
            return
        lo, hi = self.renderer.scene.mesh.bounds()
        spec = replace(self._camera_base, position=None, target=None)

        def distance(a: float) -> float:
            cam = frame_box(spec, lo, hi, a)
            return float(np.linalg.norm(np.asarray(cam.position) - np.asarray(cam.target)))

        self.orbit.distance *= distance(aspect) / distance(self._framed_aspect)
        self._framed_aspect = aspect
        self.changed()

    def changed(self) -> None:
        """Something that shows changed: the next frame renders again."""
        self.dirty = True

    # --- actions (the panel's widgets, the keys and the tests call these) ----------------------
    def set_param(self, name: str, value) -> None:
        try:
            self.params[name] = value
        except ParamError as exc:
            self.status = str(exc)
            return
        self.changed()

    def reset_params(self) -> None:
        from ..params import PARAMETERS

        for p in PARAMETERS:
            self.params[p.name] = p.default
        self.changed()

    def set_technique(self, name: str, on: bool) -> None:
        self.params.set_technique(name, on)
        self.changed()

    def set_layer(self, name: str) -> None:
        self.layer = check_layer(name)
        if layer_spec(name).texture_space and self.pipeline != "texture-space":
            self.pipeline = "texture-space"
            self.status = f"layer '{name}' belongs to the texture-space pipeline: switched to it"
        self.changed()

    def set_pipeline(self, name: str) -> None:
        self.pipeline = check_pipeline(name)
        if layer_spec(self.layer).texture_space and name != "texture-space":
            self.layer = "final"
        self.changed()

    def play(self, on: bool = True) -> None:
        """Play the scene's animation (looping) or pause it."""
        self.timeline.play(on)
        self.changed()

    def seek(self, seconds: float) -> None:
        self.timeline.seek(seconds)
        self.changed()

    def choose_animation(self, index: int) -> None:
        self.timeline.choose(index)
        self.changed()

    def set_morph(self, name: str, weight: float) -> None:
        """A morph target's slider (over the animation, as --morph is)."""
        if name not in self.timeline.morph_names:
            self.status = f"the scene has no morph target '{name}'"
            return
        self.timeline.set_morph(name, weight)
        self.changed()

    def release_morph(self, name: str) -> None:
        """A slider let go of: the animation (or the scene) weights that target again."""
        self.timeline.morphs.pop(name, None)
        self.changed()

    def set_target_fps(self, fps: float) -> None:
        """The frame rate held while dragging by rendering smaller (0: always full resolution)."""
        from .adaptive import MAX_TARGET_FPS

        self.adaptive.target_fps = min(MAX_TARGET_FPS, max(0.0, float(fps)))
        self.adaptive.scale = 1.0  # learned again at the new rate

    def set_ts_size(self, size: int | None) -> None:
        self.ts_size = check_ts_size(size) if size else None
        self.changed()

    def apply_preset(self, name: str) -> None:
        spec = preset_spec(name)
        self.params.apply_preset(name)
        self.renderer.scene.lights = LIGHT_RIGS[spec.rig]
        self.status = f"preset {name}: {spec.doc}"
        self.changed()

    def apply_shading(self, name: str) -> None:
        """Switch to a look (params.SHADINGS): the paper's techniques or the skin's own optics."""
        self.params.apply_shading(name)
        self.status = f"{name} look"
        self.changed()

    def reset_lights(self) -> None:
        self.renderer.scene.lights = self._scene_lights
        self.changed()

    def key_light(self):
        lights = self.renderer.scene.lights
        return lights[0] if lights else None

    def key_light_angles(self) -> tuple[float, float]:
        key = self.key_light()
        return light_angles(key.vector) if key is not None else (0.0, 0.0)

    def _replace_key_light(self, **changes) -> None:
        lights = self.renderer.scene.lights
        if lights:
            self.renderer.scene.lights = (replace(lights[0], **changes), *lights[1:])
            self.changed()

    def set_key_light(self, azimuth: float | None = None, elevation: float | None = None,
                      intensity: float | None = None) -> None:
        """Point the key light (scene.lights[0]) by azimuth/elevation in degrees, or change its intensity."""
        key = self.key_light()
        if key is None:
            return
        changes = {}
        if azimuth is not None or elevation is not None:
            az, el = self.key_light_angles()
            length = float(np.linalg.norm(key.vector))
            changes["vector"] = light_vector(az if azimuth is None else azimuth, el if elevation is None else elevation, length)
        if intensity is not None:
            changes["intensity"] = max(0.0, float(intensity))
        self._replace_key_light(**changes)

    def set_view(self, name: str) -> None:
        """Frame the head from a named view (front, left, right, back)."""
        self.orbit = self._framed_orbit(replace(self._camera_base, view=name, position=None, target=None))
        self.changed()

    def reset_camera(self) -> None:
        self.orbit = self._framed_orbit(self._camera_base)
        self.changed()

    def load(self, path: str) -> None:
        """Load another mesh or scene file (empty: the default head); a failure is shown, the old scene stays."""
        from ..scene.scene import load_scene

        text = (path or "").strip()
        reference, self.reference = self.reference, None  # the reference belongs to the canonical scene
        try:
            scene = load_scene(Path(text).expanduser() if text else None)
            renderer = self._make_renderer(scene)
        except (DermisError, ParamError, OSError, ValueError) as exc:
            self.reference = reference
            self.load_error = f"cannot load {text or 'the default head'}: {exc}"
            return
        self.renderer.release()
        self.renderer = renderer
        self.timeline = Timeline.of(scene)
        if self.compare.kind == "reference":
            self.compare.kind = "off"
        self._scene_lights = scene.lights
        self._camera_base = scene.camera
        self.orbit = self._framed_orbit(self._camera_base)
        self.load_error = None
        self.error = None
        self.image = None
        self.status = f"loaded {scene.source}"
        self.window.title = f"dermis - {scene.source}"
        self.changed()

    def save_look(self, path) -> None:
        """Write the parameters and switches as a look file (dermis.look) that `dermis render --look` renders
        the same; a failure is shown, nothing half-written is left."""
        from ..look import write_look

        text = str(path or "").strip()
        if not text:
            self.status = "give the look file a name"
            return
        try:
            written = write_look(Path(text).expanduser(), self.params, f"saved from the viewer, {self.renderer.scene.source}")
        except (DermisError, OSError) as exc:
            self.status = f"look not saved: {exc}"
            return
        self.status = f"saved look {written}"

    def load_look(self, path) -> None:
        """Apply a look file over the current parameters and switches; a bad file is shown, nothing changes."""
        from ..look import read_look

        text = str(path or "").strip()
        try:
            look = read_look(Path(text).expanduser())
        except DermisError as exc:
            self.status = f"look not loaded: {exc}"
            return
        look.apply(self.params)
        self.status = f"loaded look {look.source}"
        self.changed()

    def request_screenshot(self, path=None, with_ui: bool = False) -> None:
        """Save a PNG at the end of the next frame: the rendered image, or what the window shows (with_ui)."""
        if path is None:
            stamp = time.strftime("%Y%m%d-%H%M%S")
            self._shot_count += 1
            path = Path.cwd() / f"dermis-{stamp}-{self._shot_count}.png"
        self._pending_shots.append((Path(path), with_ui))

    def reload_shaders(self) -> None:
        """Drop the compiled programs so the next frame compiles the shader files as they are now."""
        drop_programs(self.renderer)
        self.reloads += 1
        self.changed()

    # --- input (moderngl-window callbacks) -------------------------------------------------------
    def _poke(self) -> None:
        self._last_input = time.perf_counter()

    def _imgui_modifiers(self, modifiers) -> None:
        self.io.add_key_event(imgui.Key.mod_ctrl, bool(modifiers.ctrl))
        self.io.add_key_event(imgui.Key.mod_shift, bool(modifiers.shift))
        self.io.add_key_event(imgui.Key.mod_alt, bool(modifiers.alt))

    def _over_panel(self, x: float, y: float) -> bool:
        """The pointer is on the panel (or on one of its popups; ImGui knows that as of the last frame)."""
        if not self.show_ui:
            return False
        fresh = (x, y) == self._mouse_at_frame  # else ImGui's answer is about where the pointer was
        return self.panel.contains(x, y) or (fresh and self.io.want_capture_mouse)

    def _button_index(self, button: int) -> int:
        mouse = self.window.mouse
        return {mouse.left: 0, mouse.right: 1, mouse.middle: 2}.get(button, 0)

    def mouse_position_event(self, x, y, dx, dy) -> None:
        self._mouse = (x, y)
        self.io.add_mouse_pos_event(float(x), float(y))
        self._poke()

    def mouse_press_event(self, x, y, button, modifiers=None) -> None:
        modifiers = modifiers or self.window.modifiers
        self._mouse = (x, y)
        self._imgui_modifiers(modifiers)
        self.io.add_mouse_pos_event(float(x), float(y))
        self.io.add_mouse_button_event(self._button_index(button), True)
        self._poke()
        if self._drag is not None or self._over_panel(x, y):
            return
        divider = self.divider_x()
        if button == self.window.mouse.left and divider is not None and abs(x - divider) <= DIVIDER_GRAB:
            self._drag = ("divider", button)
            return
        if button == self.window.mouse.left:
            self._drag = ("light" if modifiers.shift else "orbit", button)
        else:
            self._drag = ("pan", button)

    def mouse_drag_event(self, x, y, dx, dy) -> None:
        self._mouse = (x, y)
        self.io.add_mouse_pos_event(float(x), float(y))
        self._poke()
        if self._drag is None:
            return
        what = self._drag[0]
        if what == "divider":
            x0, _, w, _ = self._display.shown
            scale = self._buffer_size()[0] / max(self.window.size[0], 1)
            self.set_divider((x * scale - x0) / max(w, 1))
            return
        if self.compare.kind == "reference" and what in ("orbit", "pan"):
            return  # the reference has one camera
        if what == "orbit":
            self.orbit.rotate(dx, dy)
        elif what == "pan":
            self.orbit.pan(dx, dy, self.window.height, self._camera_base.fov_y)
        else:
            key = self.key_light()
            if key is None:
                return
            self._replace_key_light(vector=drag_light(key.vector, dx, dy))
        self.changed()

    def mouse_release_event(self, x, y, button) -> None:
        self._mouse = (x, y)
        self.io.add_mouse_pos_event(float(x), float(y))
        self.io.add_mouse_button_event(self._button_index(button), False)
        self._poke()
        if self._drag is not None and self._drag[1] == button:
            self._drag = None

    def mouse_scroll_event(self, x_offset, y_offset) -> None:
        self.io.add_mouse_wheel_event(float(x_offset), float(y_offset))
        self._poke()
        if not self._over_panel(*self._mouse):
            self.orbit.zoom(y_offset)
            self.changed()

    def unicode_char_entered(self, char: str) -> None:
        self.io.add_input_character(ord(char))
        self._poke()

    def key_event(self, key, action, modifiers) -> None:
        keys = self.keys
        self._poke()
        self._imgui_modifiers(modifiers)
        if key in self._imgui_keys and action in (keys.ACTION_PRESS, keys.ACTION_RELEASE):
            self.io.add_key_event(self._imgui_keys[key], action == keys.ACTION_PRESS)
        if action != keys.ACTION_PRESS or (self.show_ui and self.io.want_capture_keyboard):
            return
        if key == keys.R:
            self.reset_camera()
        elif key in (keys.P, keys.F12):
            self.request_screenshot(with_ui=bool(modifiers.shift))
        elif key == keys.H:
            self.show_ui = not self.show_ui
        elif key == keys.ESCAPE:
            self.window.close()
        else:
            for name, view in zip(VIEW_KEYS, VIEW_ORDER):
                if key == getattr(keys, name):
                    self.set_view(view)

    def resize(self, width: int, height: int) -> None:
        self.changed()

    # --- the frame -------------------------------------------------------------------------------
    @property
    def moving(self) -> bool:
        """The view, the key light or one of the panel's controls is being dragged now."""
        dragging = self._drag is not None and self._drag[0] != "divider"  # the divider only composes
        # a playing animation holds the frame rate as a drag does (the reduced size while it plays)
        return dragging or (self.show_ui and self.panel.active) or self.timeline.playing

    def render_scene(self, moving: bool = False) -> None:
        """Render with the renderer (the one of ``dermis render``) and show the image; keep the last good one
        on failure. ``moving``: at the reduced resolution that holds the target frame rate."""
        renderer = self.renderer
        renderer.scene.camera = self.orbit.spec(self._camera_base)
        self.ctx.enable_only(moderngl.NOTHING)
        self.ctx.scissor = None
        start = time.perf_counter()
        try:
            self.pose = self.timeline.pose(renderer.scene)
            renderer.set_pose(self.pose)
            full = self.image_rect()[2:]
            size = self.adaptive.size(full, moving)
            # a reduced image gets shadow maps of half the resolution: their cost is the frame's fixed part,
            # which the reduced size cannot lower (the pose or the view moves them every frame)
            renderer.set_shadow_size(self._shadow_size // 2 if size != full else self._shadow_size)
            if self.compare.kind == "reference":
                image = self._render_against_reference()
                full = size = image.shape[1], image.shape[0]  # the reference's own size: never "reduced"
            elif self.compare.on:
                image = self._render_pair(size)
            else:
                image = renderer.render(self.params, layer=self.layer, pipeline=self.pipeline, ts_size=self.ts_size,
                                        encoding="srgb", size=size)
        except Exception as exc:  # a GLSL compile error above all: the viewer keeps running and shows it
            message = getattr(exc, "log", "") or str(exc).strip() or type(exc).__name__
            if message != self.error:
                print(f"dermis view: render failed: {message}", file=sys.stderr)
            self.error = message
        else:
            self.error = None
            self.image = image
            self.reduced = size != full
            self._display.upload(image)
            self.timings = dict(renderer.last_timings)
            self.renders += 1
        self.render_ms = (time.perf_counter() - start) * 1000.0
        self.dirty = False

    def _render_pair(self, size) -> np.ndarray:
        """Both sides of compare mode from the same camera: each at the full size (split) or half the
        width (side by side); kept, so dragging the divider only composes them again."""
        w, h = size
        if self.compare.layout == "side by side":
            size = (max(1, w // 2), h)
        sides = self.compare.sides(self.params, self.layer)
        self.compare.images = tuple(
            self.renderer.render(side.params, layer=side.layer, pipeline=self.pipeline, ts_size=self.ts_size,
                                 encoding="srgb", size=size) for side in sides)
        self.compare.labels = tuple(side.label for side in sides)
        return self.compare.compose()

    def _render_against_reference(self) -> np.ndarray:
        """This configuration at the reference's camera and size, beside the path tracer's image (or its
        FLIP map against this), both at one exposure."""
        ref = self.reference
        self.renderer.scene.camera = self._camera_base  # the reference's camera, not the orbit
        linear = self.renderer.render(self.params, layer=self.layer, pipeline=self.pipeline, ts_size=self.ts_size,
                                      encoding="linear", size=ref.size)
        try:
            mean, error_map = ref.flip(linear)
        except DermisError as exc:  # FLIP is the [reference] extra
            mean, error_map = None, None
            self.status = str(exc)
        self.compare.flip_mean = mean
        flip_side = self.compare.show_flip and error_map is not None
        self.compare.labels = (f"real time ({self.layer})", "FLIP error" if flip_side else "path traced")
        self.compare.images = (ref.pixels(linear), error_map if flip_side else ref.reference_pixels)
        return self.compare.compose()

    def set_compare(self, kind: str | None = None, *, layout: str | None = None, shading: str | None = None,
                    technique: str | None = None, layer: str | None = None, show_flip: bool | None = None) -> None:
        """Change what compare mode shows (compare_view.KINDS); a choice it cannot make is shown, not raised."""
        from ..params import check_layer, shading as shading_spec, technique as technique_spec

        c = self.compare
        try:
            if kind is not None:
                if kind not in KINDS:
                    raise DermisError(f"compare mode '{kind}': choose one of {', '.join(KINDS)}")
                if kind == "reference" and self.reference is None:
                    raise DermisError("compare with the reference: open a canonical scene (dermis view head-back; "
                                      "`dermis info` lists them)")
                if kind == "look file" and c.look is None:
                    raise DermisError("compare with a look file: load one first")
            if layout is not None and layout not in LAYOUTS:
                raise DermisError(f"compare layout '{layout}': choose {' or '.join(LAYOUTS)}")
            shading = shading_spec(shading).name if shading is not None else None
            technique = technique_spec(technique).name if technique is not None else None
            layer = check_layer(layer) if layer is not None else None
        except (DermisError, ParamError) as exc:
            self.status = str(exc)
            return
        for name, value in (("kind", kind), ("layout", layout), ("shading", shading), ("technique", technique),
                            ("layer", layer), ("show_flip", show_flip)):
            if value is not None:
                setattr(c, name, value)
        if c.kind == "reference":
            self.status = "compared at the reference's camera and size: orbiting waits until compare is off"
        self.changed()

    def load_compare_look(self, path) -> None:
        """Read a look file for compare mode's other side and show it."""
        from ..look import read_look

        try:
            self.compare.look = read_look(Path(str(path or "").strip()).expanduser())
        except DermisError as exc:
            self.status = f"look not loaded: {exc}"
            return
        self.set_compare("look file")

    def set_divider(self, fraction: float) -> None:
        """Move the split's divider (a fraction of the image's width); no render, the sides are kept."""
        from .compare_view import MAX_DIVIDER, MIN_DIVIDER

        self.compare.divider = min(MAX_DIVIDER, max(MIN_DIVIDER, float(fraction)))
        if self.compare.on and len(self.compare.images) == 2 and self.image is not None:
            self.image = self.compare.compose()
            self._display.upload(self.image)

    def divider_x(self) -> float | None:
        """Where the split's divider is drawn, in window coordinates; None when there is none."""
        if not self.compare.on or self.compare.layout != "split" or self.image is None:
            return None
        x, _, w, _ = self._display.shown
        column = split_column(self.image.shape[1], self.compare.divider)
        return (x + w * column / self.image.shape[1]) * self.window.size[0] / max(self._buffer_size()[0], 1)

    def frame(self) -> None:
        """One frame: re-render if anything changed, draw the image and the panel, swap."""
        now = time.perf_counter()
        dt = max(now - self._last_frame, 1e-4)
        self.frame_ms = dt * 1000.0  # the last frame's whole time: render, panel, display, swap
        self._last_frame = now
        self._frame_times.append(now)
        if len(self._frame_times) > 1:
            span = self._frame_times[-1] - self._frame_times[0]
            self.fps = (len(self._frame_times) - 1) / span if span > 0 else 0.0
        if self.watcher.poll():
            self.reload_shaders()
        if self.timeline.advance(dt):
            self.dirty = True
        self._reframe()
        moving = self.moving
        if self.reduced and not moving:
            self.dirty = True  # the drag ended: the image again at full resolution
        if self.dirty:
            self.render_scene(moving)
            self.adaptive.record(moving, self.frame_ms, self.render_ms)

        window, ctx = self.window, self.ctx
        window.use()
        ctx.enable_only(moderngl.NOTHING)
        ctx.scissor = None
        size = self._buffer_size()
        ctx.viewport = (0, 0, *size)
        ctx.clear(0.08, 0.08, 0.09, 1.0)
        self._display.draw(self.image_rect(), size)
        if self.show_ui:
            self._draw_panel(dt)
        self._mouse_at_frame = self._mouse
        for path, with_ui in self._pending_shots:
            self._save_screenshot(path, with_ui)
        self._pending_shots = []
        window.swap_buffers()

    def _draw_panel(self, dt: float) -> None:
        imgui.set_current_context(self._imgui_context)
        io = self.io
        io.display_size = self.window.size
        io.display_framebuffer_scale = compute_fb_scale(self.window.size, self.window.buffer_size)
        io.delta_time = dt
        imgui.new_frame()
        self.panel.draw()
        imgui.render()
        self._imgui.render(imgui.get_draw_data())
        self.ctx.enable_only(moderngl.NOTHING)
        self.ctx.scissor = None

    def window_pixels(self) -> np.ndarray:
        """What the window shows now, (H, W, 4) uint8, row 0 at the top."""
        w, h = self._buffer_size()
        raw = self.window.fbo.read(viewport=(0, 0, w, h), components=4)
        pixels = np.frombuffer(raw, np.uint8).reshape(h, w, 4)[::-1].copy()
        pixels[..., 3] = 255
        return pixels

    def _save_screenshot(self, path: Path, with_ui: bool) -> None:
        from ..images import write_png

        image = self.window_pixels() if with_ui else self.image
        if image is None:
            self.status = "nothing rendered yet: no screenshot"
            return
        try:
            write_png(path, image[..., :3])  # opaque RGB, as `dermis render` writes it
        except (DermisError, OSError) as exc:
            self.status = f"screenshot failed: {exc}"
            return
        self.status = f"saved {path}"
        print(f"dermis view: saved {path} ({image.shape[1]}x{image.shape[0]})", file=sys.stderr)

    def run(self, frames: int | None = None, screenshot=None, with_ui: bool = False) -> None:
        """Draw frames until the window closes, or ``frames`` of them; save ``screenshot`` after the last."""
        drawn = 0
        while not self.window.is_closing:
            last = frames is not None and drawn + 1 >= frames
            if last and screenshot is not None:
                self.request_screenshot(screenshot, with_ui)
            self.frame()
            drawn += 1
            if last:
                break
            idle = not self.dirty and time.perf_counter() - self._last_input > ACTIVE_SECONDS
            if idle and self._wait_events is not None and frames is None:
                self._wait_events(IDLE_WAIT)  # wakes on any input; nothing is rendered while idle

    def close(self) -> None:
        """Release the renderer, the panel's GL objects, the ImGui context and the window."""
        self.renderer.release()
        self._display.release()
        imgui.set_current_context(self._imgui_context)
        self._imgui.shutdown()
        imgui.destroy_context(self._imgui_context)
        self.window.destroy()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
