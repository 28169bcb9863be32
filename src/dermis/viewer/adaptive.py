"""The viewer's resolution while something is being dragged: reduced to hold a frame rate, full at rest.

On a software rasteriser a frame of the real head at 1280x720 takes about 80 ms, so orbiting it
at full resolution is jerky. While the view, the key light or a slider is dragged, frames are
rendered at a fraction of the window's size and shown scaled up; the fraction is chosen from the
last frames' times to hold ``target_fps``, and learned across drags. When the drag ends the next
frame renders at full resolution again.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

SCALE_STEPS = tuple(k / 8 for k in range(2, 9))  # 25 % to 100 % of each side: few target sizes to reallocate
DEFAULT_TARGET_FPS = 24.0
MAX_TARGET_FPS = 60.0


@dataclass
class AdaptiveResolution:
    """Chooses the fraction of the window's size to render at. ``target_fps`` 0 turns it off."""

    target_fps: float = DEFAULT_TARGET_FPS
    scale: float = 1.0  # the fraction used while moving, learned from the frames drawn so
    # the last frames' (scale, render ms): recent ones only, as what a frame costs changes with the view
    seen: deque = field(default_factory=lambda: deque(maxlen=6))

    def size(self, window_size: tuple[int, int], moving: bool) -> tuple[int, int]:
        """The render size for a frame of a ``window_size`` window."""
        scale = self.scale if moving and self.target_fps > 0 else 1.0
        w, h = window_size
        return max(1, round(w * scale)), max(1, round(h * scale))

    def predicted_ms(self, scale: float) -> float:
        """The render time at ``scale`` from those seen: a fixed part plus a part by the pixels
        (ms = a + b s^2, least squares) once two scales were seen, by the pixels alone before."""
        seen = list(self.seen)
        if len({s for s, _ in seen}) < 2:
            s0, ms0 = seen[-1]
            return ms0 * (scale / s0) ** 2
        x = [s * s for s, _ in seen]
        y = [ms for _, ms in seen]
        mx, my = sum(x) / len(x), sum(y) / len(y)
        b = sum((xi - mx) * (yi - my) for xi, yi in zip(x, y)) / max(sum((xi - mx) ** 2 for xi in x), 1e-12)
        b = max(b, 0.0)
        return max(my - b * mx, 0.0) + b * scale * scale

    def record(self, moving: bool, frame_ms: float, render_ms: float) -> None:
        """Learn from a frame drawn while moving: ``frame_ms`` the whole frame (render, panel, display),
        ``render_ms`` its render at the current scale; the rest of the frame is taken as fixed. The
        next frame's scale moves one step toward the largest that fits the frame rate: no jumps,
        no flicker between two far sizes."""
        if not moving or self.target_fps <= 0 or render_ms <= 0:
            return
        self.seen.append((self.scale, render_ms))
        budget = 1000.0 / self.target_fps - max(frame_ms - render_ms, 0.0)
        fits = [s for s in SCALE_STEPS if self.predicted_ms(s) <= budget]
        wanted = max(fits) if fits else SCALE_STEPS[0]
        current = SCALE_STEPS.index(self.scale) if self.scale in SCALE_STEPS else len(SCALE_STEPS) - 1
        if wanted < self.scale:
            self.scale = SCALE_STEPS[current - 1]
        elif wanted > self.scale:
            self.scale = SCALE_STEPS[current + 1]
