"""``compare``: a new run against an old run or leaderboard CSV, per agent and metric, like with like.

An agent regresses when a rate drops by more than ``tol`` or it has more errored jobs than before.
The check also fails when it cannot vouch for the new run: no results, an agent or episodes of
the old side missing, another suite or suite version, another part of it (``runner.subset``). A changed agent config is a note.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from .leaderboard import ALL_SCENES, DECIMALS, RATES, leaderboard_rows, read_csv
from .results import goal_frame, load_run
from .store import ResultsError


@dataclass(frozen=True)
class Delta:
    agent: str
    metric: str
    old: float
    new: float
    separated: bool  # the two 95 % intervals do not overlap
    regressed: bool

    @property
    def delta(self) -> float:
        return self.new - self.old


@dataclass(frozen=True)
class Comparison:
    deltas: tuple[Delta, ...]
    only_old: tuple[str, ...]
    only_new: tuple[str, ...]
    notes: tuple[str, ...]
    problems: tuple[str, ...] = ()  # why the new side cannot stand in for the old one

    @property
    def regressed_agents(self) -> tuple[str, ...]:
        return tuple(sorted({d.agent for d in self.deltas if d.regressed}))

    @property
    def failed(self) -> bool:
        return bool(self.regressed_agents or self.problems)


def load_rows(path: Path) -> list[dict]:
    """Pooled leaderboard rows of a run directory or a leaderboard CSV."""
    path = Path(path)
    if path.is_dir():
        return leaderboard_rows(goal_frame(load_run(path)))
    if not path.is_file():
        raise ResultsError(f"{path}: neither a run directory nor a leaderboard CSV")
    rows = [r for r in read_csv(path) if r["scene"] == ALL_SCENES]
    if not rows:
        raise ResultsError(f"{path}: per-scene rows only; need a leaderboard written without --by scene")
    return rows


def compare(new_rows: list[dict], old_rows: list[dict], tol: float, metrics: tuple[str, ...] = RATES) -> Comparison:
    unknown = [m for m in metrics if m not in RATES]
    if unknown:
        raise ResultsError(f"unknown metric {unknown[0]!r} (choose from {', '.join(RATES)})")
    old = {(r["suite"], r["agent"]): r for r in old_rows}
    new = {(r["suite"], r["agent"]): r for r in new_rows}
    problems = _coverage(new_rows, old_rows)
    only_old = tuple(sorted(k[1] for k in set(old) - set(new)))
    if only_old and not problems:
        problems.append(f"missing in new: {', '.join(only_old)}")
    deltas, notes = [], []
    for key in sorted(set(old) & set(new)):
        o, n = old[key], new[key]
        agent = key[1]
        if o["suite_version"] != n["suite_version"]:
            problems.append(
                f"{agent}: ran suite {key[0]} v{n['suite_version']}, the old side v{o['suite_version']}: not comparable"
            )
            continue
        if o["agent_hash"] != n["agent_hash"]:
            notes.append(f"{agent}: config {o['agent_hash']} -> {n['agent_hash']}")
        if n["episodes"] < o["episodes"] or n["goals"] < o["goals"]:
            problems.append(
                f"{agent}: {n['episodes']} episodes ({n['goals']} goals) in new, {o['episodes']} "
                f"({o['goals']} goals) in old"
            )
        for m in metrics:
            if math.isnan(o[m]) or math.isnan(n[m]):
                continue
            old_m, new_m = round(o[m], DECIMALS), round(n[m], DECIMALS)  # a CSV holds DECIMALS places
            separated = n[f"{m}_hi"] < o[f"{m}_lo"] or n[f"{m}_lo"] > o[f"{m}_hi"]
            deltas.append(Delta(agent, m, old_m, new_m, separated, new_m < old_m - tol))
        deltas.append(Delta(agent, "errors", o["errors"], n["errors"], False, n["errors"] > o["errors"]))
    return Comparison(
        tuple(deltas), only_old, tuple(sorted(k[1] for k in set(new) - set(old))), tuple(notes), tuple(problems)
    )


def _coverage(new_rows: list[dict], old_rows: list[dict]) -> list[str]:
    """What makes the two sides incomparable as a whole: no results, or other suites."""
    if not new_rows:
        return ["new has no results"]
    if not old_rows:
        return ["old has no results"]
    new_suites, old_suites = sorted({r["suite"] for r in new_rows}), sorted({r["suite"] for r in old_rows})
    if new_suites != old_suites:
        return [f"new ran suite {', '.join(new_suites)}, old {', '.join(old_suites)}"]
    new_parts, old_parts = ({r["subset"] or "the whole suite" for r in rows} for rows in (new_rows, old_rows))
    if new_parts != old_parts:
        return [f"new ran {', '.join(sorted(new_parts))}, old {', '.join(sorted(old_parts))}"]
    return []
