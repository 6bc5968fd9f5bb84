"""A run directory read back: the final view grouped into one ``AgentRun`` per (suite, version, agent)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..codec import DecodeError, decode
from ..types import EpisodeRecord
from .store import ResultsError, ResultStore


@dataclass
class AgentRun:
    suite: str
    suite_version: int
    label: str
    agent_hash: str
    privileged: bool = False
    records: list[EpisodeRecord] = field(default_factory=list)
    error_scenes: list[str] = field(default_factory=list)  # scene id of each job that only failed
    package_versions: set[str] = field(default_factory=set)
    git_shas: set[str] = field(default_factory=set)

    def by_scene(self) -> dict[str, list[EpisodeRecord]]:
        scenes: dict[str, list[EpisodeRecord]] = {}
        for r in self.records:
            scenes.setdefault(r.scene_id, []).append(r)
        return dict(sorted(scenes.items()))


def load_run(directory: Path) -> list[AgentRun]:
    """Agent runs in order of first appearance; records sorted by episode id."""
    store = ResultStore(directory)
    if not store.path.exists():
        raise ResultsError(f"{store.path}: no results (run `openin-bench run suite ...` first)")
    runs: dict[tuple, AgentRun] = {}
    for line in store.view().values():
        key = (line["suite"], line["suite_version"], line["agent_hash"])
        run = runs.setdefault(key, AgentRun(line["suite"], line["suite_version"], line["agent_label"],
                                            line["agent_hash"]))
        run.package_versions.add(line["package_version"])
        run.git_shas.add(line["git_sha"])
        if line["status"] != "ok":
            run.error_scenes.append(line["scene_id"])
            continue
        run.privileged = run.privileged or bool(line["privileged"])
        try:
            run.records.append(decode(EpisodeRecord, line["record"], "record"))
        except DecodeError as e:
            raise ResultsError(f"{store.path}: job {line['job_id']}: {e}") from None
    for run in runs.values():
        run.records.sort(key=lambda r: r.episode_id)
    return list(runs.values())
