"""Path-trace the canonical scenes into src/dermis/reference/stored/ (shipped with the package), and (--report) measure every real-time
mode against them for docs/accuracy.md.

    python scripts/make_references.py                  # every missing reference (about 20 min on 2 cores)
    python scripts/make_references.py --force          # all of them again
    python scripts/make_references.py --only head-back --only sphere-side
    python scripts/make_references.py --report         # results.json, plots and error maps of docs/accuracy.md
    python scripts/make_docs.py --numbers              # then docs/accuracy.md and the README from results.json

Needs the extra: pip install -e ".[reference]". The real head's references are made where
../shared/assets/lee-perry-smith is present. Each reference records how it was made (spp, seed,
time, Mitsuba variant, estimated noise) in its EXR header.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS_IMAGES = ROOT / "docs" / "images" / "accuracy"
RESULTS = DOCS_IMAGES / "results.json"


def make(names, force: bool) -> None:
    from dermis.reference import scenes
    from dermis.reference.compare import Reference, stored_reference_path, write_reference
    from dermis.reference.mitsuba_scene import render_reference

    for name in names:
        path = stored_reference_path(name)
        if path.exists() and not force:
            print(f"{name}: {path.relative_to(ROOT)} exists (--force to make it again)")
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        canonical = scenes.build(name)
        start = time.perf_counter()
        result = render_reference(canonical.scene, canonical.size, canonical.spp, environment=canonical.environment,
                                  name=name)
        result.meta.update({"preset": None, "view": None, "canonical": True, "why": canonical.why or None})
        write_reference(path, Reference(result.image, result.meta, result.first_half))
        print(f"{name}: {canonical.size[0]}x{canonical.size[1]}, {canonical.spp} spp, {result.meta['seconds']:.1f} s "
              f"path tracing ({time.perf_counter() - start:.1f} s in all), noise ~{result.meta['noise_rel_l1'] * 100:.1f} % "
              f"rel. L1, FLIP {result.meta['noise_flip']:.3f} between halves -> {path.relative_to(ROOT)}", flush=True)


def report(names, frames: int, timing_size) -> None:
    from make_docs import edge_table, markdown_table  # the docs' tables (this script's folder is on the path)

    from dermis.images import write_png
    from dermis.reference import compare as cmp
    from dermis.reference import scenes

    DOCS_IMAGES.mkdir(parents=True, exist_ok=True)
    all_results, by_lighting = {}, {}
    for name in names:
        path = cmp.stored_reference_path(name)
        if not path.exists():
            print(f"{name}: no stored reference; skipped", file=sys.stderr)
            continue
        ref = cmp.read_reference(path, name)
        canonical = scenes.build(name)
        result = cmp.compare(canonical.scene, ref, frames=frames, timing_size=timing_size, name=name,
                             edge=name == scenes.EDGE, shadow_size=canonical.shadow_size)
        write_png(DOCS_IMAGES / f"{name}.png", cmp.montage(result, zoom=2))
        data = result.to_json()
        all_results[name] = data
        print(f"{name}: closest {data['best']}", flush=True)
        if name == scenes.EDGE:  # its own plot: the response across the edge
            from dermis.reference.edge_scene import plot_edge

            plot_edge(data["edge"], {r["mode"]: r["edge_error"] for r in data["modes"]}, DOCS_IMAGES / "edge-response.png")
            continue
        by_lighting.setdefault(canonical.lighting, {})[canonical.shape] = result.results
    for lighting, series in by_lighting.items():
        cmp.plot_error_vs_cost(series, DOCS_IMAGES / f"error-vs-cost-{lighting}.png",
                               title=f"{lighting} light: FLIP against cost ({all_results and next(iter(all_results.values()))['renderer']})")
    RESULTS.write_text(json.dumps(all_results, indent=1) + "\n")
    print(f"wrote {RESULTS.relative_to(ROOT)} and the pictures in {DOCS_IMAGES.relative_to(ROOT)}")
    print()
    print(markdown_table(all_results))
    if scenes.EDGE in all_results:
        print()
        print(edge_table(all_results[scenes.EDGE]))
    print("\nthen: python scripts/make_docs.py --numbers (docs/accuracy.md and the README from results.json)")


def main() -> None:
    from dermis.reference import scenes

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", action="append", help="one canonical scene (repeatable)")
    parser.add_argument("--force", action="store_true", help="path-trace references that exist again")
    parser.add_argument("--report", action="store_true", help="compare every mode against the stored references")
    parser.add_argument("--frames", type=int, default=5, help="timed frames per mode in the report (median)")
    parser.add_argument("--timing-size", default="640x480", help="WIDTHxHEIGHT of the timed frames in the report")
    args = parser.parse_args()
    names = args.only or scenes.available_names()
    for name in names:
        scenes.split_name(name)
    if args.report:
        w, h = (int(v) for v in args.timing_size.split("x"))
        report(names, args.frames, (w, h))
    else:
        make(names, args.force)


if __name__ == "__main__":
    main()
