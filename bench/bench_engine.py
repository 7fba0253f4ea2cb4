"""Evolution overhead per generation: ask + tell + reproduction + speciation.

Population 200, Walker2d-shaped genomes (17 inputs, 6 outputs, ~60 connections), the NC-eNEAT
and NC-NEAT configurations, synthetic fitness (the cost of evolution does not depend on where
the fitness comes from). The target is under 50 ms per generation on one core: a generation of
Walker2d rollouts takes seconds, and evolution must stay under 2% of it.

    python bench/bench_engine.py [--generations 60] [--write]
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from eneat_ros.neat.config import NeatConfig, read_parameter_file  # noqa: E402
from eneat_ros.neat.evaluation import Evaluation  # noqa: E402
from eneat_ros.neat.evolution import Evolution  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def preset(name: str) -> NeatConfig:
    params = read_parameter_file(ROOT / "config" / f"{name}.yaml")
    return NeatConfig.from_mapping({k: v for k, v in params.items()
                                    if k in NeatConfig.__dataclass_fields__})


def measure(config: NeatConfig, generations: int, seed: int = 0) -> dict:
    evo = Evolution(config, seed)
    rng = np.random.default_rng(seed)
    ask_tell = []
    while len(evo.history) < generations:
        t0 = time.perf_counter()
        genomes = evo.ask()
        t1 = time.perf_counter()
        # Synthetic fitness, drawn outside the timed region.
        results = [Evaluation(g.key, float(rng.normal()), (float(rng.random()), 0.0))
                   for g in genomes]
        t2 = time.perf_counter()
        evo.tell(results)
        t3 = time.perf_counter()
        ask_tell.append((t1 - t0) + (t3 - t2))
    steady = ask_tell[5:]
    conns = statistics.fmean(len(g.connections) for g in evo.population.values())
    return {"median_ms": 1e3 * statistics.median(steady), "p90_ms": 1e3 * np.percentile(steady, 90),
            "connections": conns, "species": evo.history[-1].species_count}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--generations", type=int, default=60)
    ap.add_argument("--write", action="store_true", help="update bench/RESULTS.md")
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})   # one core
    except (AttributeError, OSError):
        pass
    rows = []
    for name in ("nc_eneat", "nc_neat", "cc_eneat"):
        r = measure(preset(name), args.generations)
        rows.append(f"| {name} | {r['median_ms']:.1f} | {r['p90_ms']:.1f} | "
                    f"{r['connections']:.0f} | {r['species']} |")
    table = "\n".join([
        "| preset | median ms/generation | p90 ms | mean connections | species |",
        "|---|---|---|---|---|", *rows])
    print(table)
    if args.write:
        section = (f"## Evolution overhead per generation (population 200, one core)\n\n"
                   f"`python bench/bench_engine.py --generations {args.generations} --write`, "
                   f"{time.strftime('%Y-%m-%d')}, {platform.processor() or platform.machine()}, "
                   f"Python {platform.python_version()}. Target: < 50 ms.\n\n{table}\n")
        from bench_results import update_section
        update_section("Evolution overhead per generation", section)


if __name__ == "__main__":
    main()
