"""Sealed mode: an agent in its own process gives the same records; its failures surface."""

from __future__ import annotations

import pytest

from openin_bench.agents.registry import AgentConfig
from openin_bench.env.episodes import load_episodes
from openin_bench.env.suite import load_suite
from openin_bench.runner.jobs import make_jobs
from openin_bench.runner.sealed import SealedAgent, SealedAgentError, SealedProcess
from openin_bench.runner.worker import Worker


@pytest.fixture(scope="module")
def worker():
    w = Worker("smoke-v0")
    yield w
    w.close()


def _job(agent: AgentConfig, sealed: bool):
    suite = load_suite("smoke-v0")
    episodes = [e for e in load_episodes(suite) if e.id == "scene_1/00"]
    (job,) = make_jobs(suite.name, suite.version, episodes, [agent], 0, sealed)
    return job


def test_sealed_records_equal_the_normal_mode(worker):
    agent = AgentConfig("random-fast", "random", {"stop_prob": 0.05})
    normal = worker.run(_job(agent, sealed=False))
    sealed = worker.run(_job(agent, sealed=True))
    assert normal["status"] == sealed["status"] == "ok", sealed.get("error")
    assert sealed["record"] == normal["record"]
    assert "sealed" not in normal and sealed["sealed"]["steps"] == sum(g["steps"] for g in normal["record"]["goals"])
    assert sealed["sealed"]["ipc_s"] > 0


def test_privileged_agents_run_unsealed(worker):
    result = worker.run(_job(AgentConfig("oracle", "oracle", {}), sealed=True))
    assert result["status"] == "ok" and result["privileged"] is True and "sealed" not in result


def test_a_failing_sealed_agent_raises_with_its_traceback():
    process = SealedProcess(AgentConfig("bad", "random", {"no_such_param": 1}))
    try:
        with pytest.raises(SealedAgentError, match="bad parameters"):
            SealedAgent(process)
    finally:
        process.close()


def test_a_sealed_suite_run_equals_the_normal_one(worker, tmp_path):
    """Through the local executor (its workers start the sealed processes) against in-process jobs."""
    from openin_bench.codec import decode
    from openin_bench.runner.results import load_run
    from openin_bench.runner.run import run_suite
    from openin_bench.types import EpisodeRecord

    agent = AgentConfig("random-fast", "random", {"stop_prob": 0.2})
    sealed = run_suite("smoke-v0", [agent], tmp_path / "sealed", workers=1, sealed=True)
    assert sealed.failed == 0 and sealed.sealed_ms_per_step > 0
    suite = load_suite("smoke-v0")
    jobs = make_jobs(suite.name, suite.version, load_episodes(suite), [agent], 0)
    normal = sorted((decode(EpisodeRecord, worker.run(j)["record"]) for j in jobs), key=lambda r: r.episode_id)
    (run,) = load_run(tmp_path / "sealed")
    assert run.records == normal and len(normal) == 4
