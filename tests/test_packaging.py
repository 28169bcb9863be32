"""The package whole: a wheel built from the repository carries every file the code reads at run time."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHADERS = ROOT / "src" / "dermis" / "shaders"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel built from a clean copy of the sources (an egg-info left by `pip install -e` lists files
    from earlier builds, and setuptools would pack those whatever the package data says)."""
    import shutil

    tree = tmp_path_factory.mktemp("tree")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, tree / name)
    shutil.copytree(ROOT / "src", tree / "src", ignore=shutil.ignore_patterns("*.egg-info", "__pycache__"))
    out = tmp_path_factory.mktemp("wheel")
    result = subprocess.run([sys.executable, "-m", "pip", "wheel", str(tree), "--no-deps", "-q", "-w", str(out)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    (found,) = out.glob("dermis-*.whl")
    return found


def test_the_wheel_holds_every_shader_file(wheel):
    with zipfile.ZipFile(wheel) as zf:
        packed = {Path(name).name for name in zf.namelist() if name.startswith("dermis/shaders/")}
    on_disk = {p.name for p in SHADERS.iterdir() if p.is_file()}
    assert on_disk - packed == set(), f"missing from the wheel: {sorted(on_disk - packed)}"


def test_the_wheel_holds_the_stored_references_and_profiles(wheel):
    """dermis compare SCENE reads its stored reference from the package; the optics their stored walks."""
    data = ROOT / "src" / "dermis"
    with zipfile.ZipFile(wheel) as zf:
        packed = set(zf.namelist())
    for folder in ("reference/stored", "optics/data"):
        on_disk = {f"dermis/{folder}/{p.name}" for p in (data / folder).iterdir() if p.is_file()}
        assert on_disk and on_disk - packed == set(), f"missing from the wheel: {sorted(on_disk - packed)}"


def test_every_shader_the_renderer_names_exists():
    """Each shader file named in the render code is in the folder (a typo or a file left uncommitted)."""
    import re

    named = set()
    for source in (ROOT / "src" / "dermis").rglob("*.py"):
        named |= set(re.findall(r'"([a-z_0-9]+\.(?:vert|frag|geom|glsl))"', source.read_text()))
    for shader in SHADERS.iterdir():
        named |= set(re.findall(r'#include\s+"([^"]+)"', shader.read_text()))
    missing = sorted(name for name in named if not (SHADERS / name).is_file())
    assert not missing, missing
