"""Paired differences between the agents of one run (runner.paired, the `paired` command, the report)."""

import pytest

from openin_bench.runner.paired import paired_rows
from openin_bench.runner.results import AgentRun
from openin_bench.runner.store import ResultsError
from test_metrics import episode


def run(label, solved_of, privileged=False):
    """20 sequences of 5 goals; sequence i has ``solved_of(i)`` first goals solved."""
    records = [episode(f"e{i:02d}", [k < solved_of(i) for k in range(5)], "text") for i in range(20)]
    return AgentRun("s", 1, label, label, privileged, records)


def test_every_agent_against_the_best_by_spl_and_the_separation_flag():
    runs = [
        run("oracle", lambda i: 5, privileged=True),
        run("strong", lambda i: i % 5 + 1),
        run("weak", lambda i: i % 5),
        run("same", lambda i: i % 5 + 1),
    ]
    rows = {r["agent"]: r for r in paired_rows(runs)}
    assert set(rows) == {"weak", "same"} and rows["weak"]["reference"] == "strong"  # the oracle is no reference
    assert rows["weak"]["dSR"] == pytest.approx(-0.2) and rows["weak"]["dSR_excludes_0"]
    assert rows["same"]["dSR"] == 0 and not rows["same"]["dSR_excludes_0"]
    assert rows["weak"]["sequences"] == 20
    assert [r["agent"] for r in paired_rows(runs, "weak")] == ["strong", "same"]


def test_unknown_reference_and_a_lone_agent():
    with pytest.raises(ResultsError, match="no agent 'nobody'"):
        paired_rows([run("a", lambda i: 1), run("b", lambda i: 2)], "nobody")
    assert paired_rows([run("a", lambda i: 1)]) == []
