"""``run suite``: resolve jobs, skip the finished ones, execute the rest, append each result."""

from __future__ import annotations

import signal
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
from .stop import Stoppable
from .store import ResultsError, ResultStore
from .subset import Subset
from .worker import PARTS, split_seconds

EXECUTORS = ("local", "ray")


class RunInterrupted(Exception):
    """Ctrl-C (SIGINT) or SIGTERM during a run: the workers are stopped; the message says what is kept
    and how to resume; ``signum`` is the signal (the CLI exits 128 + signum: 130 or 143)."""

    def __init__(self, message: str, signum: int = signal.SIGINT):
        super().__init__(message)
        self.signum = signum


@dataclass(frozen=True)
class RenderFloor:
    """The run's render floor: ``frames`` (one per reset and per step of the episodes run) x the
    bare frame time / the number of worker processes; ``ratio`` = wall / floor. The bare frame time
    (``env.bench.bare_frame_s``) is measured after every job, in its home and worker process while
    the others work, and weighted by the job's frames: load that comes and goes during a run slows
    the floor as it slows the jobs, and each home's frames are priced at that home's cost.
    ``job_s``: the jobs' wall seconds and their ``worker.PARTS``, summed (``shares`` spends the
    workers' time on them)."""

    frames: int
    bare_frame_s: float
    workers: int
    wall_s: float
    job_s: dict[str, float]

    @property
    def floor_s(self) -> float:
        return self.frames * self.bare_frame_s / self.workers

    @property
    def ratio(self) -> float:
        return self.wall_s / self.floor_s

    def shares(self) -> dict[str, float]:
        """Fractions of the workers' time (workers x wall) in the steps' rendering, detection and
        bookkeeping, in ``act``, in the rest of the finished jobs (resets, goal set-up, pictures) and
        outside them (the pool's start, failed jobs, the floor's own frames, a worker idle at the
        end); they sum to 1."""
        j, total = self.job_s, self.workers * self.wall_s
        seconds = {
            **split_seconds(j),
            "the rest of the jobs": j["wall_s"] - j["step_s"] - j["act_s"],
            "outside jobs": total - j["wall_s"],
        }
        return {name: s / total for name, s in seconds.items()}


class FloorTally:
    """The render floor's sums over the jobs of a run: frames, their bare seconds, the worker
    processes, the jobs' seconds."""

    def __init__(self) -> None:
        self.frames, self.bare_s, self.processes = 0, 0.0, set()
        self.job_s = dict.fromkeys(("wall_s", *PARTS), 0.0)

    def add(self, frames: int, bare_frame_s: float, worker: str, timing: dict) -> None:
        """A finished job: its ``frames``, the bare frame time measured after it, the process that
        ran it, its ``timing`` (wall seconds and their ``parts``)."""
        self.frames += frames
        self.bare_s += frames * bare_frame_s
        self.processes.add(worker)
        self.job_s["wall_s"] += timing["wall_s"]
        for part in PARTS:
            self.job_s[part] += timing["parts"][part]

    def floor(self, wall_s: float) -> RenderFloor | None:
        """The ``RenderFloor`` of the jobs added (None if none was)."""
        if not self.frames:
            return None
        return RenderFloor(self.frames, self.bare_s / self.frames, len(self.processes), wall_s, dict(self.job_s))


@dataclass(frozen=True)
class RunSummary:
    total: int
    skipped: int
    ran: int
    failed: int
    sealed_ms_per_step: float | None = None  # pipe and pickling cost per step of sealed agents
    homes_skipped: int = 0  # generated homes the suite skipped (``env.episodes``)
    subset: str = ""  # ``Subset.label``: "" for the whole suite
    floor: RenderFloor | None = None  # what rendering alone would have cost (None: nothing ran)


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
    subset: Subset = Subset(),
    fresh: bool = False,
) -> RunSummary:
    """Run every (agent, episode) job of a suite not already finished in ``out``; ``sealed`` runs
    each unprivileged agent in a process of its own (``runner.sealed``); the first ``pictures``
    episodes of each scene save the agents' state pictures under ``out/pictures`` (``runner.pictures``);
    ``subset`` runs a deterministic part of the suite's episodes (``runner.subset``); ``fresh`` first
    sets a non-empty ``out`` aside as ``<out>.old-<n>`` (nothing is deleted)."""
    from ..env.episodes import load_suite_episodes
    from ..env.suite import load_suite

    if not agents:
        raise ResultsError("no agents to run (--agents is empty): name baselines or agents, or all")
    if executor not in EXECUTORS:
        raise ResultsError(f"unknown executor {executor!r} (choose from {', '.join(EXECUTORS)})")
    if address and executor != "ray":
        raise ResultsError("--address joins a Ray cluster: use it with --executor ray")
    suite = load_suite(suite_ref)
    preflight(agents)
    made = load_suite_episodes(suite)
    episodes = subset.select(made.episodes)
    if not episodes:
        raise ResultsError(f"{subset.label} of suite {suite.name} ({len(made.episodes)} episodes) holds no episode")
    agents = list({a.hash: a for a in agents}.values())
    jobs = make_jobs(suite.name, suite.version, episodes, agents, seed, sealed, pictures)
    store = ResultStore(out)
    console = console or Console(stderr=True)
    aside = store.set_aside() if fresh else None
    if aside is not None:
        console.print(f"{out}: the earlier run set aside as {aside}", markup=False, highlight=False, soft_wrap=True)
    out_dir(out)
    with store.writer() as writer:
        previous = store.read_config()
        config = _config(store, previous, suite, agents, seed, executor, workers, address, subset)
        config["pictures_per_scene"] = pictures
        store.write_config(config)
        finished = store.finished()
        if finished and previous and previous.get("git_sha") != config["git_sha"]:
            console.print(
                f"warning: {out} holds {len(finished)} finished jobs of git {str(previous.get('git_sha'))[:12]}, "
                f"this is git {config['git_sha'][:12]}: they are kept, not rerun (a job id hashes the suite, "
                f"agent config, episode and seed, not the code); --fresh sets {out} aside as {out}.old-N and "
                "reruns everything",
                markup=False,
                highlight=False,
                soft_wrap=True,
            )
        todo = [j for j in jobs if j.id not in finished]
        done = len(jobs) - len(todo)
        failed = 0
        sealed_steps, sealed_s = 0, 0.0
        tally = FloorTally()
        t_start = time.perf_counter()
        if todo:
            meta = {"suite": suite.name, "suite_version": suite.version, "seed": seed, **provenance()}
            pool = None
            stop = Stoppable()
            try:
                with (
                    stop,
                    RunProgress(f"{suite.name} -> {out}", len(jobs), len(jobs) - len(todo), console) as bar,
                ):
                    pool = _pool(executor, workers, suite_ref, address, len(todo))
                    for job, result in execute(todo, pool):
                        pngs, picture_error = result.pop("pictures", None), result.pop("picture_error", None)
                        bare_frame_s = result.pop("bare_frame_s", None)
                        if result["status"] == "ok" and bare_frame_s is not None:
                            job_frames = 1 + sum(g["steps"] for g in result["record"]["goals"])
                            tally.add(job_frames, bare_frame_s, result["worker"], result["timing"])
                        if pngs:  # before the line: a job whose line is written has its pictures
                            save_pictures(out, job.agent.label, job.episode.id, pngs)
                        if picture_error:
                            console.print(
                                f"warning: no state picture from {job.agent.label} on {job.episode.id}: {picture_error}"
                            )
                        bad = result["status"] != "ok"
                        with stop.held():  # the line and its count, or neither
                            writer.append(_line(job, result, meta))
                            failed += bad
                            done += not bad
                        sealed_steps += result.get("sealed", {}).get("steps", 0)
                        sealed_s += result.get("sealed", {}).get("ipc_s", 0.0)
                        bar.advance(f"{job.agent.label} on {job.episode.id}", bad, _last_line(result.get("error", "")))
            except KeyboardInterrupt:
                if pool is not None:
                    pool.abort()
                raise RunInterrupted(
                    f"{out} keeps {done} of {len(jobs)} jobs finished; run the same command again to resume",
                    stop.received or signal.SIGINT,  # none received: a KeyboardInterrupt raised in code
                ) from None
            finally:
                if pool is not None:
                    pool.close()
    floor = tally.floor(time.perf_counter() - t_start)
    return RunSummary(
        len(jobs),
        len(jobs) - len(todo),
        len(todo),
        failed,
        1000 * sealed_s / sealed_steps if sealed_steps else None,
        len(made.skipped),
        subset.label,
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
    old: dict | None,
    suite,
    agents: list[AgentConfig],
    seed: int,
    executor: str,
    workers: int | None,
    address: str | None,
    subset: Subset,
) -> dict:
    """The resolved config; a directory holds one suite version, one seed, one subset and the episodes
    of one ``fingerprint`` (``env.episodes``), agents accumulate; ``old`` is the directory's config (or None)."""
    from ..env.episodes import fingerprint

    episodes = fingerprint(suite)
    if old is not None:
        mine = (suite.name, suite.version, seed)
        theirs = (old["suite"]["name"], old["suite"]["version"], old["seed"])
        if mine != theirs:
            raise ResultsError(
                f"{store.dir}: holds suite {theirs[0]} v{theirs[1]} seed {theirs[2]}, not "
                f"{mine[0]} v{mine[1]} seed {mine[2]}; use another --out"
            )
        theirs = Subset.from_config(old.get("subset"))
        if theirs != subset:
            raise ResultsError(
                f"{store.dir}: holds {theirs.label or 'the whole suite'} of {suite.name}, not "
                f"{subset.label or 'the whole suite'}; use another --out"
            )
        differs = _fingerprint_difference(old.get("episodes", episodes), episodes)
        if differs:
            raise ResultsError(
                f"{store.dir}: holds results on episodes made from another {differs} than {suite.ref}'s; "
                "use another --out, or --fresh to set this one aside"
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
        "subset": subset.to_config(),
        "agents": list(known.values()),
        "executor": executor,
        "workers": workers,
        "address": address,
        "episodes": episodes,
        "updated": time.time(),
        **provenance(),
    }


def _fingerprint_difference(old, new: dict) -> str | None:
    """What the episodes of fingerprint ``old`` were made from that ``new``'s were not: the suite
    file (its generation fields), the home generator, or the first scene file that differs; None
    when they agree."""
    if old == new:
        return None
    if not isinstance(old, dict) or old.get("suite") != new.get("suite"):
        return "suite file (generation fields)"
    if old.get("generator") != new.get("generator"):
        return "home generator (version or params)"
    mine, theirs = new.get("scenes") or {}, old.get("scenes") if isinstance(old.get("scenes"), dict) else {}
    return next((f"{s}.json" for s in sorted({*mine, *theirs}) if mine.get(s) != theirs.get(s)), "scene list")
