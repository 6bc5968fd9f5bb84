"""``run suite``: resolve jobs, skip the finished ones, execute the rest, append each result."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from rich.console import Console

from ..agents.registry import AgentConfig
from ..fsutil import out_dir
from .jobs import Job, make_jobs
from .pictures import DEFAULT_PER_SCENE, save_pictures
from .preflight import preflight
from .progress import RunProgress
from .provenance import provenance
from .schedule import execute
from .store import ResultsError, ResultStore

EXECUTORS = ("local", "ray")


class RunInterrupted(Exception):
    """Ctrl-C during a run: the workers are stopped; the message says what is kept and how to resume."""


@dataclass(frozen=True)
class RunSummary:
    total: int
    skipped: int
    ran: int
    failed: int
    sealed_ms_per_step: float | None = None  # pipe and pickling cost per step of sealed agents
    floor: RenderFloor | None = None  # what rendering alone would have cost (None: nothing ran)


@dataclass(frozen=True)
class RenderFloor:
    """The run's render floor: ``frames`` (one per reset and per step of the episodes run) x the
    bare frame time (``env.bench.bare_frame_s``, measured in each worker process after its first
    episode, while the others work) / the number of worker processes; ``ratio`` = wall / floor."""

    frames: int
    bare_frame_s: float
    workers: int
    wall_s: float

    @property
    def floor_s(self) -> float:
        return self.frames * self.bare_frame_s / self.workers

    @property
    def ratio(self) -> float:
        return self.wall_s / self.floor_s


def run_suite(
    suite_ref: str,
    agents: Sequence[AgentConfig],
    out: Path,
    seed: int = 0,
    workers: int | None = None,
    executor: str = "local",
    address: str | None = None,
    console: Console | None = None,
    sealed: bool = False,
    pictures: int = DEFAULT_PER_SCENE,
) -> RunSummary:
    """Run every (agent, episode) job of a suite not already finished in ``out``; ``sealed`` runs
    each unprivileged agent in a process of its own (``runner.sealed``); the first ``pictures``
    episodes of each scene save the agents' state pictures under ``out/pictures`` (``runner.pictures``)."""
    from ..env.episodes import load_episodes
    from ..env.suite import load_suite

    if not agents:
        raise ResultsError("no agents to run (--agents is empty): name baselines or agents, or all")
    if executor not in EXECUTORS:
        raise ResultsError(f"unknown executor {executor!r} (choose from {', '.join(EXECUTORS)})")
    if address and executor != "ray":
        raise ResultsError("--address joins a Ray cluster: use it with --executor ray")
    suite = load_suite(suite_ref)
    preflight(agents)
    out_dir(out)
    agents = list({a.hash: a for a in agents}.values())
    jobs = make_jobs(suite.name, suite.version, load_episodes(suite), agents, seed, sealed, pictures)
    store = ResultStore(out)
    console = console or Console(stderr=True)
    with store.writer() as writer:
        previous = store.read_config()
        config = _config(store, suite, agents, seed, executor, workers, address)
        config["pictures_per_scene"] = pictures
        store.write_config(config)
        finished = store.finished()
        if finished and previous and previous.get("git_sha") != config["git_sha"]:
            console.print(
                f"warning: {out} holds results of git {str(previous.get('git_sha'))[:12]}, this is "
                f"{config['git_sha'][:12]}: finished jobs are kept, not rerun (use another --out to rerun)"
            )
        todo = [j for j in jobs if j.id not in finished]
        done = len(jobs) - len(todo)
        failed = 0
        sealed_steps, sealed_s = 0, 0.0
        frames, bare = 0, []  # the render floor's frames and per-process frame times
        t_start = time.perf_counter()
        if todo:
            pool = _pool(executor, workers, suite_ref, address, len(todo))
            meta = {"suite": suite.name, "suite_version": suite.version, "seed": seed, **provenance()}
            try:
                with RunProgress(f"{suite.name} -> {out}", len(jobs), len(jobs) - len(todo), console) as bar:
                    for job, result in execute(todo, pool):
                        pngs, picture_error = result.pop("pictures", None), result.pop("picture_error", None)
                        if "bare_frame_s" in result:
                            bare.append(result.pop("bare_frame_s"))
                        if result["status"] == "ok":
                            frames += 1 + sum(g["steps"] for g in result["record"]["goals"])
                        if pngs:  # before the line: a job whose line is written has its pictures
                            save_pictures(out, job.agent.label, job.episode.id, pngs)
                        if picture_error:
                            console.print(
                                f"warning: no state picture from {job.agent.label} on {job.episode.id}: {picture_error}"
                            )
                        writer.append(_line(job, result, meta))
                        bad = result["status"] != "ok"
                        sealed_steps += result.get("sealed", {}).get("steps", 0)
                        sealed_s += result.get("sealed", {}).get("ipc_s", 0.0)
                        failed += bad
                        done += not bad
                        bar.advance(f"{job.agent.label} on {job.episode.id}", bad, _last_line(result.get("error", "")))
            except KeyboardInterrupt:
                pool.abort()
                raise RunInterrupted(
                    f"{out} keeps {done} of {len(jobs)} jobs finished; run the same command again to resume"
                ) from None
            finally:
                pool.close()
    floor = RenderFloor(frames, sum(bare) / len(bare), len(bare), time.perf_counter() - t_start) if bare else None
    return RunSummary(
        len(jobs),
        len(jobs) - len(todo),
        len(todo),
        failed,
        1000 * sealed_s / sealed_steps if sealed_steps else None,
        floor,
    )


def _last_line(text: str) -> str:
    lines = text.strip().splitlines()
    return lines[-1] if lines else ""


def _pool(executor: str, workers: int | None, suite_ref: str, address: str | None, n_jobs: int):
    if executor == "ray":
        from .ray_pool import RayPool

        return RayPool(workers, suite_ref, address)
    from .local import LocalPool

    return LocalPool(max(1, min(workers or 1, n_jobs)), suite_ref)


def _line(job: Job, result: dict, meta: dict) -> dict:
    """One ``episodes.jsonl`` line: job_id, status ("ok" | "error"), episode_id, scene_id, agent_label,
    agent_name, agent_params, agent_hash, episode_seed, suite, suite_version, seed (the run's),
    package_version, git_sha, privileged, timing {started (unix s), wall_s}, worker (host:pid), and
    record (``encode(EpisodeRecord)``) when ok, or error (the traceback) and goals ([kind, modality] per
    goal: an errored job's goals count as failed) when not."""
    line = {
        "job_id": job.id,
        "status": result["status"],
        "episode_id": job.episode.id,
        "scene_id": job.episode.scene_id,
        "agent_label": job.agent.label,
        "agent_name": job.agent.agent,
        "agent_params": job.agent.params,
        "agent_hash": job.agent.hash,
        "episode_seed": job.seed,
        **meta,
        **{k: v for k, v in result.items() if k != "job_id"},
    }
    if result["status"] != "ok":
        line["goals"] = [[g.kind, g.modality] for g in job.episode.goals]
    return line


def _config(
    store: ResultStore,
    suite,
    agents: list[AgentConfig],
    seed: int,
    executor: str,
    workers: int | None,
    address: str | None,
) -> dict:
    """The resolved config; a directory holds one suite version and one seed, agents accumulate."""
    old = store.read_config()
    if old is not None:
        mine = (suite.name, suite.version, seed)
        theirs = (old["suite"]["name"], old["suite"]["version"], old["seed"])
        if mine != theirs:
            raise ResultsError(
                f"{store.dir}: holds suite {theirs[0]} v{theirs[1]} seed {theirs[2]}, not "
                f"{mine[0]} v{mine[1]} seed {mine[2]}; use another --out"
            )
    known = {a["hash"]: a for a in (old or {}).get("agents", [])}
    for a in agents:
        clash = next((k for k in known.values() if k["label"] == a.label and k["hash"] != a.hash), None)
        if clash:
            raise ResultsError(
                f"{store.dir}: agent {a.label} ran here with config {clash['hash']}, now {a.hash}; use another --out"
            )
    known.update({a.hash: {**asdict(a), "hash": a.hash} for a in agents})
    return {
        "suite": suite.model_dump(mode="json"),
        "seed": seed,
        "agents": list(known.values()),
        "executor": executor,
        "workers": workers,
        "address": address,
        "updated": time.time(),
        **provenance(),
    }
