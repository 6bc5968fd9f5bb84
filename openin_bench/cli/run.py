"""``openin-bench run ...``: one episode with one agent, or a whole suite (resumable)."""

from __future__ import annotations

from pathlib import Path

import typer

from .errors import user_errors
from .results import RESULTS

app = typer.Typer(no_args_is_help=True, help="Run an episode or a whole suite.")


@app.command("episode")
@user_errors
def run_episode_cmd(
    suite: str,
    episode_id: str,
    agent: str = typer.Option("oracle", help="agent or baseline"),
    seed: int = typer.Option(
        0, min=0, help="run seed, as run suite's: the episode's seed derives from it and the job, as there"
    ),
    video: Path = typer.Option(None, help="write an MP4 of the episode"),
):
    """Run one episode with one agent and print per-goal results: the record run suite makes of this
    agent and episode with the same run seed."""
    from ..agents.registry import AgentError, resolve_agents
    from ..env.rollout import make_env, run_episode
    from ..env.suite import load_suite
    from ..metrics import spl
    from ..runner.jobs import job_for
    from ..runner.preflight import preflight

    config = load_suite(suite)
    configs = resolve_agents(agent)
    if len(configs) != 1:
        raise AgentError(f"--agent {agent!r}: takes one agent, got {len(configs)} (`run suite --agents` runs several)")
    preflight(configs)
    (agent_config,) = configs
    env = make_env(config)
    episode = env.unwrapped.episode_by(episode_id)
    built = agent_config.build()
    recorder = None
    if video is not None:
        from ..fsutil import out_file
        from ..viz.video import EpisodeVideo

        out_file(video)
        recorder = EpisodeVideo(video, agent=built)
    job = job_for(config.name, config.version, agent_config, episode, seed)
    record = run_episode(env, built, episode, job.seed, on_step=recorder)
    if recorder is not None:
        recorder.close()
        typer.echo(f"video: {video}")
    for goal, rec in zip(episode.goals, record.goals):
        status = "success" if rec.success else f"fail ({rec.failure})"
        text = goal.instruction or "<image>"
        typer.echo(
            f"goal {rec.index + 1} [{rec.kind}/{rec.modality}] {text!r}: {status}, steps {rec.steps}, "
            f"path {rec.path_length:.2f} m, shortest {rec.shortest_length:.2f} m, SPL {spl(rec):.3f}"
        )


@app.command("suite")
@user_errors
def run_suite_cmd(
    suite: str = typer.Argument(..., help="suite name (smoke-v0, paper-v0) or YAML path"),
    agents: str = typer.Option("all", help="comma list of baselines / agent names, or all"),
    workers: int = typer.Option(None, min=1, help="parallel workers (local: 1; ray: cluster CPUs)"),
    executor: str = typer.Option("local", help="local | ray"),
    address: str = typer.Option(None, help="Ray cluster address (auto: join a running one)"),
    out: Path = typer.Option(None, help="run directory (default results/runs/<suite>)"),
    seed: int = typer.Option(0, min=0, help="run seed (episode seeds derive from it)"),
    sealed: bool = typer.Option(False, help="each agent in its own process, fed over a pipe"),
    pictures: int = typer.Option(
        1, min=0, help="episodes per scene whose agents' state pictures are saved (one PNG per goal)"
    ),
    shard: str = typer.Option(None, help="i/n: the i-th of n disjoint parts of the episodes (sorted by id)"),
    limit: str = typer.Option(None, help="N: only the first N episodes (sorted by id; after --shard), every agent"),
    fresh: bool = typer.Option(False, help="set a non-empty --out aside as <out>.old-<n> and start afresh"),
):
    """Run every agent on every episode of a suite; a rerun into the same --out resumes."""
    from ..agents.registry import resolve_agents
    from ..env.suite import load_suite
    from ..runner.run import run_suite
    from ..runner.subset import parse_subset

    subset = parse_subset(shard, limit)
    configs = resolve_agents(agents)
    out = out or RESULTS / "runs" / load_suite(suite).name
    s = run_suite(
        suite,
        configs,
        out,
        seed=seed,
        workers=workers,
        executor=executor,
        address=address,
        sealed=sealed,
        pictures=pictures,
        subset=subset,
        fresh=fresh,
    )
    part = f" ({s.subset} of the suite's episodes)" if s.subset else ""
    typer.echo(f"{out}: {s.total} jobs{part}, {s.skipped} already finished, {s.ran} ran, {s.failed} failed")
    if s.homes_skipped:
        typer.echo(f"the suite skipped {s.homes_skipped} generated homes the generator could not make usable")
    if s.sealed_ms_per_step is not None:
        typer.echo(f"sealed: {s.sealed_ms_per_step:.2f} ms per step for the pipe and pickling")
    if s.floor is not None:
        f = s.floor
        typer.echo(
            f"render floor: {f.frames} frames x {1000 * f.bare_frame_s:.1f} ms / {f.workers} workers = {f.floor_s:.1f} s;"
            f" wall {f.wall_s:.1f} s = {f.ratio:.2f}x the floor"
        )
        typer.echo(
            f"the workers' time ({f.workers} x {f.wall_s:.1f} s): "
            + ", ".join(f"{name} {100 * share:.1f} %" for name, share in f.shares().items())
            + f"; the floor is {100 / f.ratio:.1f} % of it"
        )
    if s.failed:
        raise typer.Exit(1)
