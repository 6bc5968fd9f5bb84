"""``openin-bench project RUN``: what the whole suite would cost and how tight it would rank, from a part.

A run over a part of a suite (``--shard`` / ``--limit``) measures each job's wall time
(``timing.wall_s``, the worker's clock around the job: reset, survey, agent set-up, every step).
Per agent, the whole suite's job time is the measured mean times the suite's episodes; on W
workers the wall time is at least ``max(total / W, longest job)`` (the list-scheduling bound, to
which greedy scheduling of many short jobs comes close). Worker start-up (about 5 s: SAPIEN's
first frame and the models) and the per-home set-up a worker repeats for every home it touches
are inside the measured jobs at the part's rate of repeats; with many more workers than homes
per worker the set-up repeats more often, so the 64-worker figure is a lower bound.

The intervals: the leaderboard's are a bootstrap over sequences, whose width shrinks as
1/sqrt(sequences); the projected width is the part's width times sqrt(part / whole).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..env.episodes import load_episodes
from ..env.suite import load_suite
from .store import ResultsError, ResultStore


def project(run_dir: Path, leaderboard: list[dict], workers: tuple[int, ...] = (1, 8, 64)) -> dict:
    """Per agent: jobs measured, mean and longest job seconds, the whole suite's job hours and the
    projected SR / SPL interval widths (from the run's ``leaderboard`` rows); overall: projected
    wall hours per worker count, and ``whole``: nothing left to project (every job measured)."""
    store = ResultStore(run_dir)
    config = store.read_config()
    if config is None:
        raise ResultsError(f"{run_dir}: no config.json: not a run directory")
    suite = load_suite(config["suite"]["name"])
    whole = len(load_episodes(suite))
    timings: dict[str, list[float]] = {}
    for line in store.view().values():
        if line["status"] == "ok":
            timings.setdefault(line["agent_label"], []).append(float(line["timing"]["wall_s"]))
    if not timings:
        raise ResultsError(f"{run_dir}: no finished job to measure")
    rows = {r["agent"]: r for r in leaderboard}
    agents = []
    for agent, seconds in sorted(timings.items()):
        shrink = math.sqrt(len(seconds) / whole)  # jobs are sequences: one per episode and agent
        row = rows.get(agent, {})
        widths = {m: row.get(f"{m}_hi", math.nan) - row.get(f"{m}_lo", math.nan) for m in ("SR", "SPL")}
        agents.append(
            {
                "agent": agent,
                "jobs": len(seconds),
                "mean_job_s": sum(seconds) / len(seconds),
                "longest_job_s": max(seconds),
                "suite_job_h": sum(seconds) / len(seconds) * whole / 3600,
                **{f"{m}_width": w for m, w in widths.items()},
                **{f"{m}_width_whole": w * shrink for m, w in widths.items()},
            }
        )
    total_h = sum(a["suite_job_h"] for a in agents)
    longest_h = max(a["longest_job_s"] for a in agents) / 3600
    return {
        "suite": suite.name,
        "episodes": whole,
        "whole": min(a["jobs"] for a in agents) >= whole,  # every agent measured on every episode
        "agents": agents,
        "wall_h": {w: max(total_h / w, longest_h) for w in workers},
    }
