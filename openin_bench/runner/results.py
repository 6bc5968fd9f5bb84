"""A run directory read back: the final view grouped into one ``AgentRun`` per (suite, version, agent),
and as a pandas DataFrame with one row per goal (``goal_frame``; ``openin_bench.results.load``)."""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from .. import metrics
from ..codec import DecodeError, decode
from ..types import EpisodeRecord, GoalRecord, Pose2D
from .store import ResultsError, ResultStore, ResultsWarning
from .subset import Subset


NOWHERE = Pose2D(math.nan, math.nan, math.nan)


@dataclass
class AgentRun:
    suite: str
    suite_version: int
    label: str
    agent_hash: str
    privileged: bool = False
    records: list[EpisodeRecord] = field(default_factory=list)  # an errored job's goals fail with ERROR
    package_versions: set[str] = field(default_factory=set)
    git_shas: set[str] = field(default_factory=set)
    subset: str = ""  # the run directory's ``Subset.label``: "" when it ran the whole suite

    def by_scene(self) -> dict[str, list[EpisodeRecord]]:
        scenes: dict[str, list[EpisodeRecord]] = {}
        for r in self.records:
            scenes.setdefault(r.scene_id, []).append(r)
        return dict(sorted(scenes.items()))


def load_run(directory: Path) -> list[AgentRun]:
    """Agent runs in order of first appearance; records sorted by episode id. A job that ended in an
    error counts as an episode whose every goal failed with cause ``error``. ``subset`` is the one
    config.json records (``runner.subset``)."""
    store = ResultStore(directory)
    if not store.path.exists():
        raise ResultsError(f"{store.path}: no results (run `openin-bench run suite ...` first)")
    subset = Subset.from_config((store.read_config() or {}).get("subset")).label
    runs: dict[tuple, AgentRun] = {}
    for line in store.view().values():
        key = (line["suite"], line["suite_version"], line["agent_hash"])
        run = runs.setdefault(
            key,
            AgentRun(line["suite"], line["suite_version"], line["agent_label"], line["agent_hash"], subset=subset),
        )
        run.package_versions.add(line["package_version"])
        run.git_shas.add(line["git_sha"])
        if line["status"] != "ok":
            errored = _errored(line)
            if errored is None:
                warnings.warn(
                    f"{store.path}: job {line['job_id']} errored on {line['episode_id']}, whose goals are "
                    f"unknown here (suite {line['suite']} v{line['suite_version']}); set aside",
                    ResultsWarning,
                    stacklevel=2,
                )
            else:
                run.records.append(errored)
            continue
        try:
            run.records.append(decode(EpisodeRecord, line["record"], "record"))
        except DecodeError as e:
            warnings.warn(
                f"{store.path}: job {line['job_id']}: {e}; set aside (rerun it into another --out)",
                ResultsWarning,
                stacklevel=2,
            )
            continue
        run.privileged = run.privileged or bool(line.get("privileged"))
    for run in runs.values():
        run.records.sort(key=lambda r: r.episode_id)
    return list(runs.values())


def _errored(line: dict) -> EpisodeRecord | None:
    """An errored job as an episode whose goals all failed (cause ``error``): the goals' kinds and
    modalities from the line (``goals``), or, in lines written before it had them, from the suite
    (None when it is not here at that version)."""
    goals = line.get("goals")
    if goals is None:
        goals = _suite_goals(line["suite"], line["suite_version"]).get(line["episode_id"])
    if goals is None:
        return None
    return EpisodeRecord(
        line["episode_id"],
        line["scene_id"],
        tuple(
            GoalRecord(i, kind, modality, False, False, 0, math.nan, math.nan, metrics.ERROR, NOWHERE, NOWHERE)
            for i, (kind, modality) in enumerate(goals)
        ),
    )


@functools.cache
def _suite_goals(suite: str, version: int) -> dict[str, tuple[tuple[str, str], ...]]:
    """episode id -> (kind, modality) per goal, for the suite at that version (empty if not here)."""
    from ..env.episodes import load_episodes
    from ..env.suite import SuiteError, load_suite

    try:
        config = load_suite(suite)
    except SuiteError:
        return {}
    if config.version != version:
        return {}
    return {e.id: tuple((g.kind, g.modality) for g in e.goals) for e in load_episodes(config)}


FRAME_COLUMNS = (
    "suite",
    "suite_version",
    "agent",
    "agent_hash",
    "privileged",
    "scene",
    "episode",
    "goal",
    "kind",
    "modality",
    "success",
    "spl",
    "path_length",
    "shortest_length",
    "steps",
    "failure",
    "package_version",
    "git_sha",
    "subset",
)


def goal_frame(runs: list[AgentRun]) -> pd.DataFrame:
    """One row per goal of every run (``FRAME_COLUMNS``): ``goal`` 1-based, ``shortest_length`` the
    geodesic ``l`` of SPL, ``package_version`` / ``git_sha`` those of the agent's run ("+"-joined),
    ``subset`` the part of the suite it ran ("" for the whole, ``runner.subset``)."""
    parts = []
    for run in runs:
        table = metrics.goal_columns(run.records)
        goals = [g for r in run.records for g in r.goals]
        episodes = [r for r in run.records for _ in r.goals]
        parts.append(
            pd.DataFrame(
                {
                    "suite": run.suite,
                    "suite_version": run.suite_version,
                    "agent": run.label,
                    "agent_hash": run.agent_hash,
                    "privileged": run.privileged,
                    "scene": [r.scene_id for r in episodes],
                    "episode": [r.episode_id for r in episodes],
                    **{c: table[c] for c in metrics.GOAL_COLUMNS[1:]},
                    "path_length": [g.path_length for g in goals],
                    "shortest_length": [g.shortest_length for g in goals],
                    "package_version": "+".join(sorted(run.package_versions)),
                    "git_sha": "+".join(sorted(run.git_shas)),
                    "subset": run.subset,
                },
                columns=list(FRAME_COLUMNS),
            )
        )
    frame = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=list(FRAME_COLUMNS))
    return frame.astype({"goal": int, "success": bool, "privileged": bool})
