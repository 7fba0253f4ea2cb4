"""Regenerate test/data/walkers.json: genomes that walk a little, for the rollout tests.

Random genomes fall within 20 to 60 steps, so alone they never test long contact-rich
episodes. This hill-climbs initial-population genomes (weights and biases perturbed,
(1+63) selection over 1000 steps, 40 generations), climbs alternating between the gym
return (it breeds standers) and distance (lungers); a climb that never got going (from
random genomes, most fall backwards at once) is dropped and keeps a few that survive and move
forward. Run from the repository root:  python test/make_walkers.py
"""
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from genomes import initial_genome  # noqa: E402

from eneat_ros.sim.batch import BatchEvaluator  # noqa: E402
from eneat_ros.sim.config import EpisodeConfig  # noqa: E402


def perturbed(parent, rng, key, power):
    child = parent.copy(key)
    for c in child.connections.values():
        c.weight += float(rng.normal(0.0, power))
    for n in child.nodes.values():
        n.bias += float(rng.normal(0.0, power))
    return child


def main(out=Path(__file__).resolve().parent / "data" / "walkers.json"):
    rng = np.random.default_rng(2024)
    walkers = []
    key = 0
    for climb, reward in enumerate(("gym", "distance") * 3):
        with BatchEvaluator(EpisodeConfig(max_steps=1000, reward=reward), 64) as evaluator:
            pop = [initial_genome(rng, key + i) for i in range(64)]
            key += 64
            best, best_fit, best_steps = None, -np.inf, 0
            for generation in range(40):
                results = evaluator.evaluate([(g, 1) for g in pop])
                i = int(np.argmax([r.fitness for r in results]))
                if results[i].fitness > best_fit:
                    best, best_fit = pop[i], results[i].fitness
                    best_steps = results[i].metrics["steps"]
                print(f"climb {climb} generation {generation}: best {best_fit:.1f} "
                      f"({results[i].metrics}, leg {results[i].behaviour[0]:.3f})", flush=True)
                pop = [best] + [perturbed(best, rng, key + j, 0.3) for j in range(63)]
                key += 63
            if best_steps >= 100:
                walkers.append(best.to_dict())
    out.write_text(json.dumps(walkers))


if __name__ == "__main__":
    main()
