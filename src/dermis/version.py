"""The version of dermis, in one place: the package, the bake cache's keys and the stored walks name it."""

__version__ = "0.1.0"  # as pyproject.toml says
