"""Running an experiment: every (algorithm, trial) a resumable run directory, trials in
parallel processes, one progress bar over all evaluations.

    DIR/experiment.json                 the manifest: algorithms, trials, budget, seed, reward
    DIR/<algorithm>/trial-<n>/          a RunDirectory (config, stats, checkpoint, champion)
        steps.jsonl                     environment steps used, cumulative, per generation
        result.json                     written last: the trial is finished (held-out included)

A stopped experiment is continued by running the same command again: finished trials
(result.json) are skipped, the others resume from their checkpoint. Trials are independent
processes with one physics thread each rather than one process at a time with all of them:
every generation of a trial ends in a tail with only a few episodes left, and trials side
by side fill each other's tails.
"""
from __future__ import annotations

import json
import math
import multiprocessing
import os
import queue as queue_module
import traceback
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..neat.checkpoint import atomic_write_json, load_checkpoint, read_json
from ..neat.config import ConfigError
from ..run_config import RunConfig
from ..run_dir import RunDirectory
from ..sim.batch import BatchEvaluator
from ..sim.config import EpisodeConfig
from ..sim.seeds import episode_seed
from .budgets import algorithm_preset, budget

HELDOUT_EPISODES = 10
HELDOUT_SEED_OFFSET = 10 ** 6   # held-out seeds: episode_seed(trial seed + offset, k)
# Walker2d-v5 as gymnasium ships it (1000 control steps): the episode published returns
# (e.g. OpenAI ES's) are measured on.
GYM_STANDARD_STEPS = 1000


@dataclass(frozen=True)
class Manifest:
    algorithms: tuple[str, ...]
    trials: int
    budget: str
    seed: int = 0
    reward: str = "independent_leg"

    def __post_init__(self) -> None:
        """Every name checked before anything runs."""
        if not self.algorithms:
            raise ConfigError("no algorithms given")
        for name in self.algorithms:
            algorithm_preset(name)
        budget(self.budget)
        if self.trials < 1:
            raise ConfigError(f"trials = {self.trials}: expected at least 1")
        if self.seed < 0:
            raise ConfigError(f"seed = {self.seed}: expected an integer >= 0")
        EpisodeConfig(reward=self.reward)

    def to_dict(self) -> dict:
        return {**asdict(self), "algorithms": list(self.algorithms)}


@dataclass(frozen=True)
class Trial:
    algorithm: str
    index: int
    seed: int
    config: RunConfig
    path: Path

    @property
    def label(self) -> str:
        return f"{self.algorithm}/trial-{self.index}"


def trial_seed(experiment_seed: int, trial: int) -> int:
    """Trial n has the same seed for every algorithm (paired trials), unrelated to trial
    n+1's; a 32-bit value so it reads well in tables."""
    return int(np.random.SeedSequence([experiment_seed, trial]).generate_state(1)[0])


def heldout_seeds(seed: int) -> list[int]:
    """Episode seeds a trial never trained on (its training seeds are
    episode_seed(seed, genome key))."""
    return [episode_seed(seed + HELDOUT_SEED_OFFSET, k) for k in range(HELDOUT_EPISODES)]


def trials_of(manifest: Manifest, out: Path) -> list[Trial]:
    b = budget(manifest.budget)
    trials = []
    for algorithm in manifest.algorithms:
        for n in range(manifest.trials):
            seed = trial_seed(manifest.seed, n)
            config = RunConfig.from_file(algorithm_preset(algorithm), **b.overrides(),
                                         reward=manifest.reward, seed=seed)
            trials.append(Trial(algorithm, n, seed, config, out / algorithm / f"trial-{n}"))
    return trials


def open_experiment(out: Path, manifest: Manifest) -> None:
    """Create DIR with its manifest, or check that DIR holds this same experiment."""
    path = out / "experiment.json"
    if path.exists():
        saved = read_json(path, "experiment manifest")
        if saved != manifest.to_dict():
            diff = ", ".join(f"{k}: {saved.get(k)!r} -> {v!r}"
                             for k, v in manifest.to_dict().items() if saved.get(k) != v)
            raise ConfigError(f"{out} holds a different experiment ({diff}); choose another "
                              "--out or rerun with the same arguments to continue it")
        return
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(path, manifest.to_dict())


def read_result(trial: Trial) -> dict | None:
    path = trial.path / "result.json"
    return read_json(path, "trial result") if path.exists() else None


def evaluations_done(trial: Trial) -> int:
    lines = RunDirectory(trial.path).read_stats()
    return lines[-1]["evaluations"] if lines else 0


# --------------------------------------------------------------------------- one trial
_progress: multiprocessing.Queue | None = None


def _set_progress(q) -> None:
    global _progress
    _progress = q


def _report(n: int) -> None:
    if _progress is not None:
        _progress.put(n)


class StepCounter:
    """Environment steps used by a run, cumulative per generation in steps.jsonl, so that a
    resumed run continues the count from its checkpoint's generation. `exact` is False if
    a run was stopped between its checkpoint and its step count (those steps are lost)."""

    def __init__(self, path: Path, generations: int):
        self.path = path
        lines = [json.loads(t) for t in path.read_text().splitlines()] if path.exists() else []
        lines = lines[:generations]
        self.exact = len(lines) == generations
        path.write_text("".join(json.dumps(line) + "\n" for line in lines))
        self.total = lines[-1]["steps"] if lines else 0
        self.pending = 0

    def add(self, results) -> None:
        self.pending += sum(int(r.metrics.get("steps", 0)) for r in results)

    def generation(self, line: dict) -> None:
        self.total += self.pending
        self.pending = 0
        with self.path.open("a") as f:
            f.write(json.dumps({"generation": line["generation"],
                                "evaluations": line["evaluations"], "steps": self.total}) + "\n")


def run_trial(trial: Trial, slots: int = 32, threads: int = 1) -> dict:
    """Train (or resume) one trial, re-evaluate its champion on held-out seeds and write
    result.json. Returns the result, or {'failed': error} without raising."""
    from ..training import train

    try:
        run_dir = RunDirectory(trial.path)
        trial.path.mkdir(parents=True, exist_ok=True)
        generations = (len(load_checkpoint(run_dir.checkpoint_path).history)
                       if run_dir.checkpoint_path.exists() else 0)
        counter = StepCounter(trial.path / "steps.jsonl", generations)
        train(trial.config, run_dir, resume=True, slots=slots, threads=threads,
              on_generation=counter.generation, on_evaluations=_report,
              on_results=counter.add)
        champion = run_dir.champion()
        result = {"algorithm": trial.algorithm, "trial": trial.index, "seed": trial.seed,
                  "steps_used": counter.total, "steps_exact": counter.exact,
                  "heldout": heldout(champion.genome, trial.seed, trial.config.episode,
                                     slots, threads)}
        atomic_write_json(trial.path / "result.json", result)
        return result
    except Exception as exc:   # a failed trial is reported; the others go on
        return {"failed": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc()}


def heldout(genome, seed: int, episode: EpisodeConfig, slots: int, threads: int) -> dict:
    """The champion on HELDOUT_EPISODES unseen seeds, in its training episode and in the
    standard 1000-step Walker2d-v5 episode: mean and std of each measure."""
    seeds = heldout_seeds(seed)
    out = {}
    standard = EpisodeConfig.from_mapping({**episode.to_mapping(),
                                           "max_steps": GYM_STANDARD_STEPS})
    for name, ep in (("train_episode", episode), ("gym_1000", standard)):
        with BatchEvaluator(ep, slots=min(slots, len(seeds)), threads=threads) as ev:
            results = ev.evaluate([(genome, s) for s in seeds])
        measures = {"fitness": [r.fitness for r in results]}
        for k in ("gym_return", "distance", "steps"):
            measures[k] = [float(r.metrics.get(k, math.nan)) for r in results]
        out[name] = {k: {"mean": float(np.mean(v)), "std": float(np.std(v))}
                     for k, v in measures.items()}
        out[name]["max_steps"] = ep.max_steps
    return out


# --------------------------------------------------------------------------- experiment
def run_experiment(manifest: Manifest, out: Path, jobs: int = 0, slots: int = 32,
                   threads: int = 1, quiet: bool = False) -> dict[str, str]:
    """Run every unfinished trial, `jobs` at a time (0: one per core). Returns the failed
    trials as {label: error}."""
    from tqdm import tqdm

    open_experiment(out, manifest)
    trials = trials_of(manifest, out)
    # Trial 0 of every algorithm first: an experiment stopped early still compares them all.
    todo = sorted((t for t in trials if read_result(t) is None),
                  key=lambda t: (t.index, manifest.algorithms.index(t.algorithm)))
    total = sum(t.config.neat.max_evaluations for t in trials)
    done = sum(min(evaluations_done(t), t.config.neat.max_evaluations) for t in trials)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))
    failures = {}
    ctx = multiprocessing.get_context("spawn")
    progress = ctx.Queue()
    with tqdm(total=total, initial=done, unit="eval", dynamic_ncols=True, disable=quiet,
              desc=f"{len(trials) - len(todo)}/{len(trials)} trials done") as bar, \
            ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_set_progress,
                                initargs=(progress,)) as pool:
        futures = {pool.submit(run_trial, t, slots, threads): t for t in todo}
        finished = len(trials) - len(todo)
        while futures:
            try:
                bar.update(progress.get(timeout=0.5))
            except queue_module.Empty:
                pass
            for future in [f for f in futures if f.done()]:
                trial = futures.pop(future)
                result = future.result()
                finished += 1
                bar.set_description(f"{finished}/{len(trials)} trials done")
                if "failed" in result:
                    failures[trial.label] = result["failed"]
                    bar.write(f"{trial.label} failed: {result['failed']}")
    atomic_write_json(out / "failures.json", failures)
    return failures
