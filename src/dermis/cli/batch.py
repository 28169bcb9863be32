"""``dermis batch``: a job file's sweep rendered on a local pool or a Ray cluster. Registered by cli.py."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import err, fail, out
from ..errors import DermisError


def batch(
    job_path: Annotated[Path, typer.Argument(metavar="JOB", help="the job file (TOML; docs/batch.md)")],
    out_dir: Annotated[Path, typer.Option("--out-dir", "-o", help="where the images and the manifest go")] = Path("batch"),
    workers: Annotated[int, typer.Option("--workers", help="worker processes (or Ray actors)")] = 1,
    use_ray: Annotated[bool, typer.Option("--ray", help="run on Ray instead of the local pool")] = False,
    ray_address: Annotated[Optional[str], typer.Option("--ray-address", help="with --ray: auto (a running cluster), ray://HOST:PORT, or none for a local Ray")] = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="print how many items and the first few; render nothing")] = False,
    shard: Annotated[Optional[str], typer.Option("--shard", help="I/N: render the I-th of N disjoint parts of the job (by item id; a Slurm array, many machines)")] = None,
):
    """Render every item of a sweep (scenes x parameters, lights, looks, views, environments) with a
    manifest of what each was: resumable, failures recorded and skipped, the same job gives the same images."""
    from .. import batch as batch_api
    from ..batch.run import check_workers, in_shard, parse_shard

    try:
        job = batch_api.read_job(job_path)
        check_workers(workers)
        part = parse_shard(shard) if shard is not None else None
        items = [item for item in job.items() if in_shard(item, part)]
        if dry_run:
            out.print(f"{job_path}: {len(items)} items ({len(job.scenes)} scene(s) x "
                      f"{len(items) // max(len(job.scenes), 1)} settings, {job.mode}), {job.size[0]}x{job.size[1]} {job.format}")
            for item in items[:8]:
                out.print(f"  {item.id}  {Path(item.scene).name}  " +
                          ", ".join(f"{k}={v}" for k, v in item.settings), soft_wrap=True, markup=False)
            return
        if ray_address is not None and not use_ray:
            raise DermisError("--ray-address goes with --ray")
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                      TextColumn("{task.fields[rate]} items/s, {task.fields[failed]} failed"), TimeRemainingColumn(),
                      console=err, transient=False) as bar:
            task = bar.add_task("batch", total=len(items), rate="-", failed=0)
            start, first = time.perf_counter(), []  # run() reports what was done before it first

            def progress(done, total, failed):
                if not first:
                    first.append(done)
                rate = (done - first[0]) / max(time.perf_counter() - start, 1e-6)
                bar.update(task, completed=done, rate=f"{rate:.2f}", failed=failed)

            result = batch_api.run(job, out_dir, workers=workers, use_ray=use_ray, ray_address=ray_address,
                                   progress=progress, shard=part)
    except DermisError as exc:
        raise fail(str(exc)) from None
    failed = result.failed
    out.print(f"{len(result.rows) - len(failed)} rendered, {len(failed)} failed, {result.skipped} done before; "
              f"manifest {result.manifest}", soft_wrap=True)
    for row in failed[:10]:
        err.print(f"failed {row['id']}: {row['error']}", soft_wrap=True, markup=False)
    if failed:
        raise typer.Exit(1)
