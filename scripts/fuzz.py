"""Fuzz dermis' inputs: scene files, glTF, OBJ, map images, environments, raw bytes, the command line.

    python scripts/fuzz.py --cases 300                       # 300 cases of every class
    python scripts/fuzz.py --cases 50 --classes scene,gltf --seed 3 --out fuzz-out
    python scripts/fuzz.py --replay gltf:0:27                # rerun one case, show its traceback
    python scripts/fuzz.py --cases 20 --json                 # the report as JSON

Prints a Markdown table of outcomes per class and the distinct findings, each with a reproducer
(CLASS:SEED:INDEX) and its files saved under OUT/findings/. Exits 1 when any case ended in an
exception, a hang, a garbage frame or a bad message; 0 otherwise. The generators live in
tests/fuzzing.py; tests/test_fuzz.py runs a short seeded pass of each class under pytest.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import fuzzing  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", type=int, default=50, help="cases per class (default 50)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the run; a case is CLASS:SEED:INDEX")
    parser.add_argument("--classes", default=",".join(fuzzing.CLASSES),
                        help=f"comma-separated classes (default all: {','.join(fuzzing.CLASSES)})")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder for findings (default: a new folder under the system temp dir)")
    parser.add_argument("--timeout", type=float, default=fuzzing.CASE_TIMEOUT, help="seconds before a case is a hang")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--replay", metavar="CLASS:SEED:INDEX", help="rerun one case and show what happened")
    parser.add_argument("--verbose", "-v", action="store_true", help="one line per case")
    args = parser.parse_args(argv)

    if args.replay:
        out = args.out or Path(tempfile.mkdtemp(prefix="dermis-fuzz-replay-"))
        case, outcome = fuzzing.replay(args.replay, out, args.timeout)
        print(case.describe())
        print(f"files: {case.workdir}")
        print(f"outcome: {outcome.kind} ({outcome.seconds:.2f} s)")
        if outcome.error_type:
            print(f"type: {outcome.error_type}\nwhere: {outcome.where}\norigin: {outcome.origin}")
        if outcome.detail:
            print(f"detail: {outcome.detail}")
        if outcome.traceback:
            print("\n" + outcome.traceback.rstrip())
        return 1 if outcome.bad else 0

    classes = [c.strip() for c in args.classes.split(",") if c.strip()]
    unknown = [c for c in classes if c not in fuzzing.CLASSES]
    if unknown:
        parser.error(f"unknown class(es) {', '.join(unknown)}; known: {', '.join(fuzzing.CLASSES)}")

    def progress(case, outcome):
        if args.verbose:
            print(f"{case.reproducer:20s} {outcome.kind:11s} {outcome.seconds:6.2f}s {case.label[:70]:70s} "
                  f"{outcome.error_type} {outcome.detail[:100]}", file=sys.stderr, flush=True)

    start = time.perf_counter()
    report = fuzzing.run(classes, args.cases, args.seed, args.out, args.timeout, progress=progress)
    if args.json:
        print(json.dumps(report.to_json(), indent=2))
    else:
        print(report.table())
        print(f"\n{len(report.findings)} distinct finding(s); files under {report.out_dir / 'findings'} "
              f"({time.perf_counter() - start:.0f} s)\n")
        print(report.findings_text())
    return 1 if report.bad else 0


if __name__ == "__main__":
    sys.exit(main())
