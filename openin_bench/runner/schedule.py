"""Which job goes to which worker, and the loop that keeps every worker busy.

A worker keeps to one scene while it has jobs (its env has that scene built); an idle worker
moves to the scene with the most jobs left per worker already on it. Each job is submitted
once and answered once per slot (a retry inside Ray is still one answer), and the store keeps
one final line per job id, so nothing is counted twice.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Sequence
from typing import Protocol

from .jobs import Job


class Pool(Protocol):
    """An executor: ``size`` worker slots that each run one job at a time."""

    size: int

    def submit(self, slot: int, job: Job) -> None: ...

    def wait(self) -> tuple[int, dict]:
        """Block until some slot finishes; its result dict carries ``job_id``."""
        ...

    def abort(self) -> None:
        """Stop every worker now, jobs in flight lost (Ctrl-C)."""
        ...

    def close(self) -> None: ...


class SceneScheduler:
    def __init__(self, jobs: Sequence[Job]):
        self.queues: dict[str, deque[Job]] = {}
        for job in jobs:
            self.queues.setdefault(job.episode.scene_id, deque()).append(job)
        self.scene_of: dict[int, str] = {}

    def next_for(self, slot: int) -> Job | None:
        scene = self.scene_of.get(slot)
        if not (scene and self.queues.get(scene)):
            scene = self._busiest_scene(slot)
            if scene is None:
                return None
            self.scene_of[slot] = scene
        return self.queues[scene].popleft()

    def _busiest_scene(self, slot: int) -> str | None:
        on = {s: sum(1 for w, sc in self.scene_of.items() if sc == s and w != slot) for s in self.queues}
        left = [(len(q) / (on[s] + 1), s) for s, q in self.queues.items() if q]
        return min(left, key=lambda t: (-t[0], t[1]))[1] if left else None


def execute(jobs: Sequence[Job], pool: Pool) -> Iterator[tuple[Job, dict]]:
    """Run every job on ``pool``; yield (job, result) as results arrive."""
    scheduler = SceneScheduler(jobs)
    running: dict[int, Job] = {}

    def feed(slot: int) -> None:
        job = scheduler.next_for(slot)
        if job is not None:
            running[slot] = job
            pool.submit(slot, job)

    for slot in range(pool.size):
        feed(slot)
    while running:
        slot, result = pool.wait()
        job = running.pop(slot)
        feed(slot)
        yield job, result
