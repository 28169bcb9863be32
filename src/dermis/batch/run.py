"""Running a batch: the items not yet done, rendered by a pool of worker processes (or Ray actors),
each row appended to the manifest as it comes, so a stop at any moment leaves it consistent.

Local: ``concurrent.futures.ProcessPoolExecutor`` with spawned workers, each its own EGL context and
one Renderer per scene (items go scene by scene, so a worker reloads nothing between them), its
rasteriser threads set so the workers share the cores (``LP_NUM_THREADS``). A worker that dies takes
its item with it: the pool is rebuilt and the items that were in flight retried, each at most
``MAX_RETRIES`` times. Ray: the same items as tasks on actors that hold the renderers.

Resume: a row of the manifest whose status is ok and whose every output exists with the hash it
recorded is done; the rest is rendered again.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import DermisError
from .job import Item, Job
from .render_item import file_hash, rasteriser_threads

MANIFEST = "manifest.jsonl"
METADATA = "metadata.jsonl"  # in items/: a Hugging Face `datasets` imagefolder's, a row per image
MAX_RETRIES = 2
# items a worker renders before it is replaced by a fresh one, so the workers' memory stays flat however
# long the batch (a GL driver and Python's allocator keep what they took; measured in docs/batch.md)
ITEMS_PER_WORKER = 500


# a row's fields that only the manifest keeps: the camera, the lights, the environment (kept in memory for
# every item they grew a long batch's main process by about 10 MB a thousand items)
MANIFEST_ONLY = ("camera_intrinsics", "camera_world_to_camera", "camera_world_to_camera_opengl", "camera_size",
                 "lights", "environment", "olat")


@dataclass
class BatchResult:
    rows: list = field(default_factory=list)  # this run's rows, in completion order, without MANIFEST_ONLY
    skipped: int = 0  # items a previous run had done
    manifest: Path | None = None

    @property
    def failed(self) -> list:
        return [r for r in self.rows if r["status"] != "ok"]


def done_items(out_dir: Path) -> dict:
    """id -> row of the items a previous run finished whose outputs are still there, unchanged."""
    path = Path(out_dir) / MANIFEST
    done = {}
    if not path.is_file():
        return done
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:  # a line cut by a stop: that item is not done
            continue
        ok = row.get("status") == "ok" and all(
            (Path(out_dir) / rel).is_file() and file_hash(Path(out_dir) / rel) == row["hashes"].get(name)
            for name, rel in row.get("outputs", {}).items())
        if ok:
            done[row["id"]] = row
        else:
            done.pop(row.get("id"), None)
    return done


# --- the worker processes ---------------------------------------------------------------------------------
_WORKER = None


def _init_worker(job: Job, out_dir: str, threads: int) -> None:
    os.environ["LP_NUM_THREADS"] = str(threads)  # before the worker's GL context exists
    global _WORKER
    from ..native_output import quiet_native_output
    from .render_item import ItemRenderer

    quiet_native_output().__enter__()  # the driver's own lines stay off the terminal, for the worker's life
    _WORKER = ItemRenderer(job, Path(out_dir), f"local-{os.getpid()}")


# Fault injection for the retry test: the worker that first meets this item id exits at once, as a
# crash in the driver would take it (once per batch folder: a marker file records it).
FAULT_ENV = "DERMIS_BATCH_FAULT"


def _render_in_worker(item: Item) -> dict:
    if os.environ.get(FAULT_ENV) == item.id:
        marker = _WORKER.out_dir / f".fault-{item.id}"
        if not marker.exists():
            marker.write_text("killed once\n")
            os._exit(3)
    return _WORKER.render(item)


def _append(manifest, row: dict) -> None:
    manifest.write(json.dumps(row, sort_keys=True) + "\n")
    manifest.flush()


def parse_shard(text: str) -> tuple[int, int]:
    """``I/N`` (I from 0 to N - 1) as (I, N)."""
    try:
        index, count = (int(v) for v in str(text).split("/"))
    except ValueError:
        raise DermisError(f"--shard {text}: write it as I/N, for example 0/8 (I from 0 to N - 1)") from None
    if not (count >= 1 and 0 <= index < count):
        raise DermisError(f"--shard {text}: I must be 0 to N - 1 and N at least 1")
    return index, count


def in_shard(item: Item, shard: tuple[int, int] | None) -> bool:
    """Whether ``item`` belongs to shard (I, N): by its id, so the N shards are disjoint, together the whole
    job, and the same on every machine whatever the item order."""
    return shard is None or int(item.id, 16) % shard[1] == shard[0]


def run(job: Job, out_dir, *, workers: int = 1, ray_address: str | None = None, use_ray: bool = False,
        progress=None, shard: tuple[int, int] | None = None, items_per_worker: int = ITEMS_PER_WORKER) -> BatchResult:
    """Render every item of ``job`` (of ``shard`` (I, N) alone, when given) not done yet into ``out_dir``;
    ``progress(done, total, failed)`` is called once before (with the items done by earlier runs) and as
    items finish. Returns this run's rows (the manifest holds every run's)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    items = [item for item in job.items() if in_shard(item, shard)]
    done = done_items(out_dir)
    todo = [item for item in items if item.id not in done]
    result = BatchResult(skipped=len(items) - len(todo), manifest=out_dir / MANIFEST)
    if progress is not None:
        progress(result.skipped, len(items), 0)
    if not todo:
        write_indexes(out_dir, job)
        return result
    with open(out_dir / MANIFEST, "a") as manifest:
        def finish(row):
            _append(manifest, row)
            result.rows.append({k: v for k, v in row.items() if k not in MANIFEST_ONLY})
            if progress is not None:
                progress(len(result.rows) + result.skipped, len(items), len(result.failed))

        if use_ray:
            from .ray_executor import run_on_ray

            run_on_ray(job, out_dir, todo, workers, ray_address, finish)
        else:
            _run_local(job, out_dir, todo, max(1, int(workers)), finish, items_per_worker)
    write_indexes(out_dir, job)
    return result


def _run_local(job: Job, out_dir: Path, todo: list, workers: int, finish, items_per_worker: int) -> None:
    import multiprocessing

    threads = rasteriser_threads(workers)
    retries = {item.id: 0 for item in todo}
    queue = list(todo)
    barren = 0  # pools in a row that broke before finishing any item
    while queue:
        finished_here = 0
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_init_worker, initargs=(job, str(out_dir), threads),
                                   max_tasks_per_child=items_per_worker)
        pending = {}
        try:
            # keep each worker two items ahead; items stay in scene order, so a worker's next item is
            # mostly of the scene it has loaded
            while queue or pending:
                while queue and len(pending) < 2 * workers:
                    item = queue.pop(0)
                    pending[pool.submit(_render_in_worker, item)] = item
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    item = pending.pop(future)
                    try:
                        row = future.result()
                    except BrokenProcessPool:
                        pending[future] = item  # lost with its worker: it goes round again below
                        raise
                    finish(row)
                    finished_here += 1
        except BrokenProcessPool:
            # a worker died (a crash in the driver, out of memory): its items go round again. Pools that
            # die before finishing anything, twice running, are workers that cannot start at all
            barren = 0 if finished_here else barren + 1
            if barren >= 2:
                raise DermisError("the batch's worker processes die as they start; run it from a script "
                                  "file (spawned workers import the caller's main module: not standard input), "
                                  "or see the workers' own errors with --workers 1 and DERMIS_NATIVE_STDERR=1") from None
            lost = list(pending.values())
            for item in lost:
                retries[item.id] += 1
            for item in lost:
                if retries[item.id] > MAX_RETRIES:
                    finish(_failed_row(item, f"its worker died {retries[item.id]} times rendering it"))
                else:
                    queue.insert(0, item)
        except KeyboardInterrupt:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _failed_row(item: Item, error: str) -> dict:
    return {"id": item.id, "index": item.index, "scene": item.scene, "settings": dict(item.settings),
            "worker": None, "status": "failed", "error": error, "outputs": {}, "hashes": {}, "ms": None}


def manifest_rows(out_dir) -> list:
    """The manifest's rows, the last one of each item (a rerun appends)."""
    path = Path(out_dir) / MANIFEST
    rows = {}
    for line in path.read_text().splitlines() if path.is_file() else []:
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        rows[row["id"]] = row
    return sorted(rows.values(), key=lambda r: r["index"])


def write_indexes(out_dir, job: Job) -> None:
    """What reads a finished batch besides the manifest: manifest.parquet, items/metadata.jsonl (a Hugging
    Face imagefolder) and, where the job asks for face-parsing labels, labels.json."""
    write_parquet(out_dir)
    write_imagefolder_metadata(out_dir)
    if "segmentation" in job.data:
        from ..scene.face_labels import LABELS

        from ..images import atomic_path

        with atomic_path(Path(out_dir) / "labels.json") as tmp:
            Path(tmp).write_text(json.dumps({"labels": [{"id": i, "name": n} for i, n in enumerate(LABELS)]},
                                            indent=1) + "\n")


def write_imagefolder_metadata(out_dir) -> Path | None:
    """items/metadata.jsonl: one row per finished image, ``file_name`` (relative to items/) first, then the
    manifest's fields (`datasets.load_dataset("imagefolder", data_dir=DIR + "/items")` reads it)."""
    rows = [r for r in manifest_rows(out_dir) if r["status"] == "ok"]
    if not rows:
        return None
    path = Path(out_dir) / "items" / METADATA
    lines = []
    for r in rows:
        extra = {k: v for k, v in r.items() if k not in ("outputs", "hashes")}
        files = {f"{name}_file": Path(rel).name for name, rel in r["outputs"].items() if name != "final"}
        lines.append(json.dumps({"file_name": Path(r["outputs"]["final"]).name, **files, **extra}, sort_keys=False))
    from ..images import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text("\n".join(lines) + "\n")
    return path


def write_parquet(out_dir) -> Path | None:
    """manifest.parquet beside the JSON lines, one row per item, the settings flattened into columns
    (pandas and Ray Data read it); nothing where pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    rows = manifest_rows(out_dir)
    if not rows:
        return None
    flat = []
    for r in rows:
        flat.append({"id": r["id"], "index": r["index"], "scene": r["scene"], "status": r["status"],
                     "error": r["error"], "worker": r["worker"], "ms": r["ms"],
                     **{f"setting.{k}": json.dumps(v) if isinstance(v, (list, tuple)) else v
                        for k, v in r["settings"].items()},
                     **{f"output.{k}": v for k, v in r["outputs"].items()},
                     **{f"hash.{k}": v for k, v in r["hashes"].items()}})
    path = Path(out_dir) / "manifest.parquet"
    from ..images import atomic_path

    with atomic_path(path) as tmp:
        pq.write_table(pa.Table.from_pylist(flat), str(tmp))
    return path


def check_workers(workers: int) -> int:
    if not (isinstance(workers, int) and 1 <= workers <= 256):
        raise DermisError(f"--workers {workers}: give 1 to 256 worker processes")
    return workers
