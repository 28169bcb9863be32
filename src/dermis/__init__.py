"""dermis: real-time realistic skin shading.

Implements the multi-technique skin shader of "Realistic Shading of Human Skin in
Real Time" (detail normals, colour ramps, backscattering, Oren-Nayar, environment
light, occlusion, shadows, oily and sweaty specular, Campin's subsurface
approximation, ear and nose translucency, rim light, texture-space lighting) on a
headless OpenGL renderer.

    import dermis
    scene = dermis.load_scene()                # the embedded default head
    renderer = dermis.Renderer(scene, size=(640, 480))
    image = renderer.render()                  # (H, W, 4) uint8, sRGB
    scene.params["specular_power"] = 80
    hdr = renderer.render(encoding="linear")   # float32 linear light
"""

from .errors import DermisError
from .version import __version__  # noqa: F401

__all__ = ["DermisError", "MapRequest", "Params", "Renderer", "Scene", "load_scene", "scene_pose", "write_image"]

# Loaded when first asked for: `import dermis` (and `dermis --help`) stays light; the scene pulls in
# numpy and the skin's optics, the renderer moderngl.
_LAZY = {"Params": ("params", "Params"), "MapRequest": ("scene.scene", "MapRequest"), "Scene": ("scene.scene", "Scene"),
         "load_scene": ("scene.scene", "load_scene"), "Renderer": ("render.renderer", "Renderer"),
         "write_image": ("output", "write_image"), "scene_pose": ("settings", "scene_pose")}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module, attribute = _LAZY[name]
        return getattr(importlib.import_module(f".{module}", __name__), attribute)
    raise AttributeError(f"module 'dermis' has no attribute '{name}'")
