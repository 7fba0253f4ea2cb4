"""`eneat plot`: one run's training curves from its stats.jsonl: best and mean fitness (with
the champion's), diversity, and species sizes as a stacked area, over generations."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..neat.checkpoint import CheckpointError  # noqa: E402
from ..run_dir import RunDirectory  # noqa: E402


def plot_run(run_dir: str | Path, out: str | Path) -> plt.Figure:
    lines = RunDirectory(run_dir).read_stats()
    if not lines:
        raise CheckpointError(f"{run_dir}: no stats.jsonl lines to plot")
    gen = np.array([line["generation"] for line in lines])
    fig, (a, b, c) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for key, label in (("champion_fitness", "champion"), ("best_fitness", "best"),
                       ("mean_fitness", "mean")):
        a.plot(gen, [line[key] for line in lines], label=label)
    a.set_ylabel("fitness")
    a.legend()
    b.plot(gen, [line["diversity"] for line in lines])
    b.set_ylabel("diversity")
    species = sorted({s["key"] for line in lines for s in line["species"]})
    sizes = np.zeros((len(species), len(lines)))
    row = {k: i for i, k in enumerate(species)}
    for j, line in enumerate(lines):
        for s in line["species"]:
            sizes[row[s["key"]], j] = s["size"]
    c.stackplot(gen, sizes)
    c.set_ylabel(f"species sizes ({len(species)} species)")
    c.set_xlabel("generation")
    a.set_title(str(run_dir))
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    return fig
