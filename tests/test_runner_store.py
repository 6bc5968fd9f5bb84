"""Results store, job ids and seeds, scene scheduling: real files, no simulator."""

import json

import pytest
from test_runner_fixtures import job, record, write_run

from openin_bench.agents.registry import AgentConfig
from openin_bench.runner.jobs import episode_seed, job_id, make_jobs
from openin_bench.runner.schedule import SceneScheduler
from openin_bench.runner.store import ResultsError, ResultStore, ResultsWarning

ORACLE, RANDOM = AgentConfig("oracle", "oracle", {}), AgentConfig("random", "random", {"stop_prob": 0.01})


def test_append_and_read_back(tmp_path):
    write_run(
        tmp_path,
        [
            (ORACLE, "scene_1/00", record("scene_1/00", [True, True]), True),
            (RANDOM, "scene_1/00", record("scene_1/00", [False, True]), False),
        ],
    )
    lines = ResultStore(tmp_path).lines()
    assert [(x["agent_label"], x["status"], x["privileged"]) for x in lines] == [
        ("oracle", "ok", True),
        ("random", "ok", False),
    ]
    assert lines[0]["record"]["goals"][0]["trajectory"] == [[0.0, 0.0], [0.5, 0.5]]
    assert {
        "job_id",
        "episode_id",
        "scene_id",
        "agent_name",
        "agent_params",
        "agent_hash",
        "episode_seed",
        "suite",
        "suite_version",
        "seed",
        "package_version",
        "git_sha",
        "timing",
        "worker",
    } <= set(lines[0])


def test_torn_last_line_is_ignored_then_cut(tmp_path):
    write_run(tmp_path, [(ORACLE, "scene_1/00", record("scene_1/00", [True]), True)])
    store = ResultStore(tmp_path)
    whole = store.path.read_bytes()
    with open(store.path, "ab") as f:  # what SIGKILL in the middle of a write leaves
        f.write(whole[: len(whole) // 2])
    with pytest.warns(ResultsWarning, match=r"episodes.jsonl: line 2: incomplete .*; set aside"):
        assert len(store.lines()) == 1
    write_run(tmp_path, [(ORACLE, "scene_1/01", record("scene_1/01", [True]), True)])
    raw = store.path.read_bytes()
    assert raw.endswith(b"\n") and [json.loads(x)["episode_id"] for x in raw.splitlines()] == [
        "scene_1/00",
        "scene_1/01",
    ]


def test_view_first_success_wins_and_errors_are_not_finished(tmp_path):
    write_run(
        tmp_path,
        [
            (ORACLE, "scene_1/00", "Traceback ...\nRuntimeError: boom", True),
            (ORACLE, "scene_1/00", record("scene_1/00", [True]), True),
            (ORACLE, "scene_1/00", record("scene_1/00", [False]), True),
            (ORACLE, "scene_1/01", "Traceback ...\nRuntimeError: boom", True),
        ],
    )
    store = ResultStore(tmp_path)
    view = store.view()
    ok, failed = job(ORACLE, "scene_1/00").id, job(ORACLE, "scene_1/01").id
    assert view[ok]["record"]["goals"][0]["success"] is True
    assert view[failed]["status"] == "error" and "boom" in view[failed]["error"]
    assert store.finished() == {ok}


def test_one_writer_at_a_time(tmp_path):
    store = ResultStore(tmp_path)
    with store.writer():
        with pytest.raises(ResultsError, match="another run"):
            with store.writer():
                pass


def test_job_ids_and_seeds_are_stable_functions_of_their_inputs():
    jid = job_id("smoke-v0", 0, ORACLE.hash, "scene_1/00", 0)
    assert jid == job_id("smoke-v0", 0, ORACLE.hash, "scene_1/00", 0) and len(jid) == 16
    assert (
        len(
            {
                jid,
                job_id("smoke-v0", 1, ORACLE.hash, "scene_1/00", 0),
                job_id("smoke-v0", 0, RANDOM.hash, "scene_1/00", 0),
                job_id("smoke-v0", 0, ORACLE.hash, "scene_1/01", 0),
                job_id("smoke-v0", 0, ORACLE.hash, "scene_1/00", 1),
            }
        )
        == 5
    )
    assert episode_seed(0, jid) == episode_seed(0, jid) != episode_seed(1, jid)
    assert job(ORACLE, "scene_1/00").seed == episode_seed(0, job(ORACLE, "scene_1/00").id)


def test_scheduler_keeps_workers_on_their_scene_and_hands_out_each_job_once():
    episodes = [job(ORACLE, f"scene_{s}/{k:02d}").episode for s in (1, 2) for k in range(3)]
    jobs = make_jobs("smoke-v0", 0, episodes, [ORACLE, RANDOM], 0)
    scheduler = SceneScheduler(jobs)
    taken: dict[int, list] = {0: [], 1: []}
    while True:
        progressed = False
        for slot in (0, 1):
            j = scheduler.next_for(slot)
            if j is not None:
                taken[slot].append(j)
                progressed = True
        if not progressed:
            break
    assert sorted(j.id for js in taken.values() for j in js) == sorted(j.id for j in jobs)
    assert [{j.episode.scene_id for j in js} for js in taken.values()] == [{"scene_1"}, {"scene_2"}]


def test_scheduler_shares_a_single_scene_between_workers():
    episodes = [job(ORACLE, f"scene_1/{k:02d}").episode for k in range(4)]
    scheduler = SceneScheduler(make_jobs("smoke-v0", 0, episodes, [ORACLE], 0))
    assert scheduler.next_for(0) is not None and scheduler.next_for(1) is not None


def test_a_run_ends_on_its_shortest_jobs():
    """Longest first, with times learnt from results: the last worker waits no longer than the shortest job
    (taken in queue order, a long job last leaves the other worker idle for most of it)."""
    from openin_bench.runner.schedule import ClockPool, execute

    slow = AgentConfig("vlfm", "vlfm", {})
    episodes = [job(ORACLE, f"scene_1/{k:02d}").episode for k in range(7)]
    jobs = make_jobs("smoke-v0", 0, episodes, [ORACLE, RANDOM, slow], 0)
    seconds = {"oracle": 1.0, "random": 4.0, "vlfm": 10.0}
    pool = ClockPool(2, lambda j: seconds[j.agent.label])
    done = [j.id for j, _ in execute(jobs, pool)]
    assert sorted(done) == sorted(j.id for j in jobs)
    total = sum(seconds[j.agent.label] for j in jobs)
    # each slot is busy from 0 until its queue runs dry, so the other one idles 2 x end - total
    assert 2 * pool.now - total <= seconds["oracle"]


def test_the_simulated_wall_time_is_the_schedulers_not_the_even_split():
    """Three 1 s jobs on 2 workers end after 2 s (the even split would say 1.5 s); the wall is the
    run's on a virtual clock, so the tail of the last jobs counts."""
    from openin_bench.runner.schedule import simulated_wall_s

    jobs = make_jobs("smoke-v0", 0, [job(ORACLE, f"scene_1/{k:02d}").episode for k in range(3)], [ORACLE], 0)
    assert simulated_wall_s(jobs, 2, lambda j: 1.0) == 2.0
    assert simulated_wall_s(jobs, 1, lambda j: 1.0) == 3.0
    assert simulated_wall_s(jobs, 3, lambda j: 1.0) == 1.0
