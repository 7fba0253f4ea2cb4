"""Local training: the engine driven by the batched Walker2d evaluator in one process.

This is `eneat train`, and the reference the ROS service must match bit for bit: both ask
the same Evolution, evaluate each genome with the seed `episode_seed(run seed, genome key)`
and record generations in the same RunDirectory.
"""
from __future__ import annotations

from typing import Callable

from .neat.evaluation import Evaluation
from .neat.evolution import Evolution
from .run_config import RunConfig
from .run_dir import RunDirectory
from .sim.batch import BatchEvaluator
from .sim.seeds import episode_seed


def train(config: RunConfig, run_dir: RunDirectory, resume: bool = False, slots: int = 64,
          threads: int = 0, on_generation: Callable[[dict], None] | None = None,
          on_evaluations: Callable[[int], object] | None = None,
          on_results: Callable[[list[Evaluation]], None] | None = None) -> Evolution:
    """Run until the stopping condition; returns the finished Evolution. `on_generation`
    gets each generation's stats line, `on_evaluations(n)` each n evaluations done,
    `on_results` each batch of evaluations before it is told (e.g. to count steps used)."""
    evo = run_dir.open(config, resume)
    with BatchEvaluator(config.episode, slots=slots, threads=threads) as evaluator:
        while not evo.done:
            jobs = [(g, episode_seed(config.seed, g.key)) for g in evo.ask()]
            if not jobs:
                raise RuntimeError("evolution is not done but has nothing to evaluate")
            results = evaluator.evaluate(jobs, progress=on_evaluations)
            if on_results is not None:
                on_results(results)
            for stats in evo.tell(results):
                line = run_dir.record(evo, stats, config)
                if on_generation is not None:
                    on_generation(line)
    return evo
