"""Ray executor: long-lived actors, each holding a ``Worker`` (env and model caches) for the run.

Ray is an optional extra (``pip install openin-bench[ray]``), imported only here. A lost actor
has its job recorded as an error and is replaced (no silent re-execution); each job is one task
and the store keeps one final line per job id, so nothing is counted twice.

``ray.init`` installs its own SIGTERM handler (``sys.exit(15)``), which would replace the run's
(``runner.stop``: one line, exit 143, Ray's processes shut down); the pool starts Ray inside
``handlers_kept``. A signal that lands while ``ray.init`` runs still meets Ray's handler.
"""

from __future__ import annotations

from .jobs import Job
from .stop import handlers_kept
from .store import ResultsError
from .worker import Worker, error_result, limit_threads


def import_ray():
    try:
        import ray
    except ImportError:
        raise ResultsError("the ray executor needs ray: pip install 'openin-bench[ray]'") from None
    return ray


class RayWorker:
    """The actor body: thread limits first, then a ``Worker``."""

    def __init__(self, suite_ref: str):
        limit_threads()
        self.worker = Worker(suite_ref)

    def run(self, job: Job) -> dict:
        return self.worker.run(job)

    def close(self) -> None:
        self.worker.close()


class RayPool:
    def __init__(self, size: int | None, suite_ref: str, address: str | None):
        ray = self.ray = import_ray()
        self.owns_ray = not ray.is_initialized()
        if self.owns_ray:
            with handlers_kept():
                ray.init(
                    address=address,
                    num_cpus=size if address is None else None,
                    include_dashboard=False,
                    log_to_driver=False,
                )
        self.size = size or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.suite_ref = suite_ref
        self.actor_cls = ray.remote(num_cpus=1)(RayWorker)
        self.actors = [self.actor_cls.remote(suite_ref) for _ in range(self.size)]
        self.running: dict = {}  # ObjectRef -> (slot, job)

    def submit(self, slot: int, job: Job) -> None:
        self.running[self.actors[slot].run.remote(job)] = (slot, job)

    def wait(self) -> tuple[int, dict]:
        (ref,), _ = self.ray.wait(list(self.running), num_returns=1)
        slot, job = self.running.pop(ref)
        try:
            return slot, self.ray.get(ref)
        except self.ray.exceptions.RayError as e:
            self.ray.kill(self.actors[slot])
            self.actors[slot] = self.actor_cls.remote(self.suite_ref)
            return slot, error_result(job, f"ray worker lost: {type(e).__name__}: {e}")

    def abort(self) -> None:
        """Stop every actor now (Ctrl-C): jobs in flight are lost, finished ones are in the store."""
        for actor in self.actors:
            self.ray.kill(actor)
        self.actors = []

    def close(self) -> None:
        try:
            self.ray.get([a.close.remote() for a in self.actors], timeout=60)
        except self.ray.exceptions.RayError:
            pass
        for actor in self.actors:
            self.ray.kill(actor)
        if self.owns_ray:
            self.ray.shutdown()
