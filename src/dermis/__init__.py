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
from .params import Params
from .scene.scene import MapRequest, Scene, load_scene
from .version import __version__

__all__ = ["DermisError", "MapRequest", "Params", "Renderer", "Scene", "load_scene", "write_image"]


def __getattr__(name):
    # The renderer pulls in moderngl; keep `import dermis` light for loading and baking.
    if name == "Renderer":
        from .render.renderer import Renderer

        return Renderer
    if name == "write_image":
        from .output import write_image

        return write_image
    raise AttributeError(name)
