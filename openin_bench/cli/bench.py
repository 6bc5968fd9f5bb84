"""``openin-bench bench ...``: speed measurements, as ratios against bare SAPIEN, and the leak probes."""

from __future__ import annotations

from pathlib import Path

import typer

from .crsg import camera, offline_llm, scene_ref
from .errors import print_measures, user_errors

app = typer.Typer(no_args_is_help=True, help="Speed measurements (ratios against bare SAPIEN).")


@app.command("render")
@user_errors
def bench_render_cmd(
    scene: Path = typer.Option(Path("scenes/scene_1.json")), width: int = 320, height: int = 240, frames: int = 200
):
    """Frames per second through openin_bench.sim against a bare SAPIEN loop, as a ratio."""
    from ..scenes.io import load_scene
    from ..sim.bench import bench_render

    print_measures(bench_render(load_scene(scene), camera(width, height), n_frames=frames))


@app.command("env")
@user_errors
def bench_env_cmd(suite: str = "smoke-v0", width: int = 320, height: int = 240, steps: int = 200):
    """Env steps per second against bare rendering frames per second, as a ratio."""
    from ..env.bench import bench_env

    print_measures(bench_env(suite, width, height, steps))


@app.command("agent")
@user_errors
def bench_agent_cmd(
    agent: str = typer.Argument(..., help="baseline label or registered agent name"),
    suite: str = "smoke-v0",
    episodes: int = typer.Option(1, min=1),
    width: int = typer.Option(320, min=0, help="camera width (0: the suite's)"),
    height: int = typer.Option(240, min=0, help="camera height (0: the suite's)"),
    replays: int = typer.Option(0, min=0, help="then time act() alone this many times on the first episode, replayed"),
):
    """Per step: rendering, simulated detection, the env's bookkeeping and act() (wall and thread CPU time), on a
    suite's first episodes, with the thread limits of a suite's worker process (one OpenMP / BLAS / llvmpipe
    thread); with --replays, act()'s CPU time on a recording of the first episode (actions checked against it)."""
    from ..runner.worker import limit_threads

    limit_threads()  # before the env, torch and Open3D load: what a worker pays, not a free-threaded process
    from ..runner.bench_agent import bench_agent

    print_measures(bench_agent(agent, suite, episodes, width or None, height or None, replays))


@app.command("leaks")
@user_errors
def bench_leaks_cmd(
    scenes: str = typer.Option("scene_1", help="comma-separated committed scenes"),
    width: int = 320,
    height: int = 240,
    seeds: int = typer.Option(5, min=1),
):
    """Probes that try to read ground truth from what agents get, each beside its chance level."""
    from ..env.leaks import run_probes

    probes = run_probes(tuple(s.strip() for s in scenes.split(",") if s.strip()), camera(width, height), seeds=seeds)
    typer.echo(f"{'probe':48s} {'measure':9s} {'value':>6s} {'chance':>7s} {'n':>6s}")
    for p in probes:
        typer.echo(f"{p.name:48s} {p.measure:9s} {p.value:6.3f} {p.chance:7.3f} {p.samples:6d}")


@app.command("crsg")
@user_errors
def bench_crsg_cmd(scene: str = "scene_1", width: int = 320, height: int = 240):
    """Survey render time (cold) beside the survey -> instances -> CRSG time (warm cache)."""
    import time

    from ..env.map_quality import build_for_scene
    from ..env.survey import collect_survey, survey_poses
    from ..env.world import World
    from ..perception.detector import DetectorNoise

    sc, cam, llm = scene_ref(scene), camera(width, height), offline_llm()
    world = World.build(sc, cam)
    world.renderer.render(survey_poses(world)[0])  # the first frame pays for SAPIEN's lookup table
    t0 = time.perf_counter()
    survey = collect_survey(world, DetectorNoise())
    render_s = time.perf_counter() - t0
    build_for_scene(sc, cam, DetectorNoise(), llm)  # warm the cache, the SBERT and LLM caches
    _, _, _, build_s = build_for_scene(sc, cam, DetectorNoise(), llm)
    typer.echo(
        f"scene={scene} frames={len(survey.frames)} survey_render_s={render_s:.2f} crsg_build_s={build_s:.2f} "
        f"ratio={build_s / render_s:.2f}"
    )
