"""The Ray executor on a real local Ray instance gives the local executor's numbers."""

from test_runner_fixtures import finished_records, reference_run

from openin_bench.agents.registry import resolve_agents
from openin_bench.runner.run import run_suite


def test_ray_executor_matches_local(tmp_path, monkeypatch):
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")
    import ray

    ray.init(num_cpus=2, include_dashboard=False)
    try:
        summary = run_suite("smoke-v0", resolve_agents("oracle,random"), tmp_path / "ray", executor="ray", workers=2)
        assert ray.is_initialized()  # the runner leaves a Ray it did not start running
    finally:
        ray.shutdown()
    assert (summary.total, summary.ran, summary.failed) == (8, 8, 0)
    assert finished_records(tmp_path / "ray") == finished_records(reference_run()[0])
