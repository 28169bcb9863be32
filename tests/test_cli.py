"""The command line as a user meets it: outputs, and one clear line for each mistake."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def assert_user_error(result, *fragments):
    assert result.exit_code == 2, (result.exit_code, result.output)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    text = " ".join(result.output.split())
    assert "Traceback" not in text and "error:" in text
    for fragment in fragments:
        assert fragment in text, (fragment, text)


def test_info_json_lists_the_one_table():
    from dermis.params import PARAMETERS, TECHNIQUES

    result = run("info", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert [p["name"] for p in data["parameters"]] == [p.name for p in PARAMETERS]
    assert [t["name"] for t in data["techniques"]] == [t.name for t in TECHNIQUES]
    for p in data["parameters"]:
        assert set(p) >= {"name", "default", "min", "max", "units", "doc"}
    assert "final" in [layer["name"] for layer in data["layers"]]


def test_render_a_scene_file_png_and_exr(tmp_path, head_files):
    png, exr = tmp_path / "head.png", tmp_path / "head.exr"
    result = run("render", head_files["scene"], "--size", "96x64", "--out", png)
    assert result.exit_code == 0, result.output
    result = run("render", head_files["scene"], "--size", "96x64", "--out", exr)
    assert result.exit_code == 0, result.output
    from dermis.images import linear_to_srgb, read_exr, read_image

    ldr, hdr = read_image(png), read_exr(exr)
    assert ldr.shape == (64, 96, 3) and hdr.shape == (64, 96, 3)
    # the PNG is the EXR through the sRGB curve (within 8-bit and half-float rounding)
    encoded = np.rint(linear_to_srgb(hdr) * 255)
    assert np.abs(encoded - ldr).max() <= 2
    assert hdr.max() > 0.2 and ldr.std() > 10  # something lit is in the picture


def test_set_changes_the_render(tmp_path, head_files):
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert run("render", head_files["scene"], "--size", "64x64", "--out", a).exit_code == 0
    assert run("render", head_files["scene"], "--size", "64x64", "--out", b, "--set", "exposure=1").exit_code == 0
    from dermis.images import read_image

    before, after = read_image(a).astype(int), read_image(b).astype(int)
    head = np.abs(before - before[0, 0]).sum(axis=2) > 6  # pixels that are not background
    assert head.mean() > 0.2
    assert after[head].mean() > before[head].mean() * 1.15  # one stop brighter, before clipping


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["--set", "specular_powr=3"], ["unknown parameter 'specular_powr'", "specular_power"]),
        (["--set", "specular_power=1e6"], ["specular_power", "out of range"]),
        (["--set", "exposure=nan"], ["exposure", "out of range"]),
        (["--set", "exposure"], ["NAME=VALUE"]),
        (["--map", "skin=x.png"], ["unknown map kind 'skin'"]),
        (["--map", "color=/nonexistent/albedo.png"], ["/nonexistent/albedo.png", "does not exist"]),
        (["--size", "12by9"], ["--size", "WIDTHxHEIGHT"]),
        (["--size", "0x100"], ["out of range"]),
        (["--view", "top"], ["unknown view 'top'"]),
        (["--layer", "shiny"], ["unknown layer 'shiny'"]),
        (["--enable", "glow"], ["unknown technique 'glow'"]),
        (["--uv-origin", "middle"], ["uv origin 'middle'"]),
        (["--out", "head.jpg"], ["head.jpg", ".png", ".exr"]),
        (["--out", "/nonexistent/dir/head.png"], ["/nonexistent/dir", "does not exist"]),
    ],
)
def test_bad_flags_give_one_line_and_no_file(tmp_path, monkeypatch, head_files, args, fragments):
    monkeypatch.chdir(tmp_path)
    default_out = ["--out", str(tmp_path / "x.png")] if "--out" not in args else []
    result = run("render", head_files["scene"], "--size", "32x32", *default_out, *args)
    assert_user_error(result, *fragments)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name, content", [("truncated.glb", None), ("garbage.glb", b"not a gltf file at all"),
                                           ("empty.obj", b"")])
def test_bad_mesh_files_leave_no_output(tmp_path, head_files, name, content):
    path = tmp_path / name
    path.write_bytes(head_files["mesh"].read_bytes()[:50_000] if content is None else content)
    out = tmp_path / "out.png"
    result = run("render", path, "--size", "32x32", "--out", out)
    assert_user_error(result, str(path))
    assert not out.exists()


def _subprocess(args, env=None):
    return subprocess.run([sys.executable, "-m", "dermis", *map(str, args)], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=120)


def test_no_gl_gives_install_hint_not_traceback(tmp_path, head_files):
    # glvnd with no EGL vendor library is exactly a machine without Mesa's EGL
    out = tmp_path / "x.png"
    proc = _subprocess(["render", head_files["scene"], "--size", "32x32", "--out", out],
                       env={"__EGL_VENDOR_LIBRARY_FILENAMES": str(tmp_path / "none.json")})
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "libegl1" in proc.stderr
    lines = [line for line in proc.stderr.strip().splitlines() if not line.startswith("notice:")]
    assert len(lines) <= 3 and lines[0].startswith("error:")  # one message, wrapped at most by the terminal
    assert not out.exists()


def test_nan_mesh_from_the_command_line(tmp_path):
    mesh = tmp_path / "nan.obj"
    mesh.write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    proc = _subprocess(["render", mesh, "--out", tmp_path / "x.png"])
    assert proc.returncode == 2 and "NaN" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.png").exists()


def test_error_text_is_shown_verbatim_not_as_markup(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[[lights]]\ndirection = [0, 0, 1]\nintensity = 'x'\n")
    result = run("render", scene, "--out", tmp_path / "x.png")
    assert_user_error(result, "[[lights]] #1 intensity")


def test_a_closed_pipe_ends_quietly():
    """`dermis info --json | head -1`: the reader goes away after a line; no traceback, no message."""
    process = subprocess.Popen([sys.executable, "-m", "dermis", "info", "--json"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE)
    assert process.stdout.readline().strip() == b"{"
    process.stdout.close()
    assert process.wait(timeout=60) in (0, 1)
    assert process.stderr.read() == b""


@pytest.mark.parametrize("command", [["render", "--size", "2048x2048"], ["bake", "ao", "MESH", "--size", "2048"]])
def test_ctrl_c_during_a_render_or_a_bake_is_one_line_and_exit_130(tmp_path, head_files, command):
    """SIGINT a second in (at work: several seconds of it are left): exit 130, one line, nothing left in the folder.
    Wherever it lands (imports, the scene, the frame, the file being written), the answer is the same."""
    import signal
    import time

    out = tmp_path / "out"
    out.mkdir()
    argv = [str(head_files["mesh"]) if a == "MESH" else a for a in command] + ["--out", str(out / "result.png")]
    # a test run in the background inherits SIGINT ignored: give it a terminal's default disposition
    process = subprocess.Popen([sys.executable, "-m", "dermis", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(1.0)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr[-800:]
    assert stderr.strip().splitlines()[-1] == ("interrupted: stopped by Ctrl-C; no half-written file is left (a batch "
                                               "run again goes on where it stopped)"), stderr[-800:]
    assert "Traceback" not in stderr and list(out.iterdir()) == []
