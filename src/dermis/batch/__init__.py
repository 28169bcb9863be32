"""Batches: parameter sweeps and relighting datasets from one job file, on a local pool of worker
processes or on Ray (``dermis batch``; docs/batch.md)."""

from .job import Item, Job, parse_job, read_job
from .run import BatchResult, manifest_rows, run

__all__ = ["Item", "Job", "parse_job", "read_job", "run", "manifest_rows", "BatchResult"]
