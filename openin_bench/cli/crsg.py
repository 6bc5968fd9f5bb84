"""``openin-bench crsg ...``: build, show and score the CRSG of a scene."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import typer

from .errors import USER_ERROR_EXIT, user_errors

app = typer.Typer(no_args_is_help=True, help="The carrier-relationship scene graph of a scene's survey.")


def camera(width: int, height: int):
    from ..types import CameraConfig

    return CameraConfig(width=width, height=height)


def offline_llm():
    from ..llm import make_language_model

    return make_language_model({"backend": "offline"})


def scene_ref(ref: str):
    """A scene JSON path, a committed scene id (``scene_1``) or a generated home's (``gen-default-9001``)."""
    from ..env.episodes import scene_by_id
    from ..scenes.io import load_scene

    return load_scene(Path(ref)) if ref.endswith(".json") else scene_by_id(ref)


@app.command("build")
@user_errors
def build_cmd(
    scene: str = typer.Argument(..., help="committed scene id (scene_1) or a scene JSON path"),
    out: Path = typer.Option(..., help="directory for crsg.json, crsg.ply, crsg.png"),
    width: int = 320,
    height: int = 240,
):
    """Build the CRSG from the scene's survey; write the graph, a .ply cloud and a top-down picture."""
    from ..env.map_quality import build_for_scene
    from ..fsutil import out_dir
    from ..maps.crsg import draw_topdown, save_crsg
    from ..perception.detector import DetectorNoise

    out_dir(out)
    crsg, _, survey_s, build_s = build_for_scene(
        scene_ref(scene), camera(width, height), DetectorNoise(), offline_llm()
    )
    save_crsg(crsg, out / "crsg.json")
    points = crsg.to_ply(out / "crsg.ply")
    draw_topdown(crsg, out / "crsg.png")
    typer.echo(
        f"{out}: {len(crsg.instances)} instances, {len(crsg.carriers)} carriers, "
        f"{len(crsg.carried)} carried edges, {points} points (survey {survey_s:.1f} s, graph {build_s:.1f} s)"
    )


@app.command("show")
@user_errors
def show_cmd(path: Path = typer.Argument(..., help="crsg.json written by `crsg build`")):
    """Print the layers: rooms, carriers with what they carry, other objects."""
    from ..maps.crsg import load_crsg

    crsg = _load(path, load_crsg)
    for room in crsg.rooms:
        typer.echo(f"{room.name} ({room.type})")
        for c in (i for i in crsg.carriers if crsg.room_of(i) == room.name):
            carried = ", ".join(crsg.instance(o).caption for o in crsg.carried_by(c)) or "-"
            typer.echo(f"  carrier {c}: {crsg.instance(c).caption}  <- {carried}")
    others = ", ".join(crsg.instance(i).caption for i in crsg.others)
    typer.echo(f"others: {others or '-'}")


@app.command("eval")
@user_errors
def eval_cmd(
    scenes: str = typer.Option("scene_1,scene_2,scene_3,scene_4,scene_5"),
    width: int = 320,
    height: int = 240,
    out: Path = typer.Option(None, help="CSV of the table (default: print only)"),
):
    """Score the CRSG against ground truth: instances, carriers, carried edges; default and no noise."""
    from ..env.map_quality import evaluate
    from ..fsutil import out_file

    if out:
        out_file(out)
    rows = evaluate(tuple(s.strip() for s in scenes.split(",") if s.strip()), camera(width, height), offline_llm())
    keys = list(asdict(rows[0]))
    typer.echo(" ".join(f"{k:>10.10s}" for k in keys))
    for row in rows:
        typer.echo(
            " ".join(f"{v:>10.3f}" if isinstance(v, float) else f"{str(v):>10.10s}" for v in asdict(row).values())
        )
    if out:
        out.write_text(
            ",".join(keys) + "\n" + "".join(",".join(str(v) for v in asdict(r).values()) + "\n" for r in rows)
        )


def _load(path: Path, loader):
    """The graph at ``path``, or one line and exit 2."""
    try:
        return loader(path)
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError) as e:
        typer.echo(f"error: {path}: not a CRSG file ({e.__class__.__name__}: {e})", err=True)
        raise typer.Exit(USER_ERROR_EXIT) from None
