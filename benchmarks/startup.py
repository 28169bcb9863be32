"""What a new user waits for: each command as a fresh process, against the floor, measured in one run.

    python benchmarks/startup.py [--repeats 7] [--json docs/measurements/startup.json] [--src PATH]

The floor is a Python process that imports numpy, Pillow and moderngl and opens an EGL context: no
program that renders with them starts faster. Each command (`dermis --help`, `dermis info`,
`dermis render` of the default head at its default 1280x720) runs ``--repeats`` times, interleaved with
the floor so drift hits all alike; the median wall time and its ratio to the floor's median are
reported. `dermis render` runs with the cache filled (every start after the first) and with an empty
cache (a machine's first render). The render's phases (imports, the scene, the renderer with its GL
context and textures, the frame, the PNG) are timed inside one more process. ``--src`` measures
another checkout's ``src`` (as PYTHONPATH), for a before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FLOOR = "import numpy, PIL.Image, moderngl; moderngl.create_context(standalone=True, backend='egl').release()"
PHASES = """
import time, sys
t = [time.perf_counter()]
try:
    import dermis.cli.commands  # the command group (dermis.cli itself loads it lazily)
except ImportError:
    import dermis.cli  # a checkout from before the command group had a module of its own
t.append(time.perf_counter())
from dermis.cli.common import scene_from_flags
scene = scene_from_flags(None)
t.append(time.perf_counter())
from dermis.render.renderer import Renderer
renderer = Renderer(scene, size=(1280, 720), samples=4)
t.append(time.perf_counter())
image = renderer.render()
t.append(time.perf_counter())
from dermis.output import write_image
write_image(sys.argv[1], image)
t.append(time.perf_counter())
print(" ".join(f"{b - a:.4f}" for a, b in zip(t, t[1:])))
"""
PHASE_NAMES = ("imports (the command group)", "the default head (scene)", "renderer: GL context, maps, environment",
               "the frame", "the PNG written")


def _wall(argv, env) -> float:
    start = time.perf_counter()
    subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def measure(repeats: int, src: str | None) -> dict:
    env = dict(os.environ)
    if src:
        env["PYTHONPATH"] = str(Path(src).resolve())
    cache = tempfile.mkdtemp(prefix="dermis-startup-cache-")
    env["DERMIS_CACHE"] = cache
    out = Path(cache) / "head.png"
    dermis = [sys.executable, "-m", "dermis"]
    commands = {
        "dermis --help": dermis + ["--help"],
        "dermis info": dermis + ["info"],
        "dermis render": dermis + ["render", "--out", str(out)],
    }
    _wall(commands["dermis render"], env)  # fills the cache (and warms the OS's file cache)
    times: dict[str, list[float]] = {"floor": [], **{name: [] for name in commands}, "dermis render, empty cache": []}
    phases = []
    for _ in range(repeats):
        times["floor"].append(_wall([sys.executable, "-c", FLOOR], env))
        for name, argv in commands.items():
            times[name].append(_wall(argv, env))
        empty = dict(env, DERMIS_CACHE=tempfile.mkdtemp(prefix="dermis-startup-empty-"))
        times["dermis render, empty cache"].append(_wall(commands["dermis render"], empty))
        result = subprocess.run([sys.executable, "-c", PHASES, str(out)], env=env, check=True, capture_output=True,
                                text=True)
        phases.append([float(v) for v in result.stdout.split()])
    floor = statistics.median(times["floor"])
    return {
        "floor_s": round(floor, 3),
        "commands": {name: {"median_s": round(statistics.median(v), 3), "over_floor": round(statistics.median(v) / floor, 2)}
                     for name, v in times.items() if name != "floor"},
        "render_phases_s": {name: round(statistics.median(p[k] for p in phases), 3) for k, name in enumerate(PHASE_NAMES)},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--src", help="another checkout's src folder to measure (PYTHONPATH)")
    parser.add_argument("--json", type=Path, help="store the result under this key file's 'latest' (or --key)")
    parser.add_argument("--key", default="latest")
    args = parser.parse_args()
    result = measure(args.repeats, args.src)
    print(f"floor (python + numpy + Pillow + moderngl + an EGL context): {result['floor_s']:.2f} s")
    for name, row in result["commands"].items():
        print(f"{name:32s} {row['median_s']:6.2f} s  {row['over_floor']:5.2f}x the floor")
    print("dermis render's phases (cache filled):")
    for name, seconds in result["render_phases_s"].items():
        print(f"  {name:42s} {seconds:6.3f} s")
    if args.json:
        stored = json.loads(args.json.read_text()) if args.json.is_file() else {}
        stored[args.key] = {"source": f"python benchmarks/startup.py --repeats {args.repeats}",
                            "machine": "the development machine: 2 x86-64 cores, no GPU, Mesa llvmpipe (LLVM 15, "
                                       "256-bit) through EGL", **result}
        args.json.write_text(json.dumps(stored, indent=2) + "\n")


if __name__ == "__main__":
    main()
