"""Episode metrics: pure functions over ``GoalRecord`` / ``EpisodeRecord`` (no I/O).

Definitions are DESIGN.md section 4. ``GoalRecord.index`` is 0-based; every reported index
(``SR(i)``, ``Tasks_SR(i)``, ``SPL(i)``, the keys of the ``*_by_index`` dicts) is 1-based like the
paper. Rates pool goals: ``SR`` is successful goals / all goals, ``SR(i)`` is over the sequences
that have an i-th goal. Every metric is a ratio of per-episode sums, which is what lets
``bootstrap_ci`` resample whole sequences with one matrix product.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Sequence

import numpy as np

from openin_bench.types import EpisodeRecord, GoalRecord
from openin_bench.vocab import KINDS, MAX_GOALS, MODALITIES

FAILURES = ("wrong_instance", "stopped_elsewhere", "out_of_steps", "never_seen")
REPORTED_INDICES = range(1, MAX_GOALS + 1)

Key = tuple[str, object]  # (metric, group): group None (overall), int (1-based index) or str


def spl(record: GoalRecord) -> float:
    """Success weighted by path length: ``S * l / max(p, l)``; ``l == 0`` gives ``S``."""
    if not record.success:
        return 0.0
    l, p = record.shortest_length, record.path_length
    if l <= 0:
        return 1.0
    return min(1.0, max(0.0, l / max(p, l)))


def _episode_terms(episode: EpisodeRecord) -> dict[Key, tuple[float, float]]:
    """(numerator, denominator) of every metric for one sequence."""
    terms: dict[Key, list[float]] = defaultdict(lambda: [0.0, 0.0])

    def add(key: Key, value: float) -> None:
        terms[key][0] += value
        terms[key][1] += 1

    all_ok = True
    for g in sorted(episode.goals, key=lambda g: g.index):
        s, v, i = float(g.success), spl(g), g.index + 1
        all_ok = all_ok and g.success
        for group in (None, i, g.kind, g.modality):
            add(("SR", group), s)
            add(("SPL", group), v)
        add(("Tasks_SR", i), float(all_ok))
        add(("steps", None), g.steps)
        for cause in FAILURES:
            add(("fail", cause), float(g.failure == cause))
    return {k: (n, d) for k, (n, d) in terms.items()}


def _totals(episodes: Sequence[EpisodeRecord]) -> dict[Key, tuple[float, float]]:
    totals: dict[Key, list[float]] = defaultdict(lambda: [0.0, 0.0])
    for ep in episodes:
        for key, (n, d) in _episode_terms(ep).items():
            totals[key][0] += n
            totals[key][1] += d
    return {k: (n, d) for k, (n, d) in totals.items()}


def _ratio(totals: dict[Key, tuple[float, float]], key: Key) -> float:
    n, d = totals.get(key, (0.0, 0.0))
    return n / d if d else math.nan


def _indexed(episodes: Sequence[EpisodeRecord], metric: str) -> dict[int, float]:
    totals = _totals(episodes)
    return dict(sorted((k[1], _ratio(totals, k)) for k in totals if k[0] == metric and isinstance(k[1], int)))


def sr_by_index(episodes: Sequence[EpisodeRecord]) -> dict[int, float]:
    """SR(i): success rate of the i-th goal over sequences that have one (1-based keys)."""
    return _indexed(episodes, "SR")


def tasks_sr(episodes: Sequence[EpisodeRecord]) -> dict[int, float]:
    """Tasks_SR(i): fraction of sequences with >= i goals whose goals 1..i all succeeded."""
    return _indexed(episodes, "Tasks_SR")


def spl_by_index(episodes: Sequence[EpisodeRecord]) -> dict[int, float]:
    return _indexed(episodes, "SPL")


def success_rate(episodes: Sequence[EpisodeRecord]) -> float:
    return _ratio(_totals(episodes), ("SR", None))


def mean_spl(episodes: Sequence[EpisodeRecord]) -> float:
    return _ratio(_totals(episodes), ("SPL", None))


def mean_steps(episodes: Sequence[EpisodeRecord]) -> float:
    return _ratio(_totals(episodes), ("steps", None))


def _by_group(episodes: Sequence[EpisodeRecord], groups: tuple[str, ...]) -> dict[str, dict[str, float]]:
    totals = _totals(episodes)
    return {
        g: {"SR": _ratio(totals, ("SR", g)), "SPL": _ratio(totals, ("SPL", g)), "goals": totals[("SR", g)][1]}
        for g in groups
        if ("SR", g) in totals
    }


def by_kind(episodes: Sequence[EpisodeRecord]) -> dict[str, dict[str, float]]:
    """{kind: {"SR", "SPL", "goals"}} for the instruction types present."""
    return _by_group(episodes, KINDS)


def by_modality(episodes: Sequence[EpisodeRecord]) -> dict[str, dict[str, float]]:
    """{modality: {"SR", "SPL", "goals"}} for the goal modalities present."""
    return _by_group(episodes, MODALITIES)


def failure_counts(episodes: Sequence[EpisodeRecord]) -> dict[str, int]:
    """Number of failed goals per cause (every known cause listed, 0 if absent)."""
    totals = _totals(episodes)
    return {c: int(totals.get(("fail", c), (0.0, 0.0))[0]) for c in FAILURES}


def _name(key: Key) -> str:
    metric, group = key
    if metric == "steps":
        return "mean_steps"
    if group is None:
        return metric
    return f"{metric}({group})" if isinstance(group, int) else f"{metric}[{group}]"


def _summary_keys(totals: dict[Key, tuple[float, float]]) -> list[Key]:
    """The fixed report keys (NaN when undefined) plus any longer-sequence indices present."""
    indices = sorted(set(REPORTED_INDICES) | {g for _, g in totals if isinstance(g, int)})
    keys: list[Key] = [("SR", None), ("SPL", None), ("steps", None)]
    keys += [(m, i) for m in ("SR", "Tasks_SR", "SPL") for i in indices]
    keys += [(m, g) for g in KINDS + MODALITIES for m in ("SR", "SPL")]
    keys += [("fail", c) for c in FAILURES]
    return keys


def summarize(episodes: Sequence[EpisodeRecord]) -> dict[str, float]:
    """One flat dict: SR, SPL, mean_steps, SR(i), Tasks_SR(i), SPL(i), SR[group], SPL[group],
    fail[cause] (fraction of goals), episodes, goals."""
    totals = _totals(episodes)
    out = {_name(k): _ratio(totals, k) for k in _summary_keys(totals)}
    out["episodes"] = float(len(episodes))
    out["goals"] = float(sum(len(ep.goals) for ep in episodes))
    return out


def _draws(n: int, n_resamples: int, seed: int) -> np.ndarray:
    """(n_resamples, n) episode indices drawn with replacement."""
    return np.random.default_rng(seed).integers(0, n, size=(n_resamples, n))


def _weights(draws: np.ndarray, n: int) -> np.ndarray:
    """(n_resamples, n) how often each episode occurs in each resample."""
    rows = np.arange(draws.shape[0])[:, None] * n
    return np.bincount((rows + draws).ravel(), minlength=draws.size).reshape(draws.shape).astype(float)


def bootstrap_summary(
    episodes: Sequence[EpisodeRecord], n_resamples: int = 1000, seed: int = 0, level: float = 0.95
) -> dict[str, tuple[float, float]]:
    """Percentile-bootstrap interval of every ratio metric of ``summarize`` (all but the counts
    ``episodes`` and ``goals``), vectorised: per-episode sums times a resample-count matrix."""
    keys = _summary_keys(_totals(episodes))
    weights = _weights(_draws(len(episodes), n_resamples, seed), len(episodes))
    stats = _resampled(episodes, keys, weights)
    return {_name(k): _percentiles(stats[:, j], level) for j, k in enumerate(keys)}


def _resampled(episodes: Sequence[EpisodeRecord], keys: list[Key], weights: np.ndarray) -> np.ndarray:
    """(resample, key) ratio metrics of the resamples that ``weights`` (resample, episode) describe."""
    terms = [_episode_terms(ep) for ep in episodes]
    sums = np.array([[t.get(k, (0.0, 0.0)) for k in keys] for t in terms], dtype=float).reshape(len(terms), len(keys), 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (weights @ sums[:, :, 0]) / (weights @ sums[:, :, 1])


def paired_difference(
    a: Sequence[EpisodeRecord], b: Sequence[EpisodeRecord], metrics: Sequence[str] = ("SR", "SPL"),
    n_resamples: int = 1000, seed: int = 0, level: float = 0.95,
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
    eps_a, eps_b = [by_a[i] for i in shared], [by_b[i] for i in shared]
    names = {_name(k): k for k in {*_totals(eps_a), *_totals(eps_b)}}
    nan = (math.nan, math.nan, math.nan)
    keys = [names[m] for m in metrics if m in names]
    if not shared or not keys:
        return {m: nan for m in metrics}
    weights = _weights(_draws(len(shared), n_resamples, seed), len(shared))
    diffs = _resampled(eps_a, keys, weights) - _resampled(eps_b, keys, weights)
    totals_a, totals_b = _totals(eps_a), _totals(eps_b)
    out = {}
    for j, key in enumerate(keys):
        out[_name(key)] = (_ratio(totals_a, key) - _ratio(totals_b, key), *_percentiles(diffs[:, j], level))
    return {m: out.get(m, nan) for m in metrics}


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
    of ``summarize`` such as ``"SR(3)"`` (vectorised: ~100x faster). Both draw the same resamples
    for a seed, so they agree on the same metric. Resamples where the statistic is undefined
    (NaN) are dropped.
    """
    if isinstance(statistic, str):
        return bootstrap_summary(episodes, n_resamples, seed, level)[statistic]
    eps = list(episodes)
    draws = _draws(len(eps), n_resamples, seed)
    stats = np.array([statistic([eps[i] for i in row]) for row in draws], dtype=float)
    return _percentiles(stats, level)
