"""The batch on Ray: the same items as on the local pool, as tasks on actors that each hold an
ItemRenderer (a GL context and a Renderer per scene), so nothing is reloaded between items.

``ray.init(address=...)``: None starts a local Ray on this machine, ``"auto"`` joins a running
cluster, ``"ray://host:10001"`` a remote one. An actor asks for a GPU where the cluster has them.
Ray is optional: ``pip install "dermis[ray]"``.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import DermisError

INSTALL_HINT = 'pip install "dermis[ray]"'


def require_ray():
    try:
        import ray
    except ImportError:
        raise DermisError(f"--ray needs Ray, which is not installed: {INSTALL_HINT}") from None
    return ray


def run_on_ray(job, out_dir: Path, todo: list, workers: int, address: str | None, finish) -> None:
    ray = require_ray()
    if not ray.is_initialized():
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
        except Exception as exc:  # ConnectionError and Ray's own: one line, naming the address
            raise DermisError(f"--ray-address {address or '(local)'}: Ray could not start or connect ({exc})") from None
    gpus = 1 if ray.cluster_resources().get("GPU", 0) >= workers else 0
    from .render_item import rasteriser_threads

    threads = rasteriser_threads(workers)

    @ray.remote(num_cpus=1, num_gpus=gpus, max_restarts=2, max_task_retries=2)
    class Worker:
        def __init__(self, job, out_dir):
            import os

            os.environ["LP_NUM_THREADS"] = str(threads)
            from ..native_output import quiet_native_output
            from .render_item import ItemRenderer

            quiet_native_output().__enter__()
            self.renderer = ItemRenderer(job, Path(out_dir), f"ray-{ray.get_runtime_context().get_actor_id()[:8]}")

        def render(self, item):
            return self.renderer.render(item)

    actors = [Worker.remote(job, str(out_dir)) for _ in range(max(1, workers))]
    # items in scene order, each actor fed the next as it finishes: its scenes stay loaded
    pending, queue = {}, list(todo)
    for actor in actors:
        if queue:
            pending[actor.render.remote(queue.pop(0))] = actor
    while pending:
        (ready,), _ = ray.wait(list(pending), num_returns=1)
        actor = pending.pop(ready)
        finish(ray.get(ready))
        if queue:
            pending[actor.render.remote(queue.pop(0))] = actor
    for actor in actors:
        ray.kill(actor)
