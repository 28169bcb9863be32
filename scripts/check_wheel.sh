#!/usr/bin/env bash
# The package as a user installs it: build a wheel from the committed sources, install it into a fresh
# virtual environment outside the checkout, and render both pipelines and one bake from there (a file
# missing from the package data fails here, not on a user's machine).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# the committed tree, clean: no egg-info or build folder of an editable install can leak into the wheel
mkdir "$work/tree"
git -C "$root" archive HEAD | tar -x -C "$work/tree"
python3 -m pip wheel "$work/tree" --no-deps -q -w "$work/dist"
python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install -q "$work"/dist/dermis-*.whl

cd "$work" && mkdir run && cd run   # outside the checkout: only the installed package is importable
"$work/venv/bin/dermis" render --size 96x64 --out single.png
"$work/venv/bin/dermis" render --size 96x64 --pipeline texture-space --ts-size 128 --out ts.png
"$work/venv/bin/dermis" bake environment --out-dir env
"$work/venv/bin/dermis" render --size 96x64 --environment env --out env.png
"$work/venv/bin/dermis" render --size 96x64 --shading physical --disable pre-integrated --enable separable-sss --out sss.png
"$work/venv/bin/dermis" render --size 96x64 --shading physical --pipeline texture-space --ts-size 128 --enable sum-of-gaussians --out sog.png
"$work/venv/bin/python" - <<'PY'
import numpy as np
from PIL import Image
for name in ("single.png", "ts.png", "env.png", "sss.png", "sog.png"):
    a = np.asarray(Image.open(name), np.float64)
    assert a.std() > 5, f"{name} is blank"
print("wheel check: installed package renders both pipelines, both diffusion passes and bakes an environment")
PY
