"""The canonical scenes' names: shapes times lightings, and the edge plate (a module of its own so
`dermis info` lists them without building a scene)."""

SHAPES = ("sphere", "slab", "head", "lee-perry-smith")
LIGHTINGS = ("front", "side", "back")
EDGE = "edge"  # the profile-measuring plate (reference.edge_scene): its own shape and light


def all_names() -> list[str]:
    return [f"{shape}-{light}" for shape in SHAPES for light in LIGHTINGS] + [EDGE]
