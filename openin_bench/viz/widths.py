"""The interval figure of ``project --figure``: per agent, SR and SPL with their 95 % intervals on a
reference suite (e.g. paper-v0's leaderboard), on the measured part, and projected for the whole
suite (the part's mean with the projected width), so one sees how much tighter the large suite ranks.
A run of the whole suite has nothing to project: the figure shows the reference and the measured
intervals only."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .plots import STYLE  # noqa: E402

SERIES = (("reference", "#9e9e9e"), ("part", "#4c72b0"), ("projected", "#c44e52"))


def _interval(row: dict, metric: str) -> tuple[float, float, float]:
    return row[metric], row[f"{metric}_lo"], row[f"{metric}_hi"]


def plot_intervals(projection: dict, part_rows: list[dict], reference_rows: list[dict], path: Path) -> Path:
    """Agents in the part (with a finished job) and in the reference when one is given, privileged ones left out;
    one panel per metric. Without ``reference_rows`` the figure shows the part and the projection only."""
    part = {r["agent"]: r for r in part_rows if not r["privileged"]}
    reference = {r["agent"]: r for r in reference_rows if not r["privileged"]}
    projected = {a["agent"]: a for a in projection["agents"]}
    agents = sorted(
        set(part) & set(projected) & (set(reference) if reference else set(part)), key=lambda a: -part[a]["SPL"]
    )
    suite_ref = reference_rows[0]["suite"] if reference_rows else ""
    measured = max(a["jobs"] for a in projection["agents"])
    whole = projection["whole"]
    series = SERIES[:2] if whole else SERIES
    labels = {
        "reference": suite_ref,
        "part": f"{projection['suite']}, {'measured' if whole else 'the part run'} ({measured} sequences)",
        "projected": f"whole suite (projected, {projection['episodes']} sequences)",
    }
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 2, figsize=(10, 0.55 * len(agents) + 1.8), sharey=True)
        for ax, metric in zip(axes, ("SR", "SPL")):
            for k, agent in enumerate(agents):
                mean, _, _ = _interval(part[agent], metric)
                half = projected[agent][f"{metric}_width_whole"] / 2
                rows = {
                    "reference": _interval(reference[agent], metric) if reference else (math.nan,) * 3,
                    "part": _interval(part[agent], metric),
                    "projected": (mean, mean - half, mean + half),
                }
                for j, (name, color) in enumerate(series):
                    value, lo, hi = rows[name]
                    if math.isnan(value):
                        continue
                    y = k + (j - (len(series) - 1) / 2) * 0.25
                    ax.errorbar(value, y, xerr=[[value - lo], [hi - value]], fmt="o", color=color, capsize=3, ms=4,
                                label=labels[name] if k == 0 else None)  # fmt: skip
            ax.set_title(f"{metric} with 95 % intervals")
            ax.set_xlim(-0.02, 1.02)
            ax.set_yticks(range(len(agents)), agents)
        axes[0].invert_yaxis()
        axes[1].legend(loc="lower right", fontsize=8)
        against = f" against {suite_ref}" if suite_ref else ""
        fig.suptitle(f"{projection['suite']}: {projection['episodes']} sequences per agent{against}")
        fig.tight_layout()
        fig.savefig(path, dpi=160)
        plt.close(fig)
    return path
