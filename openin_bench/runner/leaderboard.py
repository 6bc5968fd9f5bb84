"""The leaderboard: one row per agent config (or per agent and scene), fixed columns, 95 % bootstrap
intervals over sequences (seeded) on every rate and mean, CSV in and out. The last column,
``subset``, is empty for a run of the whole suite and names the part otherwise ("shard 2/8",
``runner.subset``), so a subset's row is never taken for the suite's; CSVs written before it
existed read as whole-suite rows."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pandas as pd

from .. import metrics
from ..vocab import KINDS, MODALITIES
from .store import ResultsError

INDICES = tuple(metrics.REPORTED_INDICES)
GROUPS = KINDS + MODALITIES
RATES = (
    ("SR", "SPL")
    + tuple(f"SR({i})" for i in INDICES)
    + tuple(f"Tasks_SR({i})" for i in INDICES)
    + tuple(f"SPL({i})" for i in INDICES)
    + tuple(f"SR[{g}]" for g in GROUPS)
)
MEASURES = RATES + ("mean_steps",)
TEXT = ("suite", "agent", "agent_hash", "scene", "package_version", "git_sha", "subset")
INTS = ("suite_version", "episodes", "goals", "errors")
COLUMNS = (
    ("suite", "suite_version", "agent", "agent_hash", "scene", "privileged", "episodes", "goals")
    + tuple(c for m in MEASURES for c in (m, f"{m}_lo", f"{m}_hi"))
    + ("errors", "package_version", "git_sha", "subset")
)
DECIMALS = 4  # in the CSV
BOOTSTRAP = {"n_resamples": 1000, "seed": 0}
ALL_SCENES = "all"


def leaderboard_rows(goals: pd.DataFrame, by_scene: bool = False) -> list[dict]:
    """Rows of a goal frame (``results.goal_frame``) sorted by SR (best first), one per agent config
    (suite, version, config hash) in order of first appearance; with ``by_scene`` one per agent and scene.
    Every goal of an errored job counts as failed; ``errors`` counts those jobs."""
    rows = []
    for _, agent in goals.groupby(["suite", "suite_version", "agent_hash"], sort=False):
        groups = agent.groupby("scene", sort=True) if by_scene else [(ALL_SCENES, agent)]
        rows += [_row(agent, scene, part) for scene, part in groups]
    return sorted(rows, key=lambda r: (r["scene"], math.isnan(r["SR"]), -_num(r["SR"]), r["agent"]))


def _num(x: float) -> float:
    return 0.0 if math.isnan(x) else x


def _row(agent: pd.DataFrame, scene: str, goals: pd.DataFrame) -> dict:
    """One row; provenance (privileged, package version, git SHA) is the agent's over all its scenes."""
    summary = metrics.summarize_table(goals, sequence="episode")
    intervals = metrics.bootstrap_table(goals, sequence="episode", **BOOTSTRAP)
    first = agent.iloc[0]
    row = {
        "suite": first["suite"],
        "suite_version": int(first["suite_version"]),
        "agent": first["agent"],
        "agent_hash": first["agent_hash"],
        "scene": scene,
        "privileged": bool(agent["privileged"].any()),
        "episodes": int(summary["episodes"]),
        "goals": int(summary["goals"]),
    }
    for m in MEASURES:
        lo, hi = intervals[m]
        row.update({m: summary[m], f"{m}_lo": lo, f"{m}_hi": hi})
    row.update(
        {
            "errors": int(goals.loc[goals["failure"] == metrics.ERROR, "episode"].nunique()),
            "package_version": first["package_version"],
            "git_sha": first["git_sha"],
            "subset": first["subset"],
        }
    )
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
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or []) and c != "subset"]
        if missing:
            raise ResultsError(f"{path}: not a leaderboard CSV (missing column {missing[0]})")
        return [
            {c: _parse(path, reader.line_num, c, row.get(c) or "" if c == "subset" else row[c]) for c in COLUMNS}
            for row in reader
        ]


def _parse(path: Path, line: int, column: str, text: str):
    try:
        return _value(column, text)
    except (ValueError, TypeError):  # TypeError: a short row's missing field
        raise ResultsError(f"{path}: line {line}: column {column}: {text!r} is not a number") from None


def _value(column: str, text: str):
    if column in TEXT:
        return text
    if column in INTS:
        return int(text)
    if column == "privileged":
        return text == "true"
    return float(text) if text else math.nan
