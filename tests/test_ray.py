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


def test_the_ray_pool_keeps_the_runs_signal_handlers(monkeypatch):
    """``ray.init`` installs a SIGTERM handler that exits with 15; the run's own (one line, exit 143) must stay."""
    import signal

    from openin_bench.runner.ray_pool import RayPool

    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")

    def ours(signum, frame):  # pragma: no cover - never called
        raise AssertionError

    before = {s: signal.signal(s, ours) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        pool = RayPool(1, "smoke-v0", None)
        try:
            assert signal.getsignal(signal.SIGTERM) is ours and signal.getsignal(signal.SIGINT) is ours
        finally:
            pool.close()
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
