"""The leaderboard: one row per agent config (or per agent and scene), fixed columns, 95 % bootstrap
intervals over sequences (seeded) on every rate and mean, CSV in and out."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from .. import metrics
from ..vocab import KINDS, MODALITIES
from .results import AgentRun
from .store import ResultsError

INDICES = tuple(metrics.REPORTED_INDICES)
GROUPS = KINDS + MODALITIES
RATES = (("SR", "SPL") + tuple(f"SR({i})" for i in INDICES) + tuple(f"Tasks_SR({i})" for i in INDICES)
         + tuple(f"SPL({i})" for i in INDICES) + tuple(f"SR[{g}]" for g in GROUPS))
MEASURES = RATES + ("mean_steps",)
TEXT = ("suite", "agent", "agent_hash", "scene", "package_version", "git_sha")
INTS = ("suite_version", "episodes", "goals", "errors")
COLUMNS = (("suite", "suite_version", "agent", "agent_hash", "scene", "privileged", "episodes", "goals")
           + tuple(c for m in MEASURES for c in (m, f"{m}_lo", f"{m}_hi"))
           + ("errors", "package_version", "git_sha"))
DECIMALS = 4  # in the CSV
BOOTSTRAP = {"n_resamples": 1000, "seed": 0}
ALL_SCENES = "all"


def leaderboard_rows(runs: list[AgentRun], by_scene: bool = False) -> list[dict]:
    """Rows sorted by SR (best first); with ``by_scene`` one row per agent and scene."""
    rows = []
    for run in runs:
        groups = run.by_scene() if by_scene else {ALL_SCENES: run.records}
        if by_scene:
            for scene in sorted(set(run.error_scenes) - set(groups)):
                groups[scene] = []
        for scene, records in groups.items():
            errors = len(run.error_scenes) if scene == ALL_SCENES else run.error_scenes.count(scene)
            rows.append(_row(run, scene, records, errors))
    return sorted(rows, key=lambda r: (r["scene"], math.isnan(r["SR"]), -_num(r["SR"]), r["agent"]))


def _num(x: float) -> float:
    return 0.0 if math.isnan(x) else x


def _row(run: AgentRun, scene: str, records: list, errors: int) -> dict:
    summary = metrics.summarize(records)
    intervals = metrics.bootstrap_summary(records, **BOOTSTRAP) if records else {}
    row = {"suite": run.suite, "suite_version": run.suite_version, "agent": run.label, "agent_hash": run.agent_hash,
           "scene": scene, "privileged": run.privileged, "episodes": len(records),
           "goals": int(summary["goals"])}
    for m in MEASURES:
        lo, hi = intervals.get(m, (math.nan, math.nan))
        row.update({m: summary[m], f"{m}_lo": lo, f"{m}_hi": hi})
    row.update({"errors": errors, "package_version": "+".join(sorted(run.package_versions)),
                "git_sha": "+".join(sorted(run.git_shas))})
    return row


def write_csv(rows: list[dict], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({c: _format(row[c]) for c in COLUMNS})


def _format(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.{DECIMALS}f}"
    return str(value)


def read_csv(path: Path) -> list[dict]:
    """Rows typed like ``leaderboard_rows``."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ResultsError(f"{path}: not a leaderboard CSV (missing column {missing[0]})")
        return [{c: _parse(c, row[c]) for c in COLUMNS} for row in reader]


def _parse(column: str, text: str):
    if column in TEXT:
        return text
    if column in INTS:
        return int(text)
    if column == "privileged":
        return text == "true"
    return float(text) if text else math.nan
