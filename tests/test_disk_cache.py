"""The cache on disk (dermis.disk_cache): the same inputs read back what was made, a damaged entry or
an unwritable folder only costs the time to make it again, and what is cached equals what is made."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from dermis import disk_cache


def test_damaged_entries_are_made_again_and_replaced(tmp_path, monkeypatch):
    monkeypatch.setenv("DERMIS_CACHE", str(tmp_path))
    calls = []

    def make():
        calls.append(1)
        return {"a": np.arange(5.0), "b": np.array("text")}

    first = disk_cache.cached_arrays("t", {"n": 5}, (), make)
    again = disk_cache.cached_arrays("t", {"n": 5}, (), make)
    assert len(calls) == 1 and np.array_equal(again["a"], first["a"]) and str(again["b"]) == "text"
    entry = disk_cache.entry_path("t", {"n": 5}, (), ".npz")
    entry.write_bytes(b"not a zip file")
    repaired = disk_cache.cached_arrays("t", {"n": 5}, (), make)
    assert len(calls) == 2 and np.array_equal(repaired["a"], first["a"])
    assert disk_cache.cached_arrays("t", {"n": 5}, (), make) and len(calls) == 2  # the entry was replaced
    single = disk_cache.entry_path("u", {}, ())
    single.write_bytes(b"\x93NUMPY garbage")
    value, hit = disk_cache.cached("u", {}, (), lambda: np.ones(3))
    assert not hit and np.array_equal(value, np.ones(3))


def test_an_unwritable_cache_folder_only_costs_time(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("in the way")
    monkeypatch.setenv("DERMIS_CACHE", str(blocker / "cache"))  # a folder cannot be made under a file
    value, hit = disk_cache.cached("v", {}, (), lambda: np.zeros(2))
    assert not hit and np.array_equal(value, np.zeros(2))
    env = dict(os.environ, DERMIS_CACHE=str(blocker / "cache"))
    result = subprocess.run([sys.executable, "-m", "dermis", "render", "--size", "32x32", "--out", str(tmp_path / "h.png")],
                            env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0 and (tmp_path / "h.png").is_file(), result.stderr[-500:]


def test_the_cached_default_head_is_the_head_built(tmp_path, monkeypatch):
    from dermis.scene.default_head import build_default_head, default_head

    monkeypatch.setenv("DERMIS_CACHE", str(tmp_path))
    built_mesh, built_maps = build_default_head(64)
    for _ in range(2):  # made, then read back
        mesh, maps = default_head(64)
        for field in ("positions", "normals", "uvs", "indices", "tangents"):
            assert np.array_equal(getattr(mesh, field), getattr(built_mesh, field)), field
        assert maps.keys() == built_maps.keys()
        for kind, image in maps.items():
            assert np.array_equal(image.data, built_maps[kind].data) and image.color_space == built_maps[kind].color_space


def test_keys_follow_the_inputs_and_the_source():
    key = disk_cache.cache_key("k", {"a": 1}, [np.ones(2)])
    assert key == disk_cache.cache_key("k", {"a": 1}, [np.ones(2)])
    assert key != disk_cache.cache_key("k", {"a": 2}, [np.ones(2)]) != disk_cache.cache_key("k", {"a": 1}, [np.zeros(2)])
    assert len(disk_cache.source_digest()) == 64
