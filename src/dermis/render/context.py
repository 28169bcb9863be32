"""The OpenGL context: headless EGL by default, OpenGL 3.3 core as the floor."""

from __future__ import annotations

import os

from ..errors import DermisError

GL_FLOOR = 330

INSTALL_HINT = (
    "on Debian/Ubuntu install the EGL and Mesa drivers: sudo apt-get install libegl1 libgl1-mesa-dri"
)


def create_context(backend: str | None = None):
    """Make a standalone moderngl context, or raise one clear :class:`DermisError`.

    ``backend`` defaults to ``$DERMIS_GL_BACKEND`` or ``egl`` (no display needed).
    """
    import moderngl

    backend = backend or os.environ.get("DERMIS_GL_BACKEND", "egl")
    try:
        ctx = moderngl.create_standalone_context(backend=backend, require=GL_FLOOR)
    except Exception as exc:  # glcontext raises plain Exceptions with the loader's message
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise DermisError(f"no OpenGL {GL_FLOOR // 100}.{GL_FLOOR % 100 // 10} context through {backend} ({reason}); {INSTALL_HINT}") from None
    return ctx


_shared = None


def shared_context():
    """The process's one context, made on first use.

    Renderers share it: several standalone EGL contexts in one process fight over which
    is current, and dropping one can unbind another.
    """
    global _shared
    if _shared is None:
        _shared = create_context()
    return _shared


def renderer_name(ctx) -> str:
    return ctx.info.get("GL_RENDERER", "unknown")


def draw_into(framebuffer, viewport) -> None:
    """Make ``framebuffer`` the target of the next draws, over ``viewport`` (x, y, width, height).

    moderngl keeps a viewport per framebuffer, and ``ctx.viewport`` sets the *bound* one's: a viewport
    set before binding lands on the previous target and stays there for its next use (a texture-space
    frame once left the output target drawing a corner). So every pass binds through here, which sets
    the target's own viewport first.
    """
    framebuffer.viewport = tuple(int(v) for v in viewport)
    framebuffer.use()
