"""Paired differences between the agents of one run: they share their episodes, so each is compared
with a reference agent by a paired bootstrap over sequences (``metrics.paired_difference``)."""

from __future__ import annotations

from ..metrics import mean_spl, paired_difference
from .results import AgentRun
from .store import ResultsError

METRICS = ("SR", "SPL")


def paired_rows(runs: list[AgentRun], reference: str | None = None, n_resamples: int = 1000) -> list[dict]:
    """One row per non-privileged agent other than the reference (default: the one with the highest
    mean SPL): shared sequences, then per metric the difference agent - reference, its 95 % interval
    and whether that interval excludes 0. Empty when the run has fewer than two such agents."""
    agents = [r for r in runs if not r.privileged]
    if reference is None:
        if len(agents) < 2:
            return []
        reference = max(agents, key=lambda r: mean_spl(r.records)).label
    by_label = {r.label: r for r in runs}
    if reference not in by_label:
        raise ResultsError(f"no agent {reference!r} in this run (agents: {', '.join(by_label)})")
    ref = by_label[reference]
    shared_ids = {ep.episode_id for ep in ref.records}
    rows = []
    for run in agents:
        if run.label == reference:
            continue
        row = {
            "agent": run.label,
            "reference": reference,
            "sequences": len(shared_ids & {ep.episode_id for ep in run.records}),
        }
        for metric, (diff, lo, hi) in paired_difference(run.records, ref.records, METRICS, n_resamples).items():
            row |= {
                f"d{metric}": diff,
                f"d{metric}_lo": lo,
                f"d{metric}_hi": hi,
                f"d{metric}_excludes_0": bool(lo > 0 or hi < 0),
            }
        rows.append(row)
    return rows
