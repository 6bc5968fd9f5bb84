"""The ``openin-bench`` command line (typer). Errors a user can cause end as one line, exit 2."""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="OpenIN benchmark harness.")
scenes_app = typer.Typer(no_args_is_help=True, help="Procedural homes: generate, show, render.")
episodes_app = typer.Typer(no_args_is_help=True, help="Materialise a suite's episodes.")
run_app = typer.Typer(no_args_is_help=True, help="Run an episode or a whole suite.")
bench_app = typer.Typer(no_args_is_help=True, help="Speed measurements (ratios against bare SAPIEN).")
app.add_typer(scenes_app, name="scenes")
app.add_typer(episodes_app, name="episodes")
app.add_typer(run_app, name="run")
app.add_typer(bench_app, name="bench")


def user_errors(fn):
    """Turn the harness's user-facing errors into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from .agents.registry import AgentError
        from .env.suite import SuiteError
        from .runner.store import ResultsError
        from .scenes.io import SceneFileError

        try:
            return fn(*args, **kwargs)
        except (SceneFileError, SuiteError, AgentError, ResultsError) as e:
            typer.echo(f"error: {e}", err=True)
            raise typer.Exit(2) from None

    return wrapper


# ---------------------------------------------------------------- scenes


@scenes_app.command("generate")
@user_errors
def scenes_generate(seed: int = typer.Option(..., help="generator seed"),
                    out: Path = typer.Option(..., help="scene JSON to write"),
                    scene_id: str = typer.Option(None, help="scene id (default: file stem)")):
    """Generate one home from a seed."""
    from .scenes.config import load_generator_config
    from .scenes.generate import generate_from_seed
    from .scenes.io import save_scene

    scene = generate_from_seed(load_generator_config().params, seed, scene_id or out.stem)
    save_scene(scene, out)
    typer.echo(f"{out}: {len(scene.rooms)} rooms, {len(scene.carriers)} carriers, {len(scene.objects)} objects")


@scenes_app.command("regenerate")
@user_errors
def scenes_regenerate():
    """Rewrite the committed scenes/scene_*.json from scenes/generator.yaml."""
    from .scenes.config import GENERATOR_CONFIG, load_generator_config
    from .scenes.generate import generate_from_seed
    from .scenes.io import save_scene

    config = load_generator_config()
    for scene_id, seed in config.scenes.items():
        scene = generate_from_seed(config.params, seed, scene_id)
        path = GENERATOR_CONFIG.parent / f"{scene_id}.json"
        save_scene(scene, path)
        typer.echo(f"{path}: seed {seed}, {len(scene.rooms)} rooms, {len(scene.carriers)} carriers, "
                   f"{len(scene.objects)} objects")


@scenes_app.command("show")
@user_errors
def scenes_show(scene: Path, out: Path = typer.Option(..., help="PNG to write")):
    """A labelled top-down map of a scene."""
    from .scenes.io import load_scene
    from .viz.topdown import save_scene_map

    s = load_scene(scene)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_scene_map(s, out, title=f"{s.id} (seed {s.seed})")
    typer.echo(str(out))


@scenes_app.command("render")
@user_errors
def scenes_render(scene: Path, out: Path = typer.Option(..., help="directory for the images"),
                  width: int = 320, height: int = 240, views: int = typer.Option(4, help="views per room")):
    """RGB, depth and segmentation images from several viewpoints in every room."""
    from .scenes.io import load_scene
    from .viz.scene_render import render_scene_views

    written = render_scene_views(load_scene(scene), out, width, height, views)
    typer.echo(f"{out}: {written} views")


# ---------------------------------------------------------------- episodes


@episodes_app.command("generate")
@user_errors
def episodes_generate(suite: str):
    """Materialise tasks/<suite>.json.gz deterministically."""
    from .env.episodes import generate_episodes, save_episodes
    from .env.suite import load_suite

    config = load_suite(suite)
    episodes = generate_episodes(config)
    path = save_episodes(config, episodes)
    goals = sum(len(e.goals) for e in episodes)
    typer.echo(f"{path}: {len(episodes)} episodes, {goals} goals")


# ---------------------------------------------------------------- run


@run_app.command("episode")
@user_errors
def run_episode_cmd(suite: str, episode_id: str, agent: str = typer.Option("oracle", help="agent or baseline"),
                    seed: int = 0, video: Path = typer.Option(None, help="write an MP4 of the episode")):
    """Run one episode with one agent and print per-goal results."""
    from .agents.registry import resolve_agents
    from .env.rollout import make_env, run_episode
    from .env.suite import SuiteError, load_suite
    from .metrics import spl

    config = load_suite(suite)
    (agent_config,) = resolve_agents(agent)
    env = make_env(config)
    if episode_id not in env.episodes:
        raise SuiteError(f"unknown episode {episode_id!r} in {suite}; first ones: {', '.join(list(env.episodes)[:5])}")
    episode = env.episodes[episode_id]
    built = agent_config.build()
    recorder = None
    if video is not None:
        from .viz.video import EpisodeVideo

        recorder = EpisodeVideo(video, agent=built)
    record = run_episode(env, built, episode, seed, on_step=recorder)
    if recorder is not None:
        recorder.close()
        typer.echo(f"video: {video}")
    for goal, rec in zip(episode.goals, record.goals):
        status = "success" if rec.success else f"fail ({rec.failure})"
        text = goal.instruction or "<image>"
        typer.echo(f"goal {rec.index + 1} [{rec.kind}/{rec.modality}] {text!r}: {status}, steps {rec.steps}, "
                   f"path {rec.path_length:.2f} m, shortest {rec.shortest_length:.2f} m, SPL {spl(rec):.3f}")


# ---------------------------------------------------------------- bench


@bench_app.command("render")
@user_errors
def bench_render_cmd(scene: Path = typer.Option(Path("scenes/scene_1.json")), width: int = 320, height: int = 240,
                     frames: int = 200):
    """Frames per second through openin_bench.sim against a bare SAPIEN loop, as a ratio."""
    from .scenes.io import load_scene
    from .sim.bench import bench_render
    from .types import CameraConfig

    result = bench_render(load_scene(scene), CameraConfig(width=width, height=height), n_frames=frames)
    typer.echo(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in result.items()))


@bench_app.command("env")
@user_errors
def bench_env_cmd(suite: str = "smoke-v0", width: int = 320, height: int = 240, steps: int = 200):
    """Env steps per second against bare rendering frames per second, as a ratio."""
    from .env.bench import bench_env

    result = bench_env(suite, width, height, steps)
    typer.echo(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in result.items()))


@bench_app.command("agent")
@user_errors
def bench_agent_cmd(agent: str = typer.Argument(..., help="baseline label or registered agent name"),
                    suite: str = "smoke-v0", episodes: int = typer.Option(1, min=1)):
    """An agent's act() cost per step beside the env step (render included) on a suite's first episodes."""
    from .runner.bench_agent import bench_agent

    result = bench_agent(agent, suite, episodes)
    typer.echo(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in result.items()))


@bench_app.command("leaks")
@user_errors
def bench_leaks_cmd(scenes: str = typer.Option("scene_1", help="comma-separated committed scenes"),
                    width: int = 320, height: int = 240, seeds: int = typer.Option(5, min=1)):
    """Probes that try to read ground truth from what agents get, each beside its chance level."""
    from .env.leaks import run_probes
    from .types import CameraConfig

    probes = run_probes(tuple(s.strip() for s in scenes.split(",") if s.strip()),
                        CameraConfig(width=width, height=height), seeds=seeds)
    typer.echo(f"{'probe':48s} {'measure':9s} {'value':>6s} {'chance':>7s} {'n':>6s}")
    for p in probes:
        typer.echo(f"{p.name:48s} {p.measure:9s} {p.value:6.3f} {p.chance:7.3f} {p.samples:6d}")


# ---------------------------------------------------------------- query (offline-map query benchmark, Table I)

query_app = typer.Typer(no_args_is_help=True, help="The offline-map query benchmark (paper Table I).")
app.add_typer(query_app, name="query")


@query_app.command("generate")
@user_errors
def query_generate(query_set: str = typer.Argument(..., help="query set name (query-v0) or YAML path")):
    """Materialise tasks/<query set>.json.gz deterministically."""
    from collections import Counter

    from .query.config import load_query_bench
    from .query.generate import generate_queries, queries_path, save_queries

    config, yaml_path = load_query_bench(query_set)
    queries = generate_queries(config)
    path = save_queries(config, queries, queries_path(config, yaml_path))
    kinds = Counter(q.kind for q in queries)
    typer.echo(f"{path}: {len(queries)} queries ({', '.join(f'{k} {kinds[k]}' for k in ('semantic', 'instance', 'demand'))})")


@query_app.command("run")
@user_errors
def query_run(query_set: str = typer.Argument(..., help="query set name (query-v0) or YAML path"),
              maps: str = typer.Option("all", help="comma list of maps (crsg, conceptgraphs-like, vlmap-like) or all"),
              out: Path = typer.Option(..., help="run directory"),
              width: int = typer.Option(None, min=16, help="camera width (default: the query set's)"),
              height: int = typer.Option(None, min=16, help="camera height (default: the query set's)"),
              figure: bool = typer.Option(True, help="write queries.png")):
    """Build each map from each scene's survey, ask every query, write answers, SR table and figure."""
    from dataclasses import replace as _replace

    from .query.config import load_query_bench
    from .query.run import run_benchmark

    config, _ = load_query_bench(query_set)
    camera = config.camera.config()
    camera = _replace(camera, width=width or camera.width, height=height or camera.height)
    s = run_benchmark(query_set, maps, out, camera=camera, figure=figure)
    groups = [sc.scene for sc in config.scenes] + ["semantic", "instance", "demand"]
    typer.echo(f"{'map':20s} " + " ".join(f"{g:>9s}" for g in groups) + "  average [95% CI]")
    for r in s.rows:
        cells = " ".join(f"{r[f'{g}_successes']:>4d}/{r[f'{g}_n']:<4d}" for g in groups)
        typer.echo(f"{r['map']:20s} {cells}  {100 * r['SR']:.1f}% [{100 * r['SR_lo']:.1f}, {100 * r['SR_hi']:.1f}]")
    typer.echo(f"{out}: {s.answers} answers in {s.seconds:.0f} s (answers.jsonl, query_sr.csv"
               f"{', queries.png' if figure else ''})")


from .crsg_cli import register as _register_crsg  # noqa: E402
from .runner.commands import register as _register_runner  # noqa: E402

_register_runner(app, run_app, user_errors)
_register_crsg(app, bench_app, user_errors)


@app.command("main")
@user_errors
def main_job(suite: str = "smoke-v0", workers: int = typer.Option(2, min=1),
             results: Path = typer.Option(Path("results"), help="where the leaderboard, plots and report go")):
    """The main job: a suite with every baseline, then leaderboard, plots, the paper's tables and report."""
    from .agents.registry import resolve_agents
    from .runner.leaderboard import leaderboard_rows, write_csv
    from .runner.results import load_run
    from .runner.run import run_suite
    from .viz.paper import write_paper_tables
    from .viz.plots import save_plots
    from .viz.report import write_report

    run_dir = results / "runs" / suite
    summary = run_suite(suite, resolve_agents("all"), run_dir, workers=workers)
    runs = load_run(run_dir)
    write_csv(leaderboard_rows(runs), results / "leaderboard.csv")
    save_plots(runs, results)
    write_paper_tables(runs, results / "paper" / suite, title=f"{suite}")
    report = write_report(run_dir, results / "report.html")
    typer.echo(f"{run_dir}: {summary.total} jobs ({summary.failed} failed); "
               f"{results / 'leaderboard.csv'}, plots, {report}")
    if summary.failed:
        raise typer.Exit(1)


def main() -> None:  # pragma: no cover - console entry
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
