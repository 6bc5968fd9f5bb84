"""Hand-made run directories for the runner tests (no tests here): real store, real line format."""

from __future__ import annotations

import atexit
import fcntl
import functools
import json
import os
import shutil
import tempfile
from pathlib import Path
from unittest import mock

from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig, resolve_agents
from openin_bench.cli import app
from openin_bench.codec import decode, encode
from openin_bench.runner.jobs import Job, job_id
from openin_bench.runner.provenance import provenance
from openin_bench.runner.run import _line
from openin_bench.runner.store import ResultStore
from openin_bench.types import Episode, EpisodeRecord, Goal, GoalRecord, Pose2D

ORIGIN = Pose2D(0.0, 0.0, 0.0)
KINDS = ("semantic", "instance", "demand", "instance", "semantic")
MODALITIES = ("text", "image", "text", "both", "text")
SUITE, VERSION = "smoke-v0", 0


def goal(index: int, success: bool, path: float = 2.0, shortest: float = 1.0, steps: int = 10) -> GoalRecord:
    return GoalRecord(
        index,
        KINDS[index],
        MODALITIES[index],
        success,
        True,
        steps,
        path,
        shortest,
        None if success else "stopped_elsewhere",
        ORIGIN,
        ORIGIN,
        ((0.0, 0.0), (0.5, 0.5)),
    )


def record(episode_id: str, outcomes: list[bool], **kw) -> EpisodeRecord:
    scene = episode_id.split("/")[0]
    return EpisodeRecord(episode_id, scene, tuple(goal(i, ok, **kw) for i, ok in enumerate(outcomes)))


def job(agent: AgentConfig, episode_id: str, seed: int = 0, goals: int = 4) -> Job:
    """A job on a hand-made episode of ``goals`` goals (kinds and modalities as ``goal``'s)."""
    episode = Episode(
        episode_id,
        SUITE,
        episode_id.split("/")[0],
        0,
        ORIGIN,
        (),
        tuple(Goal(i, KINDS[i], MODALITIES[i], "find it", ("x",)) for i in range(goals)),
    )
    return Job(job_id(SUITE, VERSION, agent.hash, episode_id, seed), SUITE, VERSION, agent, episode, seed)


def result(j: Job, outcome: EpisodeRecord | str, privileged: bool = False) -> dict:
    """A worker result: a record, or an error traceback text."""
    out = {"job_id": j.id, "privileged": privileged, "timing": {"started": 0.0, "wall_s": 1.0}, "worker": "test:1"}
    if isinstance(outcome, str):
        return {**out, "status": "error", "error": outcome}
    return {**out, "status": "ok", "record": encode(outcome)}


def write_run(
    directory: Path, entries: list[tuple[AgentConfig, str, EpisodeRecord | str, bool]], seed: int = 0
) -> Path:
    """Append one line per (agent, episode id, record or error text, privileged) through the real writer."""
    meta = {"suite": SUITE, "suite_version": VERSION, "seed": seed, **provenance()}
    with ResultStore(directory).writer() as w:
        for agent, episode_id, outcome, privileged in entries:
            j = job(agent, episode_id, seed)
            w.append(_line(j, result(j, outcome, privileged), meta))
    return directory


BROKEN = AgentConfig("broken", "random", {"stop_prob": "often"})  # builds, then raises TypeError in act()


@functools.cache
def reference_run() -> tuple[Path, int, str]:
    """smoke-v0 with oracle, random and broken on one local worker through the CLI, once per session:
    (run directory, exit code, output). Every other end-to-end test compares against it (and copies it
    before changing anything). Under pytest-xdist the workers share one, made by the first under a lock."""
    run_id = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    if run_id is None:
        root = Path(tempfile.mkdtemp(prefix="openin-reference-"))
        atexit.register(shutil.rmtree, root, True)
    else:  # left in the temp dir: a worker that exits first cannot know the others are done with it
        root = Path(tempfile.gettempdir()) / f"openin-reference-{run_id}"
        root.mkdir(exist_ok=True)
    with open(root / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        made = root / "result.json"
        if not made.exists():
            agents = resolve_agents("oracle,random") + [BROKEN]
            with mock.patch("openin_bench.agents.registry.resolve_agents", lambda spec: agents):
                res = CliRunner().invoke(
                    app, ["run", "suite", "smoke-v0", "--workers", "1", "--out", str(root / "run")]
                )
            made.write_text(json.dumps([res.exit_code, res.output]))
        exit_code, output = json.loads(made.read_text())
    return root / "run", exit_code, output


def finished_records(directory: Path) -> dict[str, EpisodeRecord]:
    """job id -> record of every finished job in the final view."""
    return {
        jid: decode(EpisodeRecord, line["record"])
        for jid, line in ResultStore(directory).view().items()
        if line["status"] == "ok"
    }
