"""Episode metrics: pure functions over ``GoalRecord`` / ``EpisodeRecord`` or a per-goal table (no I/O).

Definitions are DESIGN.md section 4. ``GoalRecord.index`` is 0-based; every reported index
(``SR(i)``, ``Tasks_SR(i)``, ``SPL(i)``, the keys of the ``*_by_index`` dicts, the ``goal`` column
of a goal table) is 1-based like the paper. Rates pool goals: ``SR`` is successful goals / all
goals, ``SR(i)`` is over the sequences that have an i-th goal. A goal of a job that crashed
(failure ``error``) counts as failed with SPL 0 and has no step count. Every metric is a ratio of
per-sequence sums (pandas), which is what lets ``bootstrap_summary`` resample whole sequences with
one matrix product.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from openin_bench.types import EpisodeRecord, GoalRecord
from openin_bench.vocab import KINDS, MAX_GOALS, MODALITIES

ERROR = "error"  # the failure cause of every goal of a job that crashed
FAILURES = ("wrong_instance", "stopped_elsewhere", "out_of_steps", "never_seen", ERROR)
REPORTED_INDICES = range(1, MAX_GOALS + 1)
GOAL_COLUMNS = ("sequence", "goal", "kind", "modality", "success", "spl", "steps", "failure")


def spl(record: GoalRecord) -> float:
    """Success weighted by path length: ``S * l / max(p, l)``; ``l == 0`` gives ``S``."""
    if not record.success:
        return 0.0
    l, p = record.shortest_length, record.path_length
    if l <= 0:
        return 1.0
    return min(1.0, max(0.0, l / max(p, l)))


def goal_columns(episodes: Sequence[EpisodeRecord]) -> dict[str, np.ndarray]:
    """``goal_table``'s columns as arrays (what the summaries read; cheaper than a DataFrame)."""
    goals = [(n, g) for n, ep in enumerate(episodes) for g in ep.goals]
    return {
        "sequence": np.array([n for n, _ in goals], dtype=int),
        "goal": np.array([g.index + 1 for _, g in goals], dtype=int),
        "kind": np.array([g.kind for _, g in goals], dtype=object),
        "modality": np.array([g.modality for _, g in goals], dtype=object),
        "success": np.array([bool(g.success) for _, g in goals], dtype=bool),
        "spl": np.array([spl(g) for _, g in goals], dtype=float),
        "steps": np.array([math.nan if g.failure == ERROR else g.steps for _, g in goals], dtype=float),
        "failure": np.array([g.failure for _, g in goals], dtype=object),
    }


def goal_table(episodes: Sequence[EpisodeRecord]) -> pd.DataFrame:
    """One row per goal: ``sequence`` (the episode's position in ``episodes``), ``goal`` (1-based),
    kind, modality, success, spl, steps (NaN for an errored goal), failure."""
    return pd.DataFrame(goal_columns(episodes), columns=list(GOAL_COLUMNS))


def _summary_keys(indices) -> list[str]:
    """The fixed report keys (NaN when undefined) plus any longer-sequence indices present."""
    indices = sorted(set(REPORTED_INDICES) | {int(i) for i in indices})
    keys = ["SR", "SPL", "mean_steps"]
    keys += [f"{m}({i})" for m in ("SR", "Tasks_SR", "SPL") for i in indices]
    keys += [f"{m}[{g}]" for g in KINDS + MODALITIES for m in ("SR", "SPL")]
    return keys + [f"fail[{c}]" for c in FAILURES]


def sequence_terms(
    goals, sequence: str = "sequence", sequences: Sequence | None = None
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(numerators, denominators) arrays of shape (sequence, key) and the keys: every summary key
    summed per sequence (rows sorted, or in the order of ``sequences``, which may hold sequences
    without goals), each sequence's goals in index order (sums are sequential, as a hand sum is).
    ``goals``: a goal table or its columns (``goal_columns``)."""
    column = {c: np.asarray(goals[c]) for c in (sequence,) + GOAL_COLUMNS[1:]}
    rows = sorted(set(column[sequence].tolist())) if sequences is None else list(sequences)
    position = {r: k for k, r in enumerate(rows)}
    row = np.array([position[r] for r in column[sequence].tolist()], dtype=int)
    goal = column["goal"].astype(int)
    order = np.lexsort((goal, row))
    row, goal = row[order], goal[order]
    s, v, steps = (column[c].astype(float)[order] for c in ("success", "spl", "steps"))
    kind, modality, failure = (column[c][order] for c in ("kind", "modality", "failure"))
    keys = _summary_keys(np.unique(goal))
    col = {k: j for j, k in enumerate(keys)}
    num, den = np.zeros((len(rows), len(keys))), np.zeros((len(rows), len(keys)))

    def add(names, values: np.ndarray) -> None:
        j = np.array([col[n] for n in names], dtype=int) if len(values) else np.zeros(0, int)
        ok = ~np.isnan(values)
        np.add.at(num, (row[ok], j[ok]), values[ok])
        np.add.at(den, (row[ok], j[ok]), 1.0)

    index = [f"({i})" for i in goal]
    groups = [f"[{k}]" for k in kind], [f"[{m}]" for m in modality]
    for metric, values in (("SR", s), ("SPL", v)):
        add([metric] * len(s), values)
        add([metric + i for i in index], values)
        for group in groups:
            add([metric + g for g in group], values)
    add(["Tasks_SR" + i for i in index], _all_ok_so_far(row, s))
    add(["mean_steps"] * len(s), steps)
    for c in FAILURES:
        add([f"fail[{c}]"] * len(s), (failure == c).astype(float))
    return num, den, keys


def _all_ok_so_far(row: np.ndarray, success: np.ndarray) -> np.ndarray:
    """Per goal (sorted by sequence, then index): 1.0 if it and every earlier goal of its sequence succeeded."""
    failed = np.cumsum(1.0 - success)
    starts = np.flatnonzero(np.r_[True, row[1:] != row[:-1]]) if len(row) else np.zeros(0, int)
    before = np.repeat((failed - (1.0 - success))[starts], np.diff(np.r_[starts, len(row)]))
    return (failed - before == 0).astype(float)


def _ratios(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), math.nan)


def _total(terms: np.ndarray) -> np.ndarray:
    """Column sums over sequences, added in sequence order."""
    return np.cumsum(terms, axis=0)[-1] if len(terms) else np.zeros(terms.shape[1])


def summarize_table(goals, sequence: str = "sequence", sequences: Sequence | None = None) -> dict:
    """``summarize`` of a goal table (``goal_table``'s columns; ``sequence`` names the sequence column)."""
    num, den, keys = sequence_terms(goals, sequence, sequences)
    out = dict(zip(keys, _ratios(_total(num), _total(den)).tolist()))
    out["episodes"] = float(len(num))
    out["goals"] = float(len(goals["goal"]))
    return out


def bootstrap_table(
    goals,
    sequence: str = "sequence",
    sequences: Sequence | None = None,
    n_resamples: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> dict[str, tuple[float, float]]:
    """``bootstrap_summary`` of a goal table: per-sequence sums times a resample-count matrix."""
    num, den, keys = sequence_terms(goals, sequence, sequences)
    if len(num) == 0:
        return {k: (math.nan, math.nan) for k in keys}
    stats = _resampled(num, den, _weights(_draws(len(num), n_resamples, seed), len(num)))
    return {k: _percentiles(stats[:, j], level) for j, k in enumerate(keys)}


def _resampled(num: np.ndarray, den: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(resample, key) ratio metrics of the resamples that ``weights`` (resample, sequence) describe."""
    return _ratios(weights @ num, weights @ den)


def paired_difference(
    a: Sequence[EpisodeRecord],
    b: Sequence[EpisodeRecord],
    metrics: Sequence[str] = ("SR", "SPL"),
    n_resamples: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> dict[str, tuple[float, float, float]]:
    """``metric(a) - metric(b)`` over the sequences both agents ran, with a paired percentile-bootstrap
    interval: (difference, low, high) per metric.

    Each resample draws the same sequences for both agents, so what makes a sequence hard for
    both cancels and two close agents can separate where their own intervals overlap. Sequences
    are matched by ``episode_id``; metrics are names of ``summarize`` (``"SR"``, ``"SPL(3)"``, ...).
    An unknown metric or no shared sequence gives NaN.
    """
    by_a, by_b = ({ep.episode_id: ep for ep in side} for side in (a, b))
    shared = sorted(by_a.keys() & by_b.keys())
    nan = (math.nan, math.nan, math.nan)
    if not shared:
        return {m: nan for m in metrics}
    weights = _weights(_draws(len(shared), n_resamples, seed), len(shared))
    sides = []
    for by in (by_a, by_b):
        num, den, keys = sequence_terms(goal_columns([by[i] for i in shared]), sequences=range(len(shared)))
        sides.append((dict(zip(keys, _ratios(_total(num), _total(den)))), _resampled(num, den, weights), keys))
    (total_a, stats_a, keys_a), (total_b, stats_b, keys_b) = sides
    out = {}
    for m in metrics:
        if m in total_a and m in total_b:
            diffs = stats_a[:, keys_a.index(m)] - stats_b[:, keys_b.index(m)]
            out[m] = (float(total_a[m] - total_b[m]), *_percentiles(diffs, level))
    return {m: out.get(m, nan) for m in metrics}


def summarize(episodes: Sequence[EpisodeRecord]) -> dict[str, float]:
    """One flat dict: SR, SPL, mean_steps, SR(i), Tasks_SR(i), SPL(i), SR[group], SPL[group],
    fail[cause] (fraction of goals), episodes, goals."""
    return summarize_table(goal_columns(episodes), sequences=range(len(episodes)))


def bootstrap_summary(
    episodes: Sequence[EpisodeRecord], n_resamples: int = 1000, seed: int = 0, level: float = 0.95
) -> dict[str, tuple[float, float]]:
    """Percentile-bootstrap interval of every ratio metric of ``summarize`` (all but the counts
    ``episodes`` and ``goals``), resampling whole sequences; NaN intervals for no sequences."""
    return bootstrap_table(
        goal_columns(episodes), sequences=range(len(episodes)), n_resamples=n_resamples, seed=seed, level=level
    )


def _indexed(episodes: Sequence[EpisodeRecord], metric: str) -> dict[int, float]:
    table = goal_columns(episodes)
    present = sorted(set(table["goal"].tolist()))
    summary = summarize_table(table, sequences=range(len(episodes)))
    return {i: summary[f"{metric}({i})"] for i in present}


def sr_by_index(episodes: Sequence[EpisodeRecord]) -> dict[int, float]:
    """SR(i): success rate of the i-th goal over sequences that have one (1-based keys)."""
    return _indexed(episodes, "SR")


def tasks_sr(episodes: Sequence[EpisodeRecord]) -> dict[int, float]:
    """Tasks_SR(i): fraction of sequences with >= i goals whose goals 1..i all succeeded."""
    return _indexed(episodes, "Tasks_SR")


def spl_by_index(episodes: Sequence[EpisodeRecord]) -> dict[int, float]:
    return _indexed(episodes, "SPL")


def success_rate(episodes: Sequence[EpisodeRecord]) -> float:
    return summarize(episodes)["SR"]


def mean_spl(episodes: Sequence[EpisodeRecord]) -> float:
    return summarize(episodes)["SPL"]


def mean_steps(episodes: Sequence[EpisodeRecord]) -> float:
    return summarize(episodes)["mean_steps"]


def _by_group(episodes: Sequence[EpisodeRecord], column: str, groups: tuple[str, ...]) -> dict[str, dict[str, float]]:
    table = goal_columns(episodes)
    summary = summarize_table(table, sequences=range(len(episodes)))
    counts = Counter(table[column].tolist())
    return {
        g: {"SR": summary[f"SR[{g}]"], "SPL": summary[f"SPL[{g}]"], "goals": float(counts[g])}
        for g in groups
        if g in counts
    }


def by_kind(episodes: Sequence[EpisodeRecord]) -> dict[str, dict[str, float]]:
    """{kind: {"SR", "SPL", "goals"}} for the instruction types present."""
    return _by_group(episodes, "kind", KINDS)


def by_modality(episodes: Sequence[EpisodeRecord]) -> dict[str, dict[str, float]]:
    """{modality: {"SR", "SPL", "goals"}} for the goal modalities present."""
    return _by_group(episodes, "modality", MODALITIES)


def failure_counts(episodes: Sequence[EpisodeRecord]) -> dict[str, int]:
    """Number of failed goals per cause (every known cause listed, 0 if absent)."""
    counts = Counter(goal_columns(episodes)["failure"].tolist())
    return {c: counts[c] for c in FAILURES}


def _draws(n: int, n_resamples: int, seed: int) -> np.ndarray:
    """(n_resamples, n) episode indices drawn with replacement."""
    return np.random.default_rng(seed).integers(0, n, size=(n_resamples, n))


def _weights(draws: np.ndarray, n: int) -> np.ndarray:
    """(n_resamples, n) how often each episode occurs in each resample."""
    rows = np.arange(draws.shape[0])[:, None] * n
    return np.bincount((rows + draws).ravel(), minlength=draws.size).reshape(draws.shape).astype(float)


def _percentiles(stats: np.ndarray, level: float) -> tuple[float, float]:
    stats = stats[np.isfinite(stats)]
    if stats.size == 0:
        return math.nan, math.nan
    low, high = np.percentile(stats, [50 * (1 - level), 50 * (1 + level)])
    return float(low), float(high)


def bootstrap_ci(
    episodes: Sequence[EpisodeRecord],
    statistic: Callable[[list[EpisodeRecord]], float] | str,
    n_resamples: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile-bootstrap interval resampling whole sequences with replacement.

    ``statistic`` is a function of a list of episodes (called once per resample), or a ratio key
    of ``summarize`` such as ``"SR(3)"`` (vectorised: much faster). Both draw the same resamples
    for a seed, so they agree on the same metric. Resamples where the statistic is undefined
    (NaN) are dropped.
    """
    if isinstance(statistic, str):
        return bootstrap_summary(episodes, n_resamples, seed, level)[statistic]
    eps = list(episodes)
    if not eps:
        return math.nan, math.nan
    draws = _draws(len(eps), n_resamples, seed)
    stats = np.array([statistic([eps[i] for i in row]) for row in draws], dtype=float)
    return _percentiles(stats, level)
