"""Local executor: ``size`` worker processes (spawn), each with one ``Worker`` and one job at a time.

A worker whose process dies (a crash in native code) has its job recorded as an error and is
replaced. A worker ends within moments of its parent's death (SIGKILL included), mid-job too
(``orphans.exit_with_parent``). Workers start with SIGINT ignored (inherited, so also by the
sealed agents' processes they start): Ctrl-C reaches the parent alone, which ``abort``s them.
"""

from __future__ import annotations

import multiprocessing as mp
import queue
import signal
import threading
from contextlib import contextmanager

from .jobs import Job
from .worker import error_result

POLL_S = 1.0
_ctx = mp.get_context("spawn")


def _worker_main(suite_ref: str, inbox, outbox) -> None:
    from .orphans import exit_with_parent
    from .worker import Worker, limit_threads

    exit_with_parent()
    limit_threads()
    worker = Worker(suite_ref)
    try:
        for job in iter(inbox.get, None):
            outbox.put(worker.run(job))
    finally:
        worker.close()


class LocalPool:
    def __init__(self, size: int, suite_ref: str):
        self.size = size
        self.suite_ref = suite_ref
        self.results = _ctx.Queue()
        self.procs = [self._start() for _ in range(size)]
        self.running: dict[int, Job] = {}

    def _start(self):
        inbox = _ctx.Queue()
        # not daemonic: a worker may start a sealed agent's process; it exits when the parent goes
        proc = _ctx.Process(target=_worker_main, args=(self.suite_ref, inbox, self.results), daemon=False)
        with _sigint_ignored():
            proc.start()
        return proc, inbox

    def submit(self, slot: int, job: Job) -> None:
        self.running[slot] = job
        self.procs[slot][1].put(job)

    def wait(self) -> tuple[int, dict]:
        while True:
            try:
                result = self.results.get(timeout=POLL_S)
            except queue.Empty:
                dead = next((s for s in self.running if not self.procs[s][0].is_alive()), None)
                if dead is None:
                    continue
                code = self.procs[dead][0].exitcode
                self.procs[dead] = self._start()
                return dead, error_result(self.running.pop(dead), f"worker process died (exit code {code})")
            slot = next((s for s, j in self.running.items() if j.id == result["job_id"]), None)
            if slot is not None:
                del self.running[slot]
                return slot, result

    def abort(self) -> None:
        """Stop every worker now (Ctrl-C): jobs in flight are lost, finished ones are in the store."""
        for proc, _ in self.procs:
            proc.terminate()
        for proc, _ in self.procs:
            proc.join()

    def close(self) -> None:
        for proc, inbox in self.procs:
            if proc.is_alive():
                inbox.put(None)
        for proc, _ in self.procs:
            proc.join(timeout=30)
            if proc.is_alive():
                proc.terminate()
                proc.join()


@contextmanager
def _sigint_ignored():
    """SIGINT ignored while a child starts, so the child inherits the disposition (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
