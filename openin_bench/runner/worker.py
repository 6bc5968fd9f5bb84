"""One worker: a lazily built env for one suite, reused across jobs; runs a job to a result dict.

The result never raises: an exception becomes ``status: "error"`` with its traceback.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from dataclasses import replace

from ..codec import encode
from .jobs import Job

THREAD_LIMITS = {"LP_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def limit_threads() -> None:
    """One llvmpipe / OpenMP / BLAS thread per worker; call before the env (and torch) is imported."""
    os.environ.update(THREAD_LIMITS)


def error_result(job: Job, message: str) -> dict:
    return {
        "job_id": job.id,
        "status": "error",
        "error": message,
        "privileged": None,
        "timing": {"started": time.time(), "wall_s": 0.0},
        "worker": _worker_name(),
    }


class Worker:
    def __init__(self, suite_ref: str):
        self.suite_ref = suite_ref
        self._env = None
        self._sealed: dict[str, object] = {}  # agent hash -> its SealedProcess

    @property
    def env(self):
        if self._env is None:
            from ..env.rollout import make_env
            from ..env.suite import load_suite

            self._env = make_env(load_suite(self.suite_ref))
        return self._env

    def run(self, job: Job) -> dict:
        started, t0 = time.time(), time.perf_counter()
        out: dict = {"job_id": job.id, "privileged": None}
        before = None
        try:
            before = replace(self.env.unwrapped.times)
            from ..env.rollout import run_episode

            agent = self._sealed_agent(job) if job.sealed and not job.agent.privileged else job.agent.build()
            out["privileged"] = bool(getattr(agent, "privileged", False))
            pictures = None
            if job.pictures and callable(getattr(agent, "state_picture", None)):
                from .pictures import GoalPictures

                pictures = GoalPictures(agent)
            out["record"] = encode(run_episode(self.env, agent, job.episode, job.seed, on_step=pictures))
            out["status"] = "ok"
            if pictures is not None and pictures.pngs:
                out["pictures"] = pictures.pngs  # written by the parent (run.py), never into the line
            if pictures is not None and pictures.error:
                out["picture_error"] = pictures.error
            if hasattr(agent, "ipc_s"):
                out["sealed"] = {"steps": agent.steps, "ipc_s": round(agent.ipc_s, 4)}
        except Exception:
            out["status"] = "error"
            out["error"] = traceback.format_exc()
        out["timing"] = {"started": started, "wall_s": round(time.perf_counter() - t0, 4)}
        if before is not None:  # where the job's time went (``run.FloorTally``)
            out["timing"]["parts"] = _parts(before, self.env.unwrapped.times)
        if out["status"] == "ok":  # the render floor's frame time in this job's home (run.py)
            from ..env.bench import bare_frame_s

            out["bare_frame_s"] = bare_frame_s(self.env.unwrapped)
        out["worker"] = _worker_name()
        return out

    def _sealed_agent(self, job: Job):
        from .sealed import SealedAgent, SealedProcess

        if job.agent.hash not in self._sealed:
            self._sealed[job.agent.hash] = SealedProcess(job.agent)
        return SealedAgent(self._sealed[job.agent.hash])

    def close(self) -> None:
        for process in self._sealed.values():
            process.close()
        self._sealed.clear()
        if self._env is not None:
            self._env.close()
            self._env = None


# a job's ``timing.parts``: seconds of its steps, their rendering and detection, and its ``act`` calls,
# each the env's ``StepTimes`` field named here
PARTS = {"step_s": "total_s", "render_s": "render_s", "detect_s": "detect_s", "act_s": "act_s"}


def _parts(before, after) -> dict[str, float]:
    """A job's ``PARTS``: the env's ``StepTimes`` after the job less before it."""
    return {key: round(getattr(after, name) - getattr(before, name), 4) for key, name in PARTS.items()}


def split_seconds(parts: dict[str, float]) -> dict[str, float]:
    """``PARTS`` seconds (one job's or summed) as rendering, detection, the env's bookkeeping (the rest
    of the steps) and ``act()``: the split ``run suite`` and ``project`` print."""
    return {
        "rendering": parts["render_s"],
        "detection": parts["detect_s"],
        "bookkeeping": parts["step_s"] - parts["render_s"] - parts["detect_s"],
        "act()": parts["act_s"],
    }


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"
