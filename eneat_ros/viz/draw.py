"""`eneat draw`: a champion's network, inputs left (the 17 Walker2d observations), outputs
right (the 6 joints), hidden nodes in between by depth; enabled connections with width
proportional to |weight|, red positive and blue negative, disabled ones faint and dashed."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..neat.genome import Genome  # noqa: E402

# Walker2d-v5's observation: qpos[1:] (8), then qvel clipped to [-10, 10] (9).
INPUT_NAMES = ("rootz", "rooty", "thigh", "leg", "foot", "thigh_left", "leg_left",
               "foot_left", "rootx vel", "rootz vel", "rooty vel", "thigh vel", "leg vel",
               "foot vel", "thigh_left vel", "leg_left vel", "foot_left vel")
OUTPUT_NAMES = ("thigh_joint", "leg_joint", "foot_joint", "thigh_left_joint",
                "leg_left_joint", "foot_left_joint")


def depths(genome: Genome) -> dict[int, int]:
    """Inputs 0; any other node 1 + the deepest node feeding it (enabled connections);
    outputs all in the last column."""
    preds: dict[int, list[int]] = {n: [] for n in genome.nodes}
    for c in genome.connections.values():
        if c.enabled:
            preds[c.dst].append(c.src)
    depth = {i: 0 for i in genome.input_ids}

    def of(n: int) -> int:
        if n not in depth:
            depth[n] = 1 + max((of(p) for p in preds.get(n, [])), default=0)
        return depth[n]

    for n in genome.nodes:
        of(n)
    last = max([depth[n] for n in genome.hidden_ids()] + [0]) + 1
    for n in genome.output_ids:
        depth[n] = last
    return depth


def draw_network(genome: Genome, out: str | Path, title: str = "") -> plt.Figure:
    depth = depths(genome)
    columns: dict[int, list[int]] = {}
    for n in sorted(depth, key=abs):   # inputs -1 (rootz) .. -17 top to bottom
        columns.setdefault(depth[n], []).append(n)
    pos = {}
    for x, nodes in columns.items():
        for i, n in enumerate(nodes):
            pos[n] = (x, 1.0 - (i + 0.5) / len(nodes))
    fig, ax = plt.subplots(figsize=(4 + 2 * len(columns), 8))
    strongest = max((abs(c.weight) for c in genome.connections.values()), default=1.0) or 1.0
    for c in genome.sorted_connections():
        (x0, y0), (x1, y1) = pos[c.src], pos[c.dst]
        if c.enabled:
            ax.plot([x0, x1], [y0, y1], color="tab:red" if c.weight > 0 else "tab:blue",
                    linewidth=0.3 + 3.0 * abs(c.weight) / strongest, alpha=0.7, zorder=1)
        else:
            ax.plot([x0, x1], [y0, y1], color="grey", linestyle="--", linewidth=0.5,
                    alpha=0.25, zorder=1)
    for n, (x, y) in pos.items():
        kind = "input" if n < 0 else "output" if n in genome.output_ids else "hidden"
        ax.scatter([x], [y], s=120, zorder=2, edgecolors="black",
                   color={"input": "lightgreen", "output": "gold", "hidden": "white"}[kind])
        if kind == "input":
            ax.text(x - 0.08, y, INPUT_NAMES[-n - 1], ha="right", va="center", fontsize=8)
        elif kind == "output":
            ax.text(x + 0.08, y, OUTPUT_NAMES[n], ha="left", va="center", fontsize=8)
    hidden, enabled = genome.size()
    ax.set_title(title or f"genome {genome.key}: {hidden} hidden, {enabled} enabled "
                 "connections (red +, blue -, dashed: disabled)")
    ax.set_xlim(-1.2, max(columns) + 1.4)
    ax.axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    return fig
