"""``openin-bench project RUN``: what the whole suite would cost and how tight it would rank, from a part.

A run over a part of a suite (``--shard`` / ``--limit``) measures each job's wall time
(``timing.wall_s``, the worker's clock around the job: reset, survey, agent set-up, every step).
Per agent, the whole suite's job time is the measured mean times the suite's episodes. The wall
time on W workers is ``run suite``'s own scheduler (``schedule.simulated_wall_s``) run on a
virtual clock over every job of the suite, each taking its measured time (its agent's mean where
the part did not run it): the homes' affinity and the tail of the last jobs included. Beside it the
bound ``max(total / W, longest job)`` that no schedule beats; a long gap between them means a few
jobs far longer than their agent's mean (on a shared host: minutes of contention), which ordering
by the mean cannot place early. Worker start-up (about 5 s: SAPIEN's first frame and the
models) and the per-home set-up a worker repeats for every home it touches are inside the measured
jobs at the part's rate of repeats; with many more workers than homes per worker the set-up
repeats more often, so the 64-worker figure is a lower bound.

The intervals: the leaderboard's are a bootstrap over sequences, whose width shrinks as
1/sqrt(sequences); the projected width is the part's width times sqrt(part / whole). Against
another suite's leaderboard (``widths_against``), the same law says how many sequences each
agent would need for its widths to come down to a fraction of that suite's (issue 10 asks a
large suite for a third of paper-v0's).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..agents.registry import AgentConfig
from ..env.episodes import load_episodes
from ..env.suite import load_suite
from .jobs import make_jobs
from .schedule import simulated_wall_s
from .store import ResultsError, ResultStore
from .worker import PARTS, split_seconds

METRICS = ("SR", "SPL")
TARGET_FRACTION = 1 / 3  # of the other suite's widths: issue 10's target for a large suite against paper-v0


def project(run_dir: Path, leaderboard: list[dict], workers: tuple[int, ...] = (1, 8, 64)) -> dict:
    """Per agent: jobs measured, mean and longest job seconds, the whole suite's job hours, the
    projected SR / SPL interval widths (from the run's ``leaderboard`` rows) and ``ms_per_step``
    (``_ms_per_step``); overall: per worker count the projected wall hours (``wall_h``, the scheduler
    simulated) and their lower bound (``bound_h``), and ``whole``: nothing left to project (every job
    measured)."""
    store = ResultStore(run_dir)
    config = store.read_config()
    if config is None:
        raise ResultsError(f"{run_dir}: no config.json: not a run directory")
    suite = load_suite(config["suite"]["name"])
    episodes = load_episodes(suite)
    whole = len(episodes)
    measured: dict[tuple[str, str], float] = {}  # (agent label, episode id) -> the job's wall seconds
    configs: dict[str, AgentConfig] = {}
    steps: dict[str, list[tuple[int, dict]]] = {}  # per agent: (steps, timing.parts) of the jobs that have parts
    for line in store.view().values():
        if line["status"] == "ok":
            measured[line["agent_label"], line["episode_id"]] = float(line["timing"]["wall_s"])
            configs[line["agent_label"]] = AgentConfig(line["agent_label"], line["agent_name"], line["agent_params"])
            if "parts" in line["timing"]:
                n = sum(g["steps"] for g in line["record"]["goals"])
                steps.setdefault(line["agent_label"], []).append((n, line["timing"]["parts"]))
    if not measured:
        raise ResultsError(f"{run_dir}: no finished job to measure")
    timings: dict[str, list[float]] = {}  # agent label -> its jobs' wall seconds
    for (agent, _), wall_s in measured.items():
        timings.setdefault(agent, []).append(wall_s)
    rows = {r["agent"]: r for r in leaderboard}
    agents = []
    for agent, seconds in sorted(timings.items()):
        shrink = math.sqrt(len(seconds) / whole)  # jobs are sequences: one per episode and agent
        row = rows.get(agent, {})
        widths = {m: _width(row, m) for m in METRICS}
        agents.append(
            {
                "agent": agent,
                "jobs": len(seconds),
                "mean_job_s": sum(seconds) / len(seconds),
                "longest_job_s": max(seconds),
                "suite_job_h": sum(seconds) / len(seconds) * whole / 3600,
                **{f"{m}_width": w for m, w in widths.items()},
                **{f"{m}_width_whole": w * shrink for m, w in widths.items()},
                "ms_per_step": _ms_per_step(steps.get(agent, [])),
            }
        )
    total_h = sum(a["suite_job_h"] for a in agents)
    longest_h = max(a["longest_job_s"] for a in agents) / 3600
    mean_s = {a["agent"]: a["mean_job_s"] for a in agents}
    jobs = make_jobs(suite.name, suite.version, episodes, list(configs.values()), int(config.get("seed", 0)))

    def seconds(job) -> float:
        return measured.get((job.agent.label, job.episode.id), mean_s[job.agent.label])

    return {
        "suite": suite.name,
        "episodes": whole,
        "whole": min(a["jobs"] for a in agents) >= whole,  # every agent measured on every episode
        "agents": agents,
        "wall_h": {w: simulated_wall_s(jobs, w, seconds) / 3600 for w in workers},
        "bound_h": {w: max(total_h / w, longest_h) for w in workers},  # no schedule can end sooner
    }


def _ms_per_step(jobs: list[tuple[int, dict]]) -> dict[str, float] | None:
    """Milliseconds per step in ``worker.split_seconds``'s parts over jobs' (steps, ``timing.parts``);
    None without any (lines written before jobs kept their parts)."""
    n = sum(steps for steps, _ in jobs)
    if not n:
        return None
    total = {part: sum(parts[part] for _, parts in jobs) for part in PARTS}
    return {name: 1000 * s / n for name, s in split_seconds(total).items()}


def widths_against(p: dict, reference: list[dict], fraction: float = TARGET_FRACTION) -> list[dict]:
    """Per agent of ``project``'s result ``p`` that ``reference`` (another suite's leaderboard rows)
    also ranks: per metric its width there, the width here (the whole suite's, projected for a part),
    their ratio and the sequences this suite would need for ``fraction`` of the width there (nan
    where a width is 0 or missing)."""
    there = {r["agent"]: r for r in reference}
    out = []
    for a in p["agents"]:
        if a["agent"] not in there:
            continue
        row = {"agent": a["agent"]}
        for m in METRICS:
            ref, here = _width(there[a["agent"]], m), a[f"{m}_width_whole"]
            ok = ref > 0 and here > 0
            row |= {
                f"{m}_there": ref,
                f"{m}_here": here,
                f"{m}_ratio": here / ref if ok else math.nan,
                f"{m}_sequences": p["episodes"] * (here / (fraction * ref)) ** 2 if ok else math.nan,
            }
        out.append(row)
    return out


def _width(row: dict, metric: str) -> float:
    return row.get(f"{metric}_hi", math.nan) - row.get(f"{metric}_lo", math.nan)
