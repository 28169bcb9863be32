"""The viewer's animation state: which animation plays, where it is, and the morph sliders' weights.

Its pose goes through dermis.settings.scene_pose like every other entry point's: the sliders are the
render's own morph weights, so they win over the animation for the targets they set.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Timeline:
    animations: tuple[str, ...] = ()  # the scene's, by name
    durations: tuple[float, ...] = ()
    morph_names: tuple[str, ...] = ()
    animation: int = 0  # index into animations
    time: float = 0.0  # seconds into it
    playing: bool = False
    speed: float = 1.0
    morphs: dict = field(default_factory=dict)  # name -> weight the sliders set (only those moved)
    posed: bool = False  # the timeline or a slider has been touched: the frames are posed

    @classmethod
    def of(cls, scene) -> "Timeline":
        rig = getattr(scene, "rig", None)
        if rig is None:
            return cls()
        return cls(tuple(a.name for a in rig.animations), tuple(float(a.duration) for a in rig.animations),
                   tuple(rig.morph_names))

    @property
    def has_animation(self) -> bool:
        return bool(self.animations)

    @property
    def duration(self) -> float:
        return self.durations[self.animation] if self.durations else 0.0

    def advance(self, seconds: float) -> bool:
        """Move the playhead on while playing, looping at the end; whether it moved."""
        if not (self.playing and self.has_animation):
            return False
        span = self.duration
        self.time = (self.time + seconds * self.speed) % span if span > 0 else 0.0
        return True

    def play(self, on: bool = True) -> None:
        self.playing = bool(on) and self.has_animation
        self.posed = self.posed or self.playing

    def seek(self, seconds: float) -> None:
        self.time = min(max(float(seconds), 0.0), self.duration)
        self.posed = self.has_animation

    def choose(self, index: int) -> None:
        self.animation = int(index) % max(len(self.animations), 1)
        self.time = min(self.time, self.duration)
        self.posed = self.has_animation

    def set_morph(self, name: str, weight: float) -> None:
        self.morphs[name] = float(weight)
        self.posed = True

    def weight(self, name: str, pose) -> float:
        """What a slider shows: its own weight, else the pose's (the animation's)."""
        if name in self.morphs:
            return self.morphs[name]
        return float(pose.weights[self.morph_names.index(name)]) if pose is not None else 0.0

    def pose(self, scene):
        """The pose to draw (None: the scene as loaded, until the timeline or a slider is touched)."""
        from ..settings import scene_pose

        if not self.posed:
            return scene_pose(scene)
        animation = self.animations[self.animation] if self.has_animation else None
        return scene_pose(scene, animation, self.time if animation else None, self.morphs)
