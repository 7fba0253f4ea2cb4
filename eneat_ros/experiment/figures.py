"""Figure 4 of the paper: (a) each trial's best fitness per algorithm, (b) the mean
best-fitness trend over evaluations with its min-max band over trials, (c) the mean
diversity trend. Written as one three-panel figure4.png and one PNG per panel."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .budgets import ALGORITHMS  # noqa: E402
from .report import TrialData, grid, on_grid  # noqa: E402

PANELS = ("fig4a_best_per_trial", "fig4b_fitness_trend", "fig4c_diversity_trend")


def _best_per_trial(ax, data: dict[str, list[TrialData]]) -> None:
    present = [k for k, v in data.items() if v]
    width = 0.8 / max(len(present), 1)
    for i, name in enumerate(present):
        trials = data[name]
        x = np.array([t.trial.index for t in trials]) + (i - (len(present) - 1) / 2) * width
        ax.bar(x, [t.final_fitness for t in trials], width, label=ALGORITHMS[name])
    ax.set_xticks(sorted({t.trial.index for ts in data.values() for t in ts}))
    ax.set_xlabel("trial")
    ax.set_ylabel("best fitness")
    ax.set_title("(a) best individual per trial")
    ax.legend()


def _trend(ax, data: dict[str, list[TrialData]], what: str, title: str, band: bool) -> None:
    g = grid(data)
    for name, trials in data.items():
        if not trials:
            continue
        values = on_grid(trials, g, what)
        mean = np.nanmean(values, axis=0)
        (line,) = ax.plot(g, mean, label=ALGORITHMS[name], drawstyle="steps-post")
        if band and len(trials) > 1:
            ax.fill_between(g, np.nanmin(values, axis=0), np.nanmax(values, axis=0),
                            color=line.get_color(), alpha=0.2, linewidth=0, step="post")
    ax.set_xlabel("evaluations")
    ax.set_title(title)
    ax.legend()


def _panels():
    return ((_best_per_trial, ()),
            (_trend, ("champion", "(b) mean best fitness (band: min-max over trials)", True)),
            (_trend, ("diversity", "(c) mean population diversity", False)))


def figure4(data: dict[str, list[TrialData]]) -> plt.Figure:
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for ax, (draw, args) in zip(axes, _panels()):
        draw(ax, data, *args)
    axes[1].set_ylabel("best fitness")
    axes[2].set_ylabel("diversity")
    fig.tight_layout()
    return fig


def return_vs_steps(data: dict[str, list[TrialData]]) -> plt.Figure:
    """Each trial's champion fitness against the environment steps it has used (with the
    gym reward: the return, to set beside published step counts)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, (name, trials) in enumerate((k, v) for k, v in data.items() if v):
        for j, t in enumerate(trials):
            ax.plot(t.steps, t.champion, color=f"C{i}",
                    label=ALGORITHMS[name] if j == 0 else None)
    ax.set_xlabel("environment steps used")
    ax.set_ylabel("champion fitness")
    ax.set_title("champion fitness against environment steps, per trial")
    ax.legend()
    fig.tight_layout()
    return fig


def write_figures(data: dict[str, list[TrialData]], out: Path) -> list[Path]:
    """figure4.png, one PNG per panel and return_vs_steps.png; returns the paths."""
    paths = [out / "figure4.png"]
    fig = figure4(data)
    fig.savefig(paths[0], dpi=100)
    plt.close(fig)
    for name, (draw, args) in zip(PANELS, _panels()):
        fig, ax = plt.subplots(figsize=(6, 4.5))
        draw(ax, data, *args)
        fig.tight_layout()
        paths.append(out / f"{name}.png")
        fig.savefig(paths[-1], dpi=100)
        plt.close(fig)
    fig = return_vs_steps(data)
    paths.append(out / "return_vs_steps.png")
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    return paths
