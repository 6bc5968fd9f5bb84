"""Jobs: one (agent config, episode, run seed) each, with a stable id and its own derived seed."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..agents.registry import AgentConfig
from ..types import Episode


@dataclass(frozen=True)
class Job:
    """What a worker needs to run one agent on one episode."""

    id: str
    suite: str
    suite_version: int
    agent: AgentConfig
    episode: Episode
    run_seed: int
    sealed: bool = False  # run the agent in its own process (``runner.sealed``); records are the same
    pictures: bool = False  # save the agent's state picture per goal (``runner.pictures``); not in the id

    @property
    def seed(self) -> int:
        """The episode seed: a function of (run seed, job id) only, so no worker count or order moves it."""
        return episode_seed(self.run_seed, self.id)


def job_id(suite: str, suite_version: int, agent_hash: str, episode_id: str, run_seed: int) -> str:
    blob = json.dumps([suite, suite_version, agent_hash, episode_id, run_seed])
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def episode_seed(run_seed: int, jid: str) -> int:
    state = np.random.SeedSequence([run_seed, int(jid, 16)]).generate_state(2, np.uint32)
    return int(state[0]) << 32 | int(state[1])


def make_jobs(
    suite: str,
    suite_version: int,
    episodes: Sequence[Episode],
    agents: Sequence[AgentConfig],
    run_seed: int,
    sealed: bool = False,
    pictures_per_scene: int = 0,
) -> list[Job]:
    """Every (agent, episode) pair, ordered by scene so neighbours share a built scene; the first
    ``pictures_per_scene`` episodes of each scene save the agents' state pictures."""
    from .pictures import pictured_episodes

    ordered = sorted(episodes, key=lambda e: (e.scene_id, e.id))
    pictured = pictured_episodes(ordered, pictures_per_scene)
    return [job_for(suite, suite_version, a, e, run_seed, sealed, e.id in pictured) for e in ordered for a in agents]


def job_for(
    suite: str,
    suite_version: int,
    agent: AgentConfig,
    episode: Episode,
    run_seed: int,
    sealed: bool = False,
    pictures: bool = False,
) -> Job:
    """The job of one agent on one episode of a suite run with ``run_seed`` (``run episode`` makes the
    same one, so its record is the suite run's)."""
    jid = job_id(suite, suite_version, agent.hash, episode.id, run_seed)
    return Job(jid, suite, suite_version, agent, episode, run_seed, sealed, pictures)
