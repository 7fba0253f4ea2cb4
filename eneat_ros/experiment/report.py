"""An experiment's numbers: Table 1, the pairwise tests, the computational effort of
section 5 and the held-out check, as Markdown and CSV, from the trial directories alone.

Readings of the paper (section 4.2, Table 1):
- a trial's fitness is its final champion's fitness (the best genome of the whole run);
- a trial's diversity is the mean over its generations of the population diversity
  (equation (2)); Table 1's mean / std / best are over trials (std: sample, ddof = 1);
- curves are put on a common evaluations grid (the union of every trial's generation ends)
  with each trial's champion fitness held from its last generation end (a step function).
"""
from __future__ import annotations

import csv
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..run_dir import RunDirectory
from .budgets import ALGORITHMS
from .runner import Manifest, Trial, read_result, trials_of


@dataclass
class TrialData:
    trial: Trial
    evaluations: np.ndarray      # per generation, cumulative
    champion: np.ndarray         # champion fitness per generation
    diversity: np.ndarray        # population diversity per generation
    generations: np.ndarray
    steps: np.ndarray            # environment steps used, cumulative per generation
    result: dict

    @property
    def final_fitness(self) -> float:
        return float(self.champion[-1])

    @property
    def mean_diversity(self) -> float:
        return float(np.nanmean(self.diversity))


def load(manifest: Manifest, out: Path) -> dict[str, list[TrialData]]:
    """Finished trials by algorithm (a failed or unfinished trial is left out)."""
    data: dict[str, list[TrialData]] = {a: [] for a in manifest.algorithms}
    for trial in trials_of(manifest, out):
        result = read_result(trial)
        if result is None:
            continue
        lines = RunDirectory(trial.path).read_stats()
        col = lambda k: np.array([line[k] for line in lines], dtype=float)  # noqa: E731
        steps = [json.loads(t)["steps"]
                 for t in (trial.path / "steps.jsonl").read_text().splitlines()]
        data[trial.algorithm].append(TrialData(trial, col("evaluations"),
                                               col("champion_fitness"), col("diversity"),
                                               col("generation"),
                                               np.array(steps[:len(lines)], dtype=float),
                                               result))
    return data


def _stats(values: list[float]) -> tuple[float, float, float]:
    v = np.asarray(values, dtype=float)
    std = float(np.std(v, ddof=1)) if len(v) > 1 else math.nan
    return float(np.mean(v)), std, float(np.max(v))


def table1(data: dict[str, list[TrialData]]) -> list[dict]:
    rows = []
    for algorithm, trials in data.items():
        if not trials:
            continue
        f = _stats([t.final_fitness for t in trials])
        d = _stats([t.mean_diversity for t in trials])
        rows.append({"algorithm": ALGORITHMS[algorithm], "trials": len(trials),
                     "fitness_mean": f[0], "fitness_std": f[1], "fitness_best": f[2],
                     "diversity_mean": d[0], "diversity_std": d[1], "diversity_best": d[2]})
    return rows


def mann_whitney(data: dict[str, list[TrialData]]) -> list[dict]:
    """Two-sided Mann-Whitney U between every pair on the trials' final best fitness."""
    from scipy.stats import mannwhitneyu

    rows = []
    for a, b in itertools.combinations([k for k, v in data.items() if v], 2):
        x = [t.final_fitness for t in data[a]]
        y = [t.final_fitness for t in data[b]]
        u, p = mannwhitneyu(x, y, alternative="two-sided")
        rows.append({"a": ALGORITHMS[a], "b": ALGORITHMS[b], "n_a": len(x), "n_b": len(y),
                     "U": float(u), "p": float(p)})
    return rows


def grid(data: dict[str, list[TrialData]]) -> np.ndarray:
    return np.unique(np.concatenate([t.evaluations for ts in data.values() for t in ts]))


def on_grid(trials: list[TrialData], g: np.ndarray, what: str) -> np.ndarray:
    """(trials, grid) values: each trial's last value at or before each grid point (NaN
    before its first generation ends)."""
    out = np.full((len(trials), len(g)), math.nan)
    for i, t in enumerate(trials):
        idx = np.searchsorted(t.evaluations, g, side="right") - 1
        values = getattr(t, what)
        out[i] = np.where(idx >= 0, values[np.clip(idx, 0, None)], math.nan)
    return out


def effort(data: dict[str, list[TrialData]]) -> dict:
    """Section 5: the threshold is the lowest of the algorithms' mean final best fitness;
    each algorithm's cost is the evaluations (and generations) its mean best-fitness curve
    needs to first reach it; reductions are relative to the slowest."""
    present = {k: v for k, v in data.items() if v}
    g = grid(present)
    threshold = min(np.mean([t.final_fitness for t in v]) for v in present.values())
    reached = {}
    for name, trials in present.items():
        mean = np.mean(on_grid(trials, g, "champion"), axis=0)
        hit = np.flatnonzero(mean >= threshold - 1e-12)
        evals = float(g[hit[0]]) if len(hit) else math.nan
        gens = np.mean(on_grid(trials, np.array([evals]), "generations")) if len(hit) else math.nan
        reached[name] = {"evaluations": evals, "generation": float(gens)}
    slowest = max(reached, key=lambda k: reached[k]["evaluations"])
    for name, r in reached.items():
        for unit in ("evaluations", "generation"):
            r[f"reduction_{unit}_pct"] = 100.0 * (1.0 - r[unit] / reached[slowest][unit])
    return {"threshold": float(threshold), "slowest": slowest, "algorithms": reached}


GYM_REFERENCE = (
    "\nFor comparison (the fitness here is the gym return): OpenAI ES (Salimans et al. "
    "2017) reaches a Walker2d return of about 3830 after about 38M environment steps, in "
    "the standard 1000-step episode (the gym_1000 columns); see return_vs_steps.png.\n")


def heldout_rows(data: dict[str, list[TrialData]]) -> list[dict]:
    rows = []
    for trials in data.values():
        for t in trials:
            row = {"algorithm": ALGORITHMS[t.trial.algorithm], "trial": t.trial.index,
                   "seed": t.trial.seed, "train_fitness": t.final_fitness,
                   "steps_used": t.result["steps_used"]}
            for episode, measures in t.result["heldout"].items():
                for k in ("fitness", "gym_return", "distance", "steps"):
                    if k == "fitness" and episode != "train_episode":
                        continue
                    row[f"{episode}_{k}_mean"] = measures[k]["mean"]
                    row[f"{episode}_{k}_std"] = measures[k]["std"]
            rows.append(row)
    return rows


# --------------------------------------------------------------------------- writing
def _fmt(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "n/a"
        return f"{v:.4g}" if abs(v) < 0.1 or abs(v) >= 1000 else f"{v:.3f}"
    return str(v)


def markdown(rows: list[dict], columns: list[str] | None = None) -> str:
    columns = columns or list(rows[0])
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_fmt(r.get(c, "")) for c in columns) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def write_reports(manifest: Manifest, out: Path, failures: dict[str, str]) -> dict | None:
    """table1.md/csv, tests.csv, effort.md, heldout.md/csv; returns what they hold (None:
    no trial finished, nothing to report)."""
    data = load(manifest, out)
    if not any(data.values()):
        return None
    head = (f"Experiment: budget `{manifest.budget}`, {manifest.trials} trial(s) per "
            f"algorithm, seed {manifest.seed}, reward `{manifest.reward}`.\n")
    failed = "".join(f"\n- FAILED {label}: {err}" for label, err in sorted(failures.items()))
    t1, tests = table1(data), mann_whitney(data)
    write_csv(out / "table1.csv", t1)
    text = ["# Table 1\n", head, failed + "\n" if failed else "",
            "\nFitness: each trial's final champion fitness; diversity: each trial's mean "
            "population diversity over its generations; mean, std (ddof 1), best over "
            "trials.\n\n", markdown(t1)]
    if tests:
        write_csv(out / "tests.csv", tests)
        text += ["\n## Mann-Whitney U (two-sided), final best fitness\n\n", markdown(tests)]
    (out / "table1.md").write_text("".join(text))

    e = effort(data)
    rows = [{"algorithm": ALGORITHMS[k], **v} for k, v in e["algorithms"].items()]
    (out / "effort.md").write_text(
        "# Computational effort (section 5)\n\n" + head +
        f"\nThreshold: {e['threshold']:.4f} (the lowest mean final best fitness). "
        "Evaluations (and mean generation) at which each algorithm's mean best-fitness "
        f"curve first reaches it; reduction relative to the slowest "
        f"({ALGORITHMS[e['slowest']]}). The paper: NC-eNEAT needs 71.48% fewer than "
        "NC-NEAT (generation 474 vs 1662, threshold 0.524).\n\n" + markdown(rows))

    h = heldout_rows(data)
    write_csv(out / "heldout.csv", h)
    cols = ["algorithm", "trial", "train_fitness", "steps_used", "train_episode_fitness_mean",
            "train_episode_gym_return_mean", "train_episode_distance_mean",
            "train_episode_steps_mean", "gym_1000_gym_return_mean", "gym_1000_distance_mean"]
    (out / "heldout.md").write_text(
        "# Held-out check\n\n" + head +
        "\nEach trial's champion on 10 episode seeds it never saw (episode_seed(trial seed "
        "+ 10**6, k)), in its training episode and in the standard 1000-step Walker2d-v5 "
        "episode; means (stds in heldout.csv). steps_used: environment steps of all the "
        "trial's training evaluations.\n\n" + markdown(h, cols) +
        (GYM_REFERENCE if manifest.reward == "gym" else ""))
    return {"data": data, "table1": t1, "tests": tests, "effort": e, "heldout": h}
