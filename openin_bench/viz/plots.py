"""Run plots (matplotlib, PNG): SR and SPL per goal index per agent with the range over scenes
(the paper's Fig. 3 and 5), and Tasks_SR(i) bars with 95 % bootstrap intervals."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .. import metrics  # noqa: E402
from ..runner.results import AgentRun  # noqa: E402

STYLE = {
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.color": "#e3e3e3",
    "grid.linewidth": 0.8,
    "axes.edgecolor": "#888",
    "axes.titleweight": "bold",
    "axes.titlesize": 12,
    "font.size": 10,
    "legend.frameon": False,
    "figure.dpi": 100,
}
PALETTE = plt.get_cmap("tab10").colors
FILES = {"SPL": "spl_by_goal.png", "SR": "sr_by_goal.png", "Tasks_SR": "tasks_sr.png"}


def _indices(runs: list[AgentRun]) -> list[int]:
    return sorted({g.index + 1 for run in runs for r in run.records for g in r.goals})


def _label(run: AgentRun) -> str:
    return f"{run.label} (privileged)" if run.privileged else run.label


def _title(runs: list[AgentRun], what: str) -> str:
    return f"{runs[0].suite} v{runs[0].suite_version}: {what}" if runs else what


def _finish(fig, ax, path: Path, note: str) -> None:
    ax.set_ylim(-0.02, 1.05)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if note:
        ax.text(1.0, -0.13, note, transform=ax.transAxes, ha="right", va="top", fontsize=8, color="#666")
    fig.tight_layout()
    fig.savefig(path, dpi=160)
    plt.close(fig)


def plot_by_index(runs: list[AgentRun], metric: str, path: Path) -> None:
    """``metric`` ("SR" or "SPL") per goal index: pooled line, band = min..max over scenes."""
    xs = _indices(runs)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8.5, 4.4))
        for k, run in enumerate(runs):
            color, style = PALETTE[k % len(PALETTE)], "--" if run.privileged else "-"
            pooled = metrics.summarize(run.records)
            ax.plot(
                xs,
                [pooled[f"{metric}({i})"] for i in xs],
                style,
                marker="o",
                color=color,
                lw=2,
                ms=5,
                label=_label(run),
            )
            per_scene = np.array(
                [[metrics.summarize(recs)[f"{metric}({i})"] for i in xs] for recs in run.by_scene().values()],
                dtype=float,
            )
            if len(per_scene) > 1:
                with np.errstate(all="ignore"):
                    ax.fill_between(xs, np.nanmin(per_scene, 0), np.nanmax(per_scene, 0), color=color, alpha=0.13, lw=0)
        n_scenes = len({s for run in runs for s in run.by_scene()})
        ax.set_title(_title(runs, f"{metric} per goal index"))
        ax.set_xlabel("goal index in the sequence")
        ax.set_ylabel(metric)
        ax.set_xticks(xs)
        _finish(fig, ax, path, f"bands: range over {n_scenes} scenes" if n_scenes > 1 else "")


def plot_tasks_sr(runs: list[AgentRun], path: Path) -> None:
    """Tasks_SR(i) (goals 1..i all succeeded) as grouped bars with 95 % bootstrap intervals."""
    xs = _indices(runs)
    width = 0.8 / max(len(runs), 1)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8.5, 4.4))
        ax.grid(axis="x", visible=False)
        for k, run in enumerate(runs):
            pooled = metrics.summarize(run.records)
            ci = metrics.bootstrap_summary(run.records, seed=0) if run.records else {}
            values = np.array([pooled[f"Tasks_SR({i})"] for i in xs], dtype=float)
            bounds = np.array([ci.get(f"Tasks_SR({i})", (math.nan, math.nan)) for i in xs], dtype=float)
            err = np.abs(bounds.T - values) if len(xs) else None
            pos = np.array(xs) - 0.4 + width * (k + 0.5)
            ax.bar(
                pos,
                np.nan_to_num(values),
                width * 0.92,
                yerr=err,
                capsize=2,
                color=PALETTE[k % len(PALETTE)],
                hatch="//" if run.privileged else None,
                edgecolor="white",
                lw=0.5,
                label=_label(run),
                error_kw={"elinewidth": 0.8, "ecolor": "#444"},
            )
        ax.set_title(_title(runs, "Tasks_SR(i): goals 1..i all found"))
        ax.set_xlabel("goal index i")
        ax.set_ylabel("Tasks_SR(i)")
        ax.set_xticks(xs)
        _finish(fig, ax, path, "error bars: 95 % bootstrap interval over sequences")


def save_plots(runs: list[AgentRun], out_dir: Path) -> dict[str, Path]:
    """All run plots into ``out_dir`` (agents with at least one finished episode); metric -> file."""
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = [r for r in runs if r.records]
    paths = {m: out_dir / f for m, f in FILES.items()}
    plot_by_index(runs, "SPL", paths["SPL"])
    plot_by_index(runs, "SR", paths["SR"])
    plot_tasks_sr(runs, paths["Tasks_SR"])
    return paths
