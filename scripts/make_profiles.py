#!/usr/bin/env python
"""Regenerate the Monte-Carlo reference profiles of Jensen's skins (src/dermis/optics/data/random_walk_*.json).

    python scripts/make_profiles.py [--photons N] [--seed S] [--medium skin1 --medium skin2]

Each channel of each skin walks N photons (default 4 million: about 4 minutes for both skins on one
core here; the relative standard error of Rd is under 0.1 %). Run it under `nice` on a shared machine.
"""

from __future__ import annotations

import argparse
import time

from dermis.optics.medium import MEDIA
from dermis.optics.random_walk import STORED_PHOTONS, STORED_SEED, save_walk, walk_medium


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--photons", type=int, default=STORED_PHOTONS, help="photons per channel")
    parser.add_argument("--seed", type=int, default=STORED_SEED)
    parser.add_argument("--medium", action="append", choices=sorted(MEDIA), help="default: every skin")
    args = parser.parse_args()
    if args.photons < 64:
        parser.error("--photons must be at least 64")
    for name in args.medium or sorted(MEDIA):
        start = time.perf_counter()

        def progress(c, r, name=name):
            print(f"{name} {'rgb'[c]}: Rd {r.reflectance:.5f} +- {r.reflectance_se:.5f} "
                  f"({r.reflectance_se / max(r.reflectance, 1e-300) * 100:.3f} %), {r.photons} photons, "
                  f"{r.steps / r.photons:.0f} steps each, {r.seconds:.1f} s", flush=True)

        walk = walk_medium(MEDIA[name], args.photons, args.seed, progress=progress)
        path = save_walk(walk)
        print(f"wrote {path} ({time.perf_counter() - start:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
