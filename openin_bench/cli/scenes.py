"""``openin-bench scenes ...``: generate, regenerate, show and render procedural homes."""

from __future__ import annotations

from pathlib import Path

import typer

from .errors import user_errors

app = typer.Typer(no_args_is_help=True, help="Procedural homes: generate, show, render.")


@app.command("generate")
@user_errors
def scenes_generate(
    seed: int = typer.Option(..., help="generator seed"),
    out: Path = typer.Option(..., help="scene JSON to write"),
    scene_id: str = typer.Option(None, help="scene id (default: file stem)"),
):
    """Generate one home from a seed."""
    from ..fsutil import out_file
    from ..scenes.config import load_generator_config
    from ..scenes.generate import generate_from_seed
    from ..scenes.io import save_scene

    out_file(out)
    scene = generate_from_seed(load_generator_config().params, seed, scene_id or out.stem)
    save_scene(scene, out)
    typer.echo(f"{out}: {len(scene.rooms)} rooms, {len(scene.carriers)} carriers, {len(scene.objects)} objects")


@app.command("regenerate")
@user_errors
def scenes_regenerate():
    """Rewrite the committed scenes/scene_*.json from scenes/generator.yaml."""
    from ..scenes.config import GENERATOR_CONFIG, load_generator_config
    from ..scenes.generate import generate_from_seed
    from ..scenes.io import save_scene

    config = load_generator_config()
    for scene_id, seed in config.scenes.items():
        scene = generate_from_seed(config.params, seed, scene_id)
        path = GENERATOR_CONFIG.parent / f"{scene_id}.json"
        save_scene(scene, path)
        typer.echo(
            f"{path}: seed {seed}, {len(scene.rooms)} rooms, {len(scene.carriers)} carriers, "
            f"{len(scene.objects)} objects"
        )


@app.command("show")
@user_errors
def scenes_show(
    scene: str = typer.Argument(..., help="scene JSON, committed id (scene_2) or generated id (gen-default-9001)"),
    out: Path = typer.Option(..., help="PNG to write"),
):
    """A labelled top-down map of a scene."""
    from ..fsutil import out_file
    from ..viz.topdown import save_scene_map
    from .crsg import scene_ref

    s = scene_ref(scene)
    out_file(out)
    save_scene_map(s, out, title=f"{s.id} (seed {s.seed})")
    typer.echo(str(out))


@app.command("render")
@user_errors
def scenes_render(
    scene: str = typer.Argument(..., help="scene JSON, committed id (scene_2) or generated id (gen-default-9001)"),
    out: Path = typer.Option(..., help="directory for the images"),
    width: int = 320,
    height: int = 240,
    views: int = typer.Option(4, help="views per room"),
):
    """RGB, depth and segmentation images from several viewpoints in every room."""
    from ..fsutil import out_dir
    from ..viz.scene_render import render_scene_views
    from .crsg import scene_ref

    written = render_scene_views(scene_ref(scene), out_dir(out), width, height, views)
    typer.echo(f"{out}: {written} views")
