"""Metrics on hand-computed records."""

import math

import pytest

from openin_bench import metrics as m
from openin_bench.types import EpisodeRecord, GoalRecord, Pose2D

ORIGIN = Pose2D(0.0, 0.0, 0.0)
KIND_BY_INDEX = ("semantic", "instance", "demand", "semantic", "instance")


def goal(index, success, path=1.0, shortest=1.0, kind="semantic", modality="text", failure=None, steps=10):
    return GoalRecord(
        index,
        kind,
        modality,
        success,
        True,
        steps,
        path,
        shortest,
        None if success else (failure or "stopped_elsewhere"),
        ORIGIN,
        ORIGIN,
    )


def episode(name, outcomes, modality, failures=None, spl_first=(1.0, 1.0)):
    """outcomes: success per goal; goal i has kind KIND_BY_INDEX[i] and 10 * (i + 1) steps."""
    failures = failures or {}
    goals = []
    for i, ok in enumerate(outcomes):
        path, shortest = spl_first if i == 0 else (1.0, 1.0)
        goals.append(goal(i, ok, path, shortest, KIND_BY_INDEX[i], modality, failures.get(i), 10 * (i + 1)))
    return EpisodeRecord(name, "s0", tuple(goals))


@pytest.fixture
def eps():
    return [
        episode("e1", [True] * 5, "text", spl_first=(4.0, 2.0)),
        episode("e2", [True, False, True, True], "image", {1: "wrong_instance"}, spl_first=(3.0, 3.0)),
        episode("e3", [False, True, True, True, False], "both", {0: "never_seen", 4: "out_of_steps"}),
    ]


def test_spl_cases():
    assert m.spl(goal(0, True, path=4.0, shortest=2.0)) == 0.5
    assert m.spl(goal(0, True, path=2.5, shortest=3.0)) == 1.0  # p < l: clamped
    assert m.spl(goal(0, True, path=0.0, shortest=0.0)) == 1.0  # started inside
    assert m.spl(goal(0, False, path=0.0, shortest=0.0)) == 0.0
    assert m.spl(goal(0, False, path=2.0, shortest=2.0)) == 0.0


def test_sr_and_tasks_sr_by_index(eps):
    assert m.sr_by_index(eps) == pytest.approx({1: 2 / 3, 2: 2 / 3, 3: 1.0, 4: 1.0, 5: 1 / 2})
    # goal 5 exists in e1 and e3 only: Tasks_SR(5) = 1/2 > Tasks_SR(4) = 1/3
    assert m.tasks_sr(eps) == pytest.approx({1: 2 / 3, 2: 1 / 3, 3: 1 / 3, 4: 1 / 3, 5: 1 / 2})
    assert m.spl_by_index(eps)[1] == pytest.approx((0.5 + 1.0 + 0.0) / 3)
    assert m.success_rate(eps) == pytest.approx(11 / 14)
    assert m.mean_spl(eps) == pytest.approx((11 - 0.5) / 14)
    assert m.mean_steps(eps) == pytest.approx((150 + 100 + 150) / 14)


def test_breakdowns_and_failures(eps):
    kinds = m.by_kind(eps)
    assert {k: v["SR"] for k, v in kinds.items()} == pytest.approx(
        {"semantic": 5 / 6, "instance": 3 / 5, "demand": 1.0}
    )
    assert kinds["semantic"]["goals"] == 6
    assert kinds["semantic"]["SPL"] == pytest.approx((5 - 0.5) / 6)
    modalities = m.by_modality(eps)
    assert {k: v["SR"] for k, v in modalities.items()} == pytest.approx({"text": 1.0, "image": 3 / 4, "both": 3 / 5})
    assert set(m.by_modality(eps[:1])) == {"text"}
    assert m.failure_counts(eps) == {
        "wrong_instance": 1,
        "stopped_elsewhere": 0,
        "out_of_steps": 1,
        "never_seen": 1,
        "error": 0,
    }


def test_summarize_flat_keys_and_nan(eps):
    s = m.summarize(eps)
    assert s["SR"] == pytest.approx(11 / 14) and s["goals"] == 14 and s["episodes"] == 3
    assert s["SR(5)"] == 0.5 and s["Tasks_SR(2)"] == pytest.approx(1 / 3) and s["SPL(1)"] == pytest.approx(0.5)
    assert s["SR[instance]"] == pytest.approx(3 / 5) and s["SR[both]"] == pytest.approx(3 / 5)
    assert s["fail[never_seen]"] == pytest.approx(1 / 14)
    assert s["mean_steps"] == pytest.approx(400 / 14)
    short = m.summarize([eps[1]])
    assert math.isnan(short["SR(5)"]) and math.isnan(short["Tasks_SR(5)"]) and math.isnan(short["SR[text]"])
    assert short["SR(4)"] == 1.0
    assert set(short) == set(s)


def test_goal_order_in_record_does_not_matter(eps):
    shuffled = EpisodeRecord("e2", "s0", tuple(reversed(eps[1].goals)))
    assert m.tasks_sr([shuffled]) == m.tasks_sr([eps[1]])


def test_bootstrap_contains_estimate_and_is_deterministic(eps):
    data = eps * 4
    low, high = m.bootstrap_ci(data, m.success_rate, n_resamples=300, seed=1)
    assert low < m.success_rate(data) < high
    assert m.bootstrap_ci(data, m.success_rate, n_resamples=300, seed=1) == (low, high)
    assert m.bootstrap_ci(data, m.success_rate, n_resamples=300, seed=2) != (low, high)


def test_bootstrap_vectorised_path_matches_callable(eps):
    data = eps * 3
    for key, fn in [
        ("SR", m.success_rate),
        ("SPL(1)", lambda e: m.spl_by_index(e)[1]),
        ("Tasks_SR(5)", lambda e: m.tasks_sr(e).get(5, math.nan)),
    ]:
        assert m.bootstrap_ci(data, key, n_resamples=200, seed=3) == pytest.approx(
            m.bootstrap_ci(data, fn, n_resamples=200, seed=3), abs=1e-12
        )
    table = m.bootstrap_summary(data, n_resamples=200, seed=3)
    assert table["SR"] == m.bootstrap_ci(data, "SR", n_resamples=200, seed=3)
    assert "episodes" not in table and "SR[demand]" in table


def test_bootstrap_degenerate_for_identical_episodes(eps):
    same = [eps[1]] * 10
    low, high = m.bootstrap_ci(same, m.success_rate, n_resamples=200)
    assert low == high == pytest.approx(0.75)
    assert m.bootstrap_ci(same, "Tasks_SR(3)", n_resamples=200) == (0.0, 0.0)
    assert all(math.isnan(v) for v in m.bootstrap_ci(same, "SR(5)", n_resamples=50))


def test_paired_difference_separates_what_per_agent_intervals_cannot():
    """b fails one goal more than a in every sequence; sequences differ a lot in difficulty."""
    a, b = [], []
    for i in range(20):
        solved = i % 5  # 0..4 of 5 goals: hard and easy sequences alike for both agents
        a.append(episode(f"e{i}", [k <= solved for k in range(5)], "text"))
        b.append(episode(f"e{i}", [k < solved for k in range(5)], "text"))
    diff, low, high = m.paired_difference(a, b)["SR"]
    assert diff == pytest.approx(m.success_rate(a) - m.success_rate(b)) == pytest.approx(0.2)
    assert low == pytest.approx(0.2) and high == pytest.approx(0.2)  # the per-sequence difference never varies
    a_low, _ = m.bootstrap_ci(a, "SR")
    _, b_high = m.bootstrap_ci(b, "SR")
    assert a_low < b_high  # the unpaired intervals overlap
    assert m.paired_difference(a, b, seed=3) == m.paired_difference(a, b, seed=3)


def test_paired_difference_matches_sequences_by_id_and_handles_nothing_shared(eps):
    reordered = list(reversed(eps)) + [episode("only-here", [False] * 4, "text")]
    diff, low, high = m.paired_difference(eps, reordered, ("SR", "SPL(1)"))["SR"]
    assert (diff, low, high) == (0.0, 0.0, 0.0)
    other = [episode("x", [True] * 4, "text")]
    assert all(math.isnan(v) for v in m.paired_difference(eps, other)["SR"])
    assert all(math.isnan(v) for v in m.paired_difference(eps, eps, ("no-such-metric",))["no-such-metric"])


def test_no_records_give_nan_never_an_exception():
    s, ci = m.summarize([]), m.bootstrap_summary([])
    assert s["episodes"] == s["goals"] == 0 and math.isnan(s["SR"]) and math.isnan(s["SPL"])
    assert set(ci) == set(s) - {"episodes", "goals"} and all(
        math.isnan(lo) and math.isnan(hi) for lo, hi in ci.values()
    )
    assert all(math.isnan(v) for v in m.bootstrap_ci([], m.success_rate))


def test_an_errored_goal_fails_with_spl_0_and_no_steps(eps):
    crashed = EpisodeRecord("e4", "s0", (goal(0, False, failure="error", steps=0), goal(1, False, failure="error")))
    s = m.summarize(eps + [crashed])
    assert s["SR"] == pytest.approx(11 / 16) and s["SPL"] == pytest.approx((11 - 0.5) / 16)
    assert s["mean_steps"] == pytest.approx(400 / 14) and s["fail[error]"] == pytest.approx(2 / 16)
    assert s["Tasks_SR(1)"] == pytest.approx(2 / 4) and m.failure_counts([crashed])["error"] == 2
