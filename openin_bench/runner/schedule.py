"""Which job goes to which worker, and the loop that keeps every worker busy.

A worker keeps to one scene while it has jobs (its env has that scene built); an idle worker
moves to the scene with the most expected seconds left per worker already on it. Inside a scene
the longest job goes first, as far as the run has seen: an agent not yet finished once is taken
before any the run has timed, then agents by their mean wall time so far. So a run ends on its
shortest jobs and the last worker waits for little (longest-processing-time-first, with the
times learnt as results arrive). Order never moves a record: a job's seed is its own.
Each job is submitted once and answered once per slot (a retry inside Ray is still one
answer), and the store keeps one final line per job id, so nothing is counted twice.
"""

from __future__ import annotations

from collections import Counter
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
    """Hands out a run's jobs one at a time per worker slot (the rules in the module docstring)."""

    def __init__(self, jobs: Sequence[Job]):
        self.queues: dict[str, list[Job]] = {}
        self._left: dict[str, Counter[str]] = {}  # scene -> agent hash -> its jobs queued there
        for job in jobs:
            self.queues.setdefault(job.episode.scene_id, []).append(job)
            self._left.setdefault(job.episode.scene_id, Counter())[job.agent.hash] += 1
        self.scene_of: dict[int, str] = {}
        self._walls: dict[str, list[float]] = {}  # agent hash -> [seconds, jobs] finished so far

    def learn(self, job: Job, wall_s: float) -> None:
        """A finished job's wall time, for the expected times of its agent's jobs still queued."""
        total = self._walls.setdefault(job.agent.hash, [0.0, 0])
        total[0] += wall_s
        total[1] += 1

    def expected_s(self, agent_hash: str) -> float:
        """The expected wall seconds of an agent's job: the agent's mean so far; for an agent not timed
        yet, the largest mean of those timed (1 s before any job is timed)."""
        seconds, n = self._walls.get(agent_hash, (0.0, 0))
        if n:
            return seconds / n
        return max((s / k for s, k in self._walls.values()), default=1.0)

    def next_for(self, slot: int) -> Job | None:
        scene = self.scene_of.get(slot)
        if not (scene and self.queues.get(scene)):
            scene = self._busiest_scene(slot)
            if scene is None:
                return None
            self.scene_of[slot] = scene
        queue = self.queues[scene]
        pick = next((i for i, j in enumerate(queue) if j.agent.hash not in self._walls), None)  # untimed first
        if pick is None:  # the longest expected, the first queued among equals
            pick = max(range(len(queue)), key=lambda i: (self.expected_s(queue[i].agent.hash), -i))
        job = queue.pop(pick)
        self._left[scene][job.agent.hash] -= 1
        return job

    def _busiest_scene(self, slot: int) -> str | None:
        on = Counter(sc for w, sc in self.scene_of.items() if w != slot)
        left = [
            (sum(n * self.expected_s(a) for a, n in self._left[s].items()) / (on[s] + 1), s)
            for s, q in self.queues.items()
            if q
        ]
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
        if result["status"] == "ok":
            scheduler.learn(job, result["timing"]["wall_s"])
        feed(slot)
        yield job, result


class ClockPool:
    """A pool on a virtual clock, no processes: a job takes ``seconds(job)``; ``wait`` answers the slot
    that finishes first (the lower slot on a tie). ``now``: the clock, at the end the run's wall time."""

    def __init__(self, size: int, seconds):
        self.size, self.seconds, self.now = size, seconds, 0.0
        self._busy: dict[int, tuple[float, str, float]] = {}  # slot -> (done at, job id, wall seconds)

    def submit(self, slot: int, job: Job) -> None:
        wall = float(self.seconds(job))
        self._busy[slot] = (self.now + wall, job.id, wall)

    def wait(self) -> tuple[int, dict]:
        slot = min(self._busy, key=lambda s: (self._busy[s][0], s))
        self.now, jid, wall = self._busy.pop(slot)
        return slot, {"job_id": jid, "status": "ok", "timing": {"wall_s": wall}}

    def abort(self) -> None:
        self._busy.clear()

    def close(self) -> None:
        pass


def simulated_wall_s(jobs: Sequence[Job], workers: int, seconds) -> float:
    """The wall time of ``execute`` on ``workers`` slots if each job took ``seconds(job)``: the
    scheduler's own choices, learnt times included; no start-up or set-up beyond the jobs'."""
    pool = ClockPool(workers, seconds)
    for _ in execute(jobs, pool):
        pass
    return pool.now
