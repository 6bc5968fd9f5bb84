"""``openin-bench query ...``: the offline-map query benchmark (paper Table I)."""

from __future__ import annotations

from pathlib import Path

import typer

from .errors import user_errors

app = typer.Typer(no_args_is_help=True, help="The offline-map query benchmark (paper Table I).")


@app.command("generate")
@user_errors
def query_generate(query_set: str = typer.Argument(..., help="query set name (query-v0) or YAML path")):
    """Materialise tasks/<query set>.json.gz deterministically."""
    from collections import Counter

    from ..query.config import load_query_bench
    from ..query.generate import generate_queries, queries_path, save_queries

    config, yaml_path = load_query_bench(query_set)
    queries = generate_queries(config)
    path = save_queries(config, queries, queries_path(config, yaml_path))
    kinds = Counter(q.kind for q in queries)
    typer.echo(
        f"{path}: {len(queries)} queries ({', '.join(f'{k} {kinds[k]}' for k in ('semantic', 'instance', 'demand'))})"
    )


@app.command("run")
@user_errors
def query_run(
    query_set: str = typer.Argument(..., help="query set name (query-v0) or YAML path"),
    maps: str = typer.Option("all", help="comma list of maps (crsg, conceptgraphs-like, vlmap-like) or all"),
    out: Path = typer.Option(..., help="run directory"),
    width: int = typer.Option(None, min=16, help="camera width (default: the query set's)"),
    height: int = typer.Option(None, min=16, help="camera height (default: the query set's)"),
    figure: bool = typer.Option(True, help="write queries.png"),
):
    """Build each map from each scene's survey, ask every query, write answers, SR table and figure."""
    from dataclasses import replace

    from ..fsutil import out_dir
    from ..query.config import load_query_bench
    from ..query.run import parse_maps, run_benchmark

    config, _ = load_query_bench(query_set)
    parse_maps(maps)  # a bad map name is refused before the output directory is made
    out_dir(out)
    camera = config.camera.config()
    camera = replace(camera, width=width or camera.width, height=height or camera.height)
    s = run_benchmark(query_set, maps, out, camera=camera, figure=figure)
    groups = [sc.scene for sc in config.scenes] + ["semantic", "instance", "demand"]
    typer.echo(f"{'map':20s} " + " ".join(f"{g:>9s}" for g in groups) + "  average [95% CI]")
    for r in s.rows:
        cells = " ".join(f"{r[f'{g}_successes']:>4d}/{r[f'{g}_n']:<4d}" for g in groups)
        typer.echo(f"{r['map']:20s} {cells}  {100 * r['SR']:.1f}% [{100 * r['SR_lo']:.1f}, {100 * r['SR_hi']:.1f}]")
    typer.echo(
        f"{out}: {s.answers} answers in {s.seconds:.0f} s (answers.jsonl, query_sr.csv"
        f"{', queries.png' if figure else ''})"
    )
